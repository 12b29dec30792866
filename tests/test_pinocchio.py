"""Forward kinematics, COM and limb Jacobians against Pinocchio on the same URDF files.

Pinocchio (PyPI `pin`) is written by nobody here: agreement within 1e-9 on random
configurations is the evidence that our URDF reading and kinematics are right.
"""

from __future__ import annotations

import numpy as np
import pytest

import multiskill as ms

pin = pytest.importorskip("pinocchio", reason="the test extra installs pin")

N_CONFIGS = 200
TOL = 1e-9


def _models():
    out = []
    for name in ("human", "hoap3"):
        out.append(pytest.param(name, id=name))
    out.append(pytest.param("romeo", id="romeo"))
    out.append(pytest.param("jvrc1", id="jvrc1"))
    return out


def _load(name):
    if name in ("human", "hoap3"):
        h = ms.Humanoid.builtin(name)
        urdf = ms.models.builtin_urdf_path(name)
    else:
        h = ms.Humanoid.robot(name)
        urdf = ms.robots.urdf_path(name)
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    return h, model


def _random_q(h, rng):
    lo, hi = h.joint_limits()
    q = np.empty(h.nq)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    jl, jh = lo[7:], hi[7:]
    jl = np.where(np.isfinite(jl), jl, -np.pi)
    jh = np.where(np.isfinite(jh), jh, np.pi)
    q[7:] = rng.uniform(jl, jh)
    return q


def _to_pin(h, model, q):
    """Our q (root xyz, quat xyzw, joints in our order) as Pinocchio's q (same root, joints by name)."""
    qp = pin.neutral(model)
    qp[:7] = q[:7]
    names = h.joint_names
    for jid in range(2, model.njoints):
        name = model.names[jid]
        j = model.joints[jid]
        v = q[7 + names.index(name)]
        if j.nq == 1:
            qp[j.idx_q] = v
        else:  # continuous joint: cos, sin
            qp[j.idx_q] = np.cos(v)
            qp[j.idx_q + 1] = np.sin(v)
    return qp


def _rot_err(a, b):
    return float(np.linalg.norm(pin.log3(a.T @ b)))


@pytest.mark.parametrize("name", _models())
def test_fk_and_com_match_pinocchio(name):
    h, model = _load(name)
    data = model.createData()
    # every moving joint of Pinocchio's model is one of ours and vice versa
    assert sorted(model.names[2:]) == sorted(h.joint_names)
    link_frames = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    assert link_frames, "Pinocchio found no link frames"
    rng = np.random.default_rng(7)
    worst_p = worst_r = worst_c = 0.0
    for _ in range(N_CONFIGS):
        q = _random_q(h, rng)
        qp = _to_pin(h, model, q)
        pin.framesForwardKinematics(model, data, qp)
        ours = h.fk(q)
        for fname in link_frames:
            fid = model.getFrameId(fname)
            m = data.oMf[fid]
            T = ours[fname]
            worst_p = max(worst_p, float(np.linalg.norm(T[:3, 3] - m.translation)))
            worst_r = max(worst_r, _rot_err(T[:3, :3], m.rotation))
        c_pin = pin.centerOfMass(model, data, qp)
        worst_c = max(worst_c, float(np.linalg.norm(h.com(q) - c_pin)))
    assert worst_p <= TOL, f"frame position differs by {worst_p:.3e} m"
    assert worst_r <= TOL, f"frame orientation differs by {worst_r:.3e} rad"
    assert worst_c <= TOL, f"COM differs by {worst_c:.3e} m"
    assert abs(h.total_mass - sum(i.mass for i in model.inertias)) <= 1e-9


@pytest.mark.parametrize("name", _models())
def test_limb_jacobians_match_pinocchio(name):
    h, model = _load(name)
    data = model.createData()
    rng = np.random.default_rng(11)
    names = h.joint_names
    for _ in range(20):
        q = _random_q(h, rng)
        qp = _to_pin(h, model, q)
        pin.computeJointJacobians(model, data, qp)
        pin.framesForwardKinematics(model, data, qp)
        ours_fk = h.fk(q)
        for limb in ("left_arm", "right_arm", "left_leg", "right_leg"):
            J = h.limb_jacobian(limb, q)
            idx = h.limb_joints(limb)
            assert J.shape == (6, len(idx))
            # Pinocchio's Jacobian of the parent joint frame of the last limb joint, moved to
            # our end-effector point: v_end = v + w x (p_end - p_joint).
            last = names[idx[-1] - 7]
            jid = model.getJointId(last)
            Jp = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            end_name = {"left_arm": "left_hand", "right_arm": "right_hand",
                        "left_leg": "left_foot", "right_leg": "right_foot"}[limb]
            p_end = ours_fk[end_name][:3, 3]
            p_joint = data.oMi[jid].translation
            cols = [model.joints[model.getJointId(names[i - 7])].idx_v for i in idx]
            Jl = Jp[:, cols]
            v = Jl[:3] + np.cross(Jl[3:].T, (p_end - p_joint)).T
            assert np.max(np.abs(J[:3] - v)) <= 1e-9
            assert np.max(np.abs(J[3:] - Jl[3:])) <= 1e-9
