"""BVH (Biovision Hierarchy) animation: the humanoid's kinematic tree and its motion.

**Hierarchy.** ``ROOT`` is the root link (``pelvis``) with six channels; every moving joint
of the model is one ``JOINT``, named after the URDF joint (``l_elbow``), child of the joint
that moves its parent body. Links merged through fixed joints are folded into the offsets.
Each leaf carries an ``End Site``: at the end-effector frame (``left_hand``, ``right_hand``,
``left_foot``, ``right_foot``: the palm and sole points the planner uses) where the leaf
carries one, else at the farthest point of the leaf's collision shapes (the head's top). An
end-effector frame on a body that has children becomes an extra ``JOINT`` named after the
frame, with three rotation channels that are always 0, and a zero ``End Site``.

**Rest pose and offsets.** The rest pose (all channels 0) is the model's zero pose (every
joint 0, root at the origin, unrotated) and every BVH joint's rest frame is aligned with the
BVH axes, as BVH expects. ``OFFSET`` is the joint's position relative to its parent in the
zero pose, in metres.

**Channels.** Root: ``Xposition Yposition Zposition Zrotation Xrotation Yrotation``; every
joint: ``Zrotation Xrotation Yrotation`` (three channels, so any joint axis is carried
exactly: BVH joints have no axis). Angles in degrees; the rotation of a joint relative to
its parent is ``R = Rz(z) · Rx(x) · Ry(y)`` with the channels in the order listed (the usual
BVH reading, Blender's and bvhio's). A revolute joint of angle θ and axis ``a`` (in its
link's frame) rotates by θ about the fixed vector ``a`` seen in the zero pose, so only the
channels that axis touches are non-zero; ``human``'s joint axes lie on the model axes, which
makes most joints one-channel in practice. Prismatic joints (none in the built-in models) get
``Xposition Yposition Zposition`` first, holding their local position. Consecutive frames
take the Euler solution nearest the previous frame (no 360° jumps).

**Axes.** BVH has no up axis by itself; this file is **Y up**, the convention of mocap files
and of Blender's BVH importer defaults (forward ``-Z``, up ``Y``). The mapping from the
planner's world frame (z up, the humanoid facing +x at yaw 0) is a rotation:
``X_bvh = x``, ``Y_bvh = z``, ``Z_bvh = -y``. Imported into Blender with the defaults
(scale 1.0: one unit = one metre), the skeleton stands in Blender's world exactly where it
stands in the planner's world: Blender's axes are the planner's.

**Timing.** ``Frames`` samples ``Frame Time`` = 1 / fps apart, the first at the trajectory's
start.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import List, Optional, Tuple, Union

import numpy as np

from .._body import body_meshes, skeleton, zero_configuration
from ..errors import InvalidArgumentError

__all__ = ["write_bvh", "bvh_skeleton", "BvhJoint", "WORLD_TO_BVH", "euler_zxy", "matrix_zxy"]

PathLike = Union[str, "os.PathLike[str]"]

#: Rotation from the planner's world frame (z up) to BVH coordinates (y up): v_bvh = M v_world.
WORLD_TO_BVH = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")
PRISMATIC_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")


@dataclass
class BvhJoint:
    """One joint of the BVH hierarchy: ``name``, ``body`` (index into the skeleton's bodies;
    for an end-effector joint, the body carrying the frame), ``parent`` (index into the
    joint list, -1 for ROOT), ``offset`` (3,) BVH coordinates, ``channels``, ``end_site``
    (3,) or None, ``kind`` (``"root"``, ``"joint"``, ``"prismatic"`` or ``"end"``)."""

    name: str
    body: int
    parent: int
    offset: np.ndarray
    channels: Tuple[str, ...]
    kind: str
    end_site: Optional[np.ndarray] = None
    children: List[int] = field(default_factory=list)


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def matrix_zxy(z: float, x: float, y: float) -> np.ndarray:
    """``Rz(z) @ Rx(x) @ Ry(y)`` (radians)."""
    return _rz(z) @ _rx(x) @ _ry(y)


def _wrap_near(a: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return a - 2 * np.pi * np.round((a - ref) / (2 * np.pi))


def euler_zxy(R: np.ndarray, prev: Optional[np.ndarray] = None) -> np.ndarray:
    """Angles ``(..., 3)`` = (z, x, y) radians with ``R = Rz(z) Rx(x) Ry(y)`` for rotation
    matrices ``R`` (..., 3, 3). With ``prev`` (same shape as the result), of the two solutions
    and their 2π shifts the one nearest ``prev`` is returned; at gimbal lock (x = ±90°) y keeps
    its previous value."""
    R = np.asarray(R, dtype=float)
    sx = np.clip(R[..., 2, 1], -1.0, 1.0)
    cx = np.hypot(R[..., 0, 1], R[..., 1, 1])
    x = np.arctan2(sx, cx)
    z = np.arctan2(-R[..., 0, 1], R[..., 1, 1])
    y = np.arctan2(-R[..., 2, 0], R[..., 2, 2])
    a = np.stack([z, x, y], axis=-1)
    lock = cx < 1e-7
    if prev is None:
        if np.any(lock):
            yl = np.zeros_like(z)
            zl = np.where(sx > 0, np.arctan2(R[..., 1, 0], R[..., 0, 0]) - yl, np.arctan2(R[..., 1, 0], R[..., 0, 0]) + yl)
            a = np.where(lock[..., None], np.stack([zl, x, yl], axis=-1), a)
        return a
    prev = np.asarray(prev, dtype=float)
    b = np.stack([z + np.pi, np.pi - x, y + np.pi], axis=-1)
    a = _wrap_near(a, prev)
    b = _wrap_near(b, prev)
    da = np.sum(np.abs(a - prev), axis=-1)
    db = np.sum(np.abs(b - prev), axis=-1)
    out = np.where((db < da)[..., None], b, a)
    if np.any(lock):
        yl = prev[..., 2]
        s = np.arctan2(R[..., 1, 0], R[..., 0, 0])
        zl = np.where(sx > 0, s - yl, s + yl)
        zl = _wrap_near(zl, prev[..., 0])
        xl = _wrap_near(np.where(sx > 0, np.pi / 2, -np.pi / 2), prev[..., 1])
        out = np.where(lock[..., None], np.stack([zl, xl, yl], axis=-1), out)
    return out


def bvh_skeleton(h) -> List[BvhJoint]:
    """The BVH hierarchy of humanoid ``h``, joints in file order (depth first)."""
    sk = skeleton(h)
    M = WORLD_TO_BVH
    P0 = h.fk(zero_configuration(h))
    T0 = [np.asarray(P0[b]) for b in sk.bodies]
    children = sk.children
    ee_on = {}
    for f, (b, T) in sk.end_frames.items():
        ee_on.setdefault(b, []).append((f, T))
    meshes = body_meshes(h, segments=8)

    joints: List[BvhJoint] = []

    def far_point(k: int) -> np.ndarray:
        pts = [m.vertices for m in meshes.get(sk.bodies[k], [])]
        if not pts:
            return np.zeros(3)
        v = np.vstack(pts)
        return v[int(np.argmax(np.linalg.norm(v, axis=1)))]

    def add(k: int, parent_joint: int) -> None:
        if k == 0:
            offset = M @ T0[0][:3, 3]
            name, channels, kind = sk.bodies[0], ROOT_CHANNELS, "root"
        else:
            offset = M @ (T0[k][:3, 3] - T0[sk.parent[k]][:3, 3])
            name = sk.joints[k]
            kind = "prismatic" if sk.joint_types[k] == "prismatic" else "joint"
            channels = PRISMATIC_CHANNELS if kind == "prismatic" else JOINT_CHANNELS
        me = len(joints)
        joints.append(BvhJoint(name, k, parent_joint, offset, channels, kind))
        if parent_joint >= 0:
            joints[parent_joint].children.append(me)
        frames_here = sorted(ee_on.get(k, []), key=lambda ft: ft[0])
        if not children[k] and len(frames_here) <= 1:
            local = frames_here[0][1][:3, 3] if frames_here else far_point(k)
            joints[me].end_site = M @ T0[k][:3, :3] @ local
            return
        for c in children[k]:
            add(c, me)
        for f, T in frames_here:  # frames on an inner body (or several on a leaf): own joints
            j = len(joints)
            joints.append(BvhJoint(f, k, me, M @ T0[k][:3, :3] @ T[:3, 3], JOINT_CHANNELS, "end", end_site=np.zeros(3)))
            joints[me].children.append(j)

    add(0, -1)
    return joints


def bvh_motion(h, Q: np.ndarray, joints: Optional[List[BvhJoint]] = None) -> np.ndarray:
    """(T, channels) channel values (metres, degrees) of configurations ``Q`` (T, nq), in
    file order."""
    joints = bvh_skeleton(h) if joints is None else joints
    sk = skeleton(h)
    M = WORLD_TO_BVH
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    P = h.fk_batch(Q, frames=list(sk.bodies))  # (T, nb, 4, 4)
    P0 = h.fk(zero_configuration(h))
    R0 = np.stack([np.asarray(P0[b])[:3, :3] for b in sk.bodies])
    # G_k = M R_k R0_k^T M^T: each body's rotation from its zero pose, in BVH axes.
    G = np.einsum("ij,tbjk,blk,ml->tbim", M, P[:, :, :3, :3], R0, M)
    pos = np.einsum("ij,tbj->tbi", M, P[:, :, :3, 3])
    cols: List[np.ndarray] = []
    prev: dict = {}
    for ji, j in enumerate(joints):
        k = j.body
        if j.kind == "root":
            L = G[:, 0]
            cols.append(pos[:, 0])
        elif j.kind == "end":
            cols.append(np.zeros((len(Q), 3)))
            continue
        else:
            p = sk.parent[k]
            L = np.einsum("tji,tjk->tik", G[:, p], G[:, k])
            if j.kind == "prismatic":
                cols.append(np.einsum("tji,tj->ti", G[:, p], pos[:, k] - pos[:, p]))
        ang = np.empty((len(Q), 3))
        last = None
        for t in range(len(Q)):
            last = euler_zxy(L[t], last)
            ang[t] = last
        cols.append(np.degrees(ang))
    return np.concatenate(cols, axis=1)


def write_bvh(traj, path: PathLike, fps: Optional[float] = None) -> None:
    """Writes trajectory ``traj`` as BVH (conventions: this module's docstring). ``fps``: the
    frame rate; None keeps the samples if equally spaced, else resamples at
    :data:`~multiskill.trajectory.DEFAULT_FPS`."""
    from ..trajectory import DEFAULT_FPS

    h = traj.humanoid
    if fps is None:
        if len(traj) >= 2 and traj.is_uniform():
            frame_time = traj.duration / (len(traj) - 1)
            Q = traj.Q
        else:
            frame_time = 1.0 / DEFAULT_FPS
            Q = traj.sample(DEFAULT_FPS).Q
    else:
        if not (np.isfinite(fps) and fps > 0):
            raise InvalidArgumentError(f"fps: must be a positive number, got {fps!r}")
        frame_time = 1.0 / float(fps)
        Q = traj.sample(fps).Q
    joints = bvh_skeleton(h)
    motion = bvh_motion(h, Q, joints)

    def fmt(v) -> str:
        return " ".join(f"{float(x):.9f}" for x in v)

    lines: List[str] = ["HIERARCHY"]

    def emit(i: int, depth: int) -> None:
        j = joints[i]
        ind = "  " * depth
        lines.append(f"{ind}{'ROOT' if j.kind == 'root' else 'JOINT'} {j.name}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}  OFFSET {fmt(j.offset)}")
        lines.append(f"{ind}  CHANNELS {len(j.channels)} {' '.join(j.channels)}")
        for c in j.children:
            emit(c, depth + 1)
        if j.end_site is not None:
            lines.append(f"{ind}  End Site")
            lines.append(f"{ind}  {{")
            lines.append(f"{ind}    OFFSET {fmt(j.end_site)}")
            lines.append(f"{ind}  }}")
        lines.append(f"{ind}}}")

    emit(0, 0)
    lines.append("MOTION")
    lines.append(f"Frames: {len(motion)}")
    lines.append(f"Frame Time: {frame_time:.9f}")
    for row in motion:
        lines.append(" ".join(f"{v:.8f}" for v in row))
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
