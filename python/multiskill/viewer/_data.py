"""What every view of a motion shows, computed once: body meshes, obstacles, the target,
body poses, COM, support polygons, modes and end-effector paths at each sample."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

from .._body import END_EFFECTORS, Mesh, body_meshes, held_mesh, obstacle_meshes, skeleton

__all__ = ["Motion", "prepare", "BODY_RGB", "OBSTACLE_RGB", "TARGET_RGB", "TRACE_RGB", "COM_RGB", "SUPPORT_RGB"]

BODY_RGB = (230, 140, 64)
OBSTACLE_RGB = (140, 153, 173)
# A held object (a relocation's cup): water blue, apart from the obstacles.
HELD_RGB = (70, 140, 220)
# A second motion beside the main one (the simulated motion of a plan): teal, translucent.
GHOST_RGB = (60, 170, 150)
TARGET_RGB = (220, 30, 40)
COM_RGB = (40, 90, 220)
SUPPORT_RGB = (30, 160, 90)
#: One colour per end-effector trace: left hand, right hand, left foot, right foot.
TRACE_RGB = {"left_hand": (150, 60, 200), "right_hand": (220, 40, 120), "left_foot": (40, 140, 200), "right_foot": (30, 170, 150)}


@dataclass
class Motion:
    """The data of one view: ``bodies`` (names), ``meshes`` {body: [Mesh] in its frame},
    ``obstacles`` ([Mesh], world), ``target`` (3,) or None and ``tolerance``; per sample
    (T of them at ``times``): ``Q``, ``poses`` (T, nb, 4, 4) world, ``com`` (T, 3),
    ``support`` ([(m, 2)]), ``com_margin`` (T,) signed distance of the COM to the polygon's
    edge, ``modes``; ``ee_paths`` {frame: (T, 3)}; ``skills`` (list of dicts); ``held``: a
    relocation's held object, (palm frame, Mesh in that frame), or None."""

    h: object
    scene: object
    trajectory: object
    bodies: List[str]
    meshes: Dict[str, List[Mesh]]
    obstacles: List[Mesh]
    target: Optional[np.ndarray]
    tolerance: float
    times: np.ndarray
    Q: np.ndarray
    poses: np.ndarray
    com: np.ndarray
    support: List[np.ndarray]
    com_margin: np.ndarray
    modes: List[str]
    ee_paths: Dict[str, np.ndarray]
    skills: List[dict]
    held: Optional[Tuple[str, Mesh]] = None

    def held_vertices(self, q: np.ndarray) -> Optional[np.ndarray]:
        """The held object's mesh vertices in the world at configuration ``q``, or None."""
        if self.held is None:
            return None
        frame, mesh = self.held
        T = np.asarray(self.h.fk(q)[frame], dtype=float)
        return mesh.vertices @ T[:3, :3].T + T[:3, 3]

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds of the body over the motion, obstacles and target."""
        pts = [self.poses[:, :, :3, 3].reshape(-1, 3)]
        for b, ms in self.meshes.items():
            k = self.bodies.index(b)
            for m in ms:
                # the mesh at the first and last sample is enough for the bounds' purpose
                for t in (0, len(self.times) - 1):
                    T = self.poses[t, k]
                    pts.append(m.vertices @ T[:3, :3].T + T[:3, 3])
        pts += [m.vertices for m in self.obstacles]
        if self.target is not None:
            pts.append(self.target[None])
        P = np.vstack(pts)
        return np.stack([P.min(axis=0), P.max(axis=0)])


def prepare(h, scene=None, trajectory=None, fps: Optional[float] = None, segments: int = 16) -> Motion:
    """The :class:`Motion` of ``trajectory`` (resampled at ``fps`` if given) in ``scene``;
    with no trajectory, the humanoid standing at the scene's start (one sample)."""
    from .._scene import Scene
    from ..trajectory import Trajectory

    if scene is None:
        scene = Scene.empty()
    if trajectory is None:
        trajectory = Trajectory(h, [0.0], [scene.start(h)])
    elif fps is not None and len(trajectory) > 1:
        trajectory = trajectory.sample(fps)
    sk = skeleton(h)
    bodies = list(sk.bodies)
    Q = np.asarray(trajectory.Q)
    poses = h.fk_batch(Q, frames=bodies)
    ee = [f for f in END_EFFECTORS if f in h.frame_names]
    eeP = h.fk_batch(Q, frames=ee)[:, :, :3, 3]
    support, margin = [], []
    for q in Q:
        poly, d = scene.support_polygon(h, q)
        support.append(np.asarray(poly))
        margin.append(float(d))
    task = scene.task
    return Motion(
        h=h,
        scene=scene,
        trajectory=trajectory,
        bodies=bodies,
        meshes=body_meshes(h, segments=segments),
        obstacles=obstacle_meshes(scene),
        target=None if task is None else np.asarray(task.target, dtype=float),
        tolerance=0.0 if task is None else float(task.tolerance),
        times=np.asarray(trajectory.times),
        Q=Q,
        poses=poses,
        com=h.com_batch(Q),
        support=support,
        com_margin=np.array(margin),
        modes=trajectory.modes(),
        ee_paths={f: eeP[:, i] for i, f in enumerate(ee)},
        skills=trajectory.skills,
        held=held_mesh(scene, segments=segments),
    )


def key_times(traj, frames: Optional[int] = None) -> np.ndarray:
    """Times of the key postures of a film strip: with skills, each skill's start and the
    last one's end (at most 8); otherwise ``frames`` (default 5) evenly spaced, start and end
    included. A single-sample trajectory has one key time."""
    if len(traj) == 1:
        return np.array([traj.start_time])
    sk = traj.skills
    if frames is None and sk:
        ts = sorted({round(s["start_time"], 9) for s in sk} | {round(sk[-1]["start_time"] + sk[-1]["duration"], 9)})
        ts = [t for t in ts if traj.start_time - 1e-9 <= t <= traj.end_time + 1e-9]
        if len(ts) >= 2:
            if len(ts) > 8:
                ts = [ts[i] for i in np.linspace(0, len(ts) - 1, 8).round().astype(int)]
            return np.array(ts)
    n = 5 if frames is None else max(1, int(frames))
    return np.linspace(traj.start_time, traj.end_time, n)
