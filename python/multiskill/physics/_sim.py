"""One humanoid (and scene) compiled for MuJoCo, and the mapping between our configurations
and velocities and MuJoCo's."""

from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

import numpy as np

from ..errors import MissingPackageError
from .mjcf import GRAVITY, MjcfModel, build_mjcf

__all__ = ["import_mujoco", "Sim"]


def import_mujoco():
    """The ``mujoco`` module, or a :class:`MissingPackageError` naming the extra to install."""
    try:
        import mujoco
    except ImportError:
        raise MissingPackageError(
            "physics needs MuJoCo, which is not installed: pip install 'multiskill[physics]' (the PyPI package 'mujoco')",
            package="mujoco",
        ) from None
    return mujoco


def q_to_mujoco(q: np.ndarray) -> np.ndarray:
    """Our q (root quaternion x, y, z, w) as MuJoCo's qpos (w, x, y, z); rows or one."""
    q = np.asarray(q, dtype=float)
    out = q.copy()
    out[..., 3] = q[..., 6]
    out[..., 4:7] = q[..., 3:6]
    return out


def q_from_mujoco(qpos: np.ndarray) -> np.ndarray:
    qpos = np.asarray(qpos, dtype=float)
    out = qpos.copy()
    out[..., 6] = qpos[..., 3]
    out[..., 3:6] = qpos[..., 4:7]
    return out


def _rotation(quat_xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = quat_xyzw / np.linalg.norm(quat_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def v_to_mujoco(q: np.ndarray, v: np.ndarray, a: Optional[np.ndarray] = None) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """Pinocchio's free-flyer velocity and acceleration (root twist in the root's frame) as
    MuJoCo's free joint's (linear part in the world frame, angular in the root's frame):
    qvel = (R v, ω, q̇), qacc = (R (v̇ + ω × v), ω̇, q̈), since d/dt (R v) = R (v̇ + ω × v)."""
    R = _rotation(q[3:7])
    qvel = np.array(v, dtype=float, copy=True)
    qvel[:3] = R @ v[:3]
    if a is None:
        return qvel, None
    qacc = np.array(a, dtype=float, copy=True)
    qacc[:3] = R @ (a[:3] + np.cross(v[3:6], v[:3]))
    return qvel, qacc


class Sim:
    """A humanoid compiled for MuJoCo: the model with servos and contacts (``model``,
    ``data``) and a copy with contacts off for inverse dynamics (``model_id``, ``data_id``)."""

    def __init__(self, h, scene=None, mjcf: Optional[MjcfModel] = None):
        mujoco = import_mujoco()
        self.mujoco = mujoco
        self.h = h
        self.mjcf = mjcf if mjcf is not None else build_mjcf(h, scene)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf.xml)
        self.data = mujoco.MjData(self.model)
        self.model_id = mujoco.MjModel.from_xml_string(self.mjcf.xml)
        self.model_id.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.data_id = mujoco.MjData(self.model_id)
        self.mass = float(h.total_mass)
        self.sole_geom: Dict[str, Tuple[int, np.ndarray]] = {
            frame: (mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, gname), half) for frame, (gname, half) in self.mjcf.soles.items()
        }
        self.leg_length = _leg_length(h)
        self.com_height = float(h.com(h.standing())[2])
        self.fall_time = math.sqrt(self.com_height / GRAVITY)

    def base_wrench(self, q: np.ndarray, v: Optional[np.ndarray] = None, a: Optional[np.ndarray] = None) -> np.ndarray:
        """The free joint's 6 rows of MuJoCo's inverse dynamics (contacts off) at our q and
        Pinocchio-convention v, a (zero when None): what the floor has to supply."""
        m, d = self.model_id, self.data_id
        d.qpos[:] = q_to_mujoco(q)
        if v is None:
            d.qvel[:] = 0.0
            d.qacc[:] = 0.0
        else:
            qvel, qacc = v_to_mujoco(q, v, a)
            d.qvel[:] = qvel
            d.qacc[:] = qacc
        self.mujoco.mj_inverse(m, d)
        return d.qfrc_inverse[:6].copy()


def _leg_length(h) -> float:
    """Hip joint to sole at the standing pose, the longer leg."""
    poses = h.fk(h.standing())
    bodies = h.bodies()
    out = 0.0
    for leg in ("left_leg", "right_leg"):
        info = h.limb_info(leg)
        hip = poses[bodies[info["q_indices"][0] - 7 + 1]["name"]][:3, 3]
        out = max(out, float(np.linalg.norm(poses[info["end_frame"]][:3, 3] - hip)))
    return out
