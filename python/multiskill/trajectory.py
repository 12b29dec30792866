"""``multiskill.Trajectory``: a timed sequence of configurations of one humanoid, and the
skills that made it.

    >>> import numpy as np, multiskill as ms
    >>> h = ms.Humanoid.builtin("human")
    >>> elbow = 7 + h.joint_names.index("r_elbow")
    >>> q0 = h.standing(); q1 = q0.copy(); q0[elbow] = 0.0; q1[elbow] = 1.0
    >>> traj = ms.Trajectory(h, [0.0, 2.0], [q0, q1])
    >>> traj.duration, len(traj.sample(30))
    (2.0, 61)
    >>> float(traj.at(1.0)[elbow])
    0.5

A planner hands over ``times`` (T,) and configurations ``Q`` (T, nq), and optionally the
skill sequence: a list of dicts with the keys of ``Plan.skills`` (``skill``, ``start_time``,
``duration``, ``mode_before``, ``mode_after``, and from a plan ``param`` and ``length``;
times in the trajectory's clock, seconds), which the viewer lists.

Between samples the root position and the joints are interpolated linearly and the root
orientation by slerp (:meth:`Trajectory.at`).

Velocities ``v`` and accelerations ``a`` (T, dof), ``dof = 6 + joints``, follow Pinocchio's
convention: the first six components are the root's twist in its own (local) frame, linear
then angular, so that ``pinocchio.integrate(model, q[k], v[k] * dt)`` moves along the
motion; then one per joint. They are central finite differences of the samples (the root
through the SE(3) logarithm, as ``pinocchio.difference``), zero at the first and last
sample, where planned motions start and end at rest.
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from .errors import InvalidArgumentError

__all__ = ["Trajectory", "ROOT_COLUMNS", "ROOT_TWIST_NAMES", "DEFAULT_FPS"]

PathLike = Union[str, "os.PathLike[str]"]

#: The CSV columns of the root pose, after ``time``: position, then the x, y, z, w quaternion.
ROOT_COLUMNS = ("x", "y", "z", "qx", "qy", "qz", "qw")

#: The root's part of a velocity or acceleration (Pinocchio's free-flyer order): the linear
#: (x, y, z) then the angular (rx, ry, rz) components of its twist, in the root's own frame.
ROOT_TWIST_NAMES = ("x", "y", "z", "rx", "ry", "rz")

#: The frame rate exports use when they need uniform samples and none was chosen.
DEFAULT_FPS = 30.0

_MODE_LETTERS = frozenset("sfm")


#: Keys older versions used in ``Trajectory(skills=...)``, read as today's (``Plan.skills``').
_LEGACY_SKILL_KEYS = {"name": "skill", "start": "start_time"}


def _check_fps(fps: Any, duration: float) -> None:
    """``fps`` a rate in (0, MAX_FPS] giving at most MAX_TRAJECTORY_SAMPLES samples over
    ``duration`` (the core's ranges; fps = 1e12 once asked for 32 TB)."""
    from ._native import MAX_FPS, MAX_TRAJECTORY_SAMPLES

    if isinstance(fps, bool) or not isinstance(fps, (int, float, np.integer, np.floating)):
        raise InvalidArgumentError(f"fps: expected a number, got {type(fps).__name__}")
    fps = float(fps)
    if not (0 < fps <= MAX_FPS):
        raise InvalidArgumentError(f"fps: must be a number in (0, {MAX_FPS:g}], got {fps!r}")
    samples = math.ceil(duration * fps) + 1
    if samples > MAX_TRAJECTORY_SAMPLES:
        raise InvalidArgumentError(
            f"fps: {fps:g} frames per second over {duration:.6g} s are {samples:.3g} samples, more than {MAX_TRAJECTORY_SAMPLES:.0f}"
        )


def _check_skills(skills: Optional[Sequence[Mapping[str, Any]]]) -> tuple:
    if skills is None:
        return ()
    out = []
    for i, s in enumerate(skills):
        if not isinstance(s, Mapping):
            raise InvalidArgumentError(f"skills[{i}]: expected a dict, got {type(s).__name__}")
        d = dict(s)
        for old, key in _LEGACY_SKILL_KEYS.items():
            if old in d:
                v = d.pop(old)
                if key in d and d[key] != v:
                    raise InvalidArgumentError(f"skills[{i}]: {old!r} ({v!r}) and {key!r} ({d[key]!r}) disagree; give {key!r} only")
                d.setdefault(key, v)
        for key in ("skill", "start_time", "duration"):
            if key not in d:
                raise InvalidArgumentError(f"skills[{i}]: missing {key!r} (a skill has skill, start_time, duration, mode_before, mode_after)")
        d["skill"] = str(d["skill"])
        try:
            d["start_time"] = float(d["start_time"])
            d["duration"] = float(d["duration"])
        except (TypeError, ValueError):
            raise InvalidArgumentError(f"skills[{i}]: start_time and duration must be numbers (seconds)") from None
        if not (math.isfinite(d["start_time"]) and math.isfinite(d["duration"]) and d["duration"] >= 0):
            raise InvalidArgumentError(f"skills[{i}]: start_time and duration must be finite, duration >= 0")
        for key in ("mode_before", "mode_after"):
            m = d.get(key)
            if m is not None and (not isinstance(m, str) or len(m) != 4 or not set(m) <= _MODE_LETTERS):
                raise InvalidArgumentError(f"skills[{i}].{key}: {m!r} is not a mode (four letters of s, f, m)")
            d.setdefault(key, None)
        out.append(d)
    return tuple(out)


def _slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Row-wise slerp of unit quaternions (n, 4) at fractions s (n,), shortest path."""
    dot = np.sum(q0 * q1, axis=1)
    q1 = np.where((dot < 0)[:, None], -q1, q1)
    dot = np.abs(dot)
    out = np.empty_like(q0)
    near = dot > 0.9995
    # Nearly parallel: normalised lerp is exact to rounding and avoids dividing by sin(0).
    lerp = q0 + s[:, None] * (q1 - q0)
    out[near] = lerp[near]
    far = ~near
    if np.any(far):
        th = np.arccos(np.clip(dot[far], -1.0, 1.0))
        sf = s[far]
        w0 = np.sin((1 - sf) * th) / np.sin(th)
        w1 = np.sin(sf * th) / np.sin(th)
        out[far] = w0[:, None] * q0[far] + w1[:, None] * q1[far]
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise Hamilton product of (n, 4) quaternions in x, y, z, w order."""
    av, aw = a[:, :3], a[:, 3:]
    bv, bw = b[:, :3], b[:, 3:]
    return np.hstack([aw * bv + bw * av + np.cross(av, bv), aw * bw - np.sum(av * bv, axis=1, keepdims=True)])


def _rotate_inverse(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise R(quat)ᵀ v for unit (n, 4) quaternions (x, y, z, w) and (n, 3) vectors."""
    u, w = -quat[:, :3], quat[:, 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _difference(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Row-wise ``pinocchio.difference`` for a free-flyer root: (n, nq) pairs → (n, dof)
    tangents at ``q0``. The root part is log6(M0⁻¹ M1), linear then angular; joints subtract."""
    rel = _quat_mul(q0[:, 3:7] * np.array([-1.0, -1.0, -1.0, 1.0]), q1[:, 3:7])
    rel = np.where(rel[:, 3:] < 0, -rel, rel)  # the short way round
    s = np.linalg.norm(rel[:, :3], axis=1)
    theta = 2.0 * np.arctan2(s, rel[:, 3])
    # θ / s → 2 / w as s → 0 (and w → 1): no division by zero at rest.
    k = np.where(s > 1e-12, theta / np.where(s > 1e-12, s, 1.0), 2.0 / np.maximum(rel[:, 3], 1e-300))
    w = rel[:, :3] * k[:, None]
    p = _rotate_inverse(q0[:, 3:7], q1[:, :3] - q0[:, :3])
    # V(ω)⁻¹ p = p − ½ ω×p + c ω×(ω×p), c = (1 − θ sin θ / (2 (1 − cos θ))) / θ²; its series
    # near 0, where the closed form loses its digits.
    th2 = theta * theta
    small = theta < 1e-3
    safe = np.where(small, 1.0, theta)
    c = np.where(small, 1.0 / 12.0 + th2 / 720.0, (1.0 - safe * np.sin(safe) / (2.0 * (1.0 - np.cos(safe)))) / (safe * safe))
    wxp = np.cross(w, p)
    lin = p - 0.5 * wxp + c[:, None] * np.cross(w, wxp)
    return np.hstack([lin, w, q1[:, 7:] - q0[:, 7:]])


def _central(fwd: np.ndarray, bwd: np.ndarray, h1: np.ndarray, h0: np.ndarray) -> np.ndarray:
    """Second-order central difference on uneven steps: the derivative at a sample from the
    displacement ``fwd`` to the next one (``h1`` s later) and ``bwd`` to the previous one
    (``h0`` s earlier), both in the sample's tangent space."""
    h0, h1 = h0[:, None], h1[:, None]
    return (h0 * h0 * fwd - h1 * h1 * bwd) / (h0 * h1 * (h0 + h1))


class Trajectory:
    """A motion of humanoid ``humanoid``: ``times`` (T,) strictly increasing seconds and
    configurations ``Q`` (T, nq), ``q = [x, y, z, qx, qy, qz, qw, joints...]``.

    ``skills`` (optional): the skill sequence, a list of dicts with the keys of
    ``Plan.skills``: ``skill`` (its name), ``start_time``, ``duration`` (seconds, the
    trajectory's clock) and ``mode_before`` / ``mode_after`` (mode strings such as
    ``"ssff"``); extra keys (``param``, ``length``) are kept. The keys of earlier versions,
    ``name`` and ``start``, are read as ``skill`` and ``start_time``.

    Root quaternions are normalised on construction; ``times`` and ``Q`` are read-only.
    """

    def __init__(self, humanoid, times, Q, skills: Optional[Sequence[Mapping[str, Any]]] = None) -> None:
        t = np.array(times, dtype=float, copy=True)
        q = np.array(Q, dtype=float, copy=True)
        if t.ndim != 1 or len(t) < 1:
            raise InvalidArgumentError(f"times: expected a (T,) array with T >= 1, got shape {t.shape}")
        if q.ndim != 2 or q.shape != (len(t), humanoid.nq):
            raise InvalidArgumentError(f"Q: expected shape ({len(t)}, {humanoid.nq}) (T, nq), got {q.shape}")
        if not np.all(np.isfinite(t)):
            raise InvalidArgumentError("times: every time must be finite")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise InvalidArgumentError(f"times: must be strictly increasing (times[{k}] = {t[k]!r}, times[{k + 1}] = {t[k + 1]!r})")
        if not np.all(np.isfinite(q)):
            row = int(np.argmax(~np.all(np.isfinite(q), axis=1)))
            raise InvalidArgumentError(f"Q: row {row} is not finite")
        n = np.linalg.norm(q[:, 3:7], axis=1)
        if np.any(n < 1e-9):
            raise InvalidArgumentError(f"Q: row {int(np.argmax(n < 1e-9))} has a zero root quaternion")
        q[:, 3:7] /= n[:, None]
        t.setflags(write=False)
        q.setflags(write=False)
        self._h = humanoid
        self._t = t
        self._q = q
        self._skills = _check_skills(skills)
        self._v: Optional[np.ndarray] = None
        self._a: Optional[np.ndarray] = None

    # --- data ----------------------------------------------------------------------------

    @property
    def humanoid(self):
        """The humanoid the configurations belong to."""
        return self._h

    @property
    def times(self) -> np.ndarray:
        """(T,) sample times, seconds."""
        return self._t

    @property
    def Q(self) -> np.ndarray:
        """(T, nq) configurations."""
        return self._q

    @property
    def v(self) -> np.ndarray:
        """(T, dof) velocities, Pinocchio's convention: the root's twist in its own frame
        (linear, angular: :data:`ROOT_TWIST_NAMES`), then the joints' rates. Central
        differences of the samples (``pinocchio.difference`` on the root), zero at the first
        and last sample (the motion starts and ends at rest). Read-only."""
        if self._v is None:
            self._v = self._derivative_of_q()
        return self._v

    @property
    def a(self) -> np.ndarray:
        """(T, dof) accelerations: the central differences of :attr:`v` (as Pinocchio's
        ``a`` is the rate of its ``v``), zero at the first and last sample. Read-only."""
        if self._a is None:
            v, t = self.v, self._t
            a = np.zeros_like(v)
            if len(t) >= 3:
                a[1:-1] = _central(v[2:] - v[1:-1], v[:-2] - v[1:-1], t[2:] - t[1:-1], t[1:-1] - t[:-2])
            a.setflags(write=False)
            self._a = a
        return self._a

    def _derivative_of_q(self) -> np.ndarray:
        q, t = self._q, self._t
        v = np.zeros((len(t), q.shape[1] - 1))
        if len(t) >= 3:
            mid = q[1:-1]
            v[1:-1] = _central(_difference(mid, q[2:]), _difference(mid, q[:-2]), t[2:] - t[1:-1], t[1:-1] - t[:-2])
        v.setflags(write=False)
        return v

    @property
    def skills(self) -> List[Dict[str, Any]]:
        """The skill sequence (a copy): dicts with skill, start_time, duration, mode_before,
        mode_after (and what else was given: a plan's param and length), as ``Plan.skills``."""
        return [dict(s) for s in self._skills]

    @property
    def start_time(self) -> float:
        return float(self._t[0])

    @property
    def end_time(self) -> float:
        return float(self._t[-1])

    @property
    def duration(self) -> float:
        """``times[-1] - times[0]``, seconds."""
        return float(self._t[-1] - self._t[0])

    def __len__(self) -> int:
        return len(self._t)

    def __repr__(self) -> str:
        sk = f", {len(self._skills)} skills" if self._skills else ""
        return f"<Trajectory {self._h.name!r}: {len(self)} samples, {self.duration:.3f} s{sk}>"

    @property
    def column_names(self) -> List[str]:
        """The CSV header: ``time``, the root columns ``x, y, z, qx, qy, qz, qw``, then one
        column per joint, named as in ``humanoid.joint_names``."""
        return ["time", *ROOT_COLUMNS, *self._h.joint_names]

    @property
    def velocity_names(self) -> List[str]:
        """What each column of :attr:`v` and :attr:`a` is: :data:`ROOT_TWIST_NAMES`, then the
        joint names."""
        return [*ROOT_TWIST_NAMES, *self._h.joint_names]

    def is_uniform(self, rtol: float = 1e-9) -> bool:
        """Whether the samples are equally spaced in time."""
        if len(self._t) < 3:
            return True
        d = np.diff(self._t)
        return bool(np.all(np.abs(d - d.mean()) <= rtol * max(1.0, abs(d.mean()))))

    # --- interpolation -------------------------------------------------------------------

    def at(self, t) -> np.ndarray:
        """The configuration at time ``t`` (a scalar: (nq,); an array: (n, nq)). Times outside
        ``[start_time, end_time]`` hold the first or last configuration."""
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        T = self._t
        if len(T) == 1:
            out = np.repeat(self._q, len(ts), axis=0)
        else:
            tc = np.clip(ts, T[0], T[-1])
            i = np.clip(np.searchsorted(T, tc, side="right") - 1, 0, len(T) - 2)
            s = (tc - T[i]) / (T[i + 1] - T[i])
            a, b = self._q[i], self._q[i + 1]
            out = a + s[:, None] * (b - a)
            out[:, 3:7] = _slerp(a[:, 3:7], b[:, 3:7], s)
        return out[0] if np.ndim(t) == 0 else out

    def sample(self, fps: float) -> "Trajectory":
        """The trajectory resampled at ``fps`` frames per second: times ``start_time + k / fps``
        for ``k = 0 .. ceil(duration * fps)`` (the last frame may lie up to one frame past
        ``end_time``, holding the final configuration). Skills are kept."""
        _check_fps(fps, self.duration)
        fps = float(fps)
        n = int(math.ceil(self.duration * fps - 1e-9)) + 1
        times = self.start_time + np.arange(n) / fps
        return Trajectory(self._h, times, self.at(times), self._skills)

    def skill_at(self, t: float) -> Optional[int]:
        """The index into :attr:`skills` of the skill running at time ``t`` (the last one that
        started at or before ``t`` and has not ended), or None. Times within 1e-9 s of a
        boundary count as on it (key times are rounded), so the skill starting there wins."""
        current = None
        for k, s in enumerate(self._skills):
            if s["start_time"] - 1e-9 <= t <= s["start_time"] + s["duration"] + 1e-9:
                current = k
        return current

    def modes(self) -> List[str]:
        """The mode string of every sample (``humanoid.mode``)."""
        return [self._h.mode(q) for q in self._q]

    # --- exports -------------------------------------------------------------------------

    def to_csv(self, path: PathLike, velocities: bool = False) -> None:
        """Writes the CSV file (:attr:`column_names` as header, one row per sample, every
        number written so that it reads back exactly); with ``velocities``, :attr:`v` and
        :attr:`a` follow as columns ``v_<name>``, ``a_<name>`` (:attr:`velocity_names`). See
        :mod:`multiskill.export.csv`."""
        from .export.csv import write_csv

        write_csv(self, path, velocities=velocities)

    @classmethod
    def from_csv(cls, humanoid, path: PathLike, skills: Optional[Sequence[Mapping[str, Any]]] = None) -> "Trajectory":
        """Reads a CSV file written by :meth:`to_csv` (or any with the same header, in any
        column order). Raises :class:`~multiskill.errors.ParseError` naming the file and
        column when the header does not name exactly the model's columns."""
        from .export.csv import read_csv

        times, Q = read_csv(humanoid, path)
        return cls(humanoid, times, Q, skills)

    def to_bvh(self, path: PathLike, fps: Optional[float] = None) -> None:
        """Writes a BVH animation (see :mod:`multiskill.export.bvh` for the hierarchy, channel
        order and axes). ``fps``: the frame rate; None keeps the samples if they are equally
        spaced and resamples at :data:`DEFAULT_FPS` otherwise."""
        from .export.bvh import write_bvh

        write_bvh(self, path, fps=fps)

    def to_gltf(self, path: PathLike, scene=None) -> None:
        """Writes a binary glTF 2.0 file (.glb) with the animated body, and ``scene``'s
        obstacles if given (see :mod:`multiskill.export.gltf`)."""
        from .export.gltf import write_gltf

        write_gltf(self, path, scene=scene)
