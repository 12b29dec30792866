"""Demonstrations with known segments (the benchmark's and the tests' ground truth).

A random sequence of the six constraint types (no two equal neighbours: they would be one
segment), each with random geometry and duration; every motion starts and ends at rest
(speed ramps of 60-120 ms), as a hand does between constrained sub-motions. The tracker adds
Gaussian noise of ``noise_m`` per coordinate and ``noise_deg`` per rotation-vector component,
updates at a random 20-40 Hz and writes rows at 60 Hz holding its last value (sample and
hold), with dropouts (rows with no pose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from . import _rotations as rot
from .demonstration import Demonstration

__all__ = ["SyntheticDemo", "synthetic", "GENERATED_TYPES", "template_motion"]

GENERATED_TYPES = ("stationary", "rotation", "translation", "rotation_axis", "translation_line", "translation_plane")


@dataclass
class SyntheticDemo:
    """``demonstration`` (resampled), the raw tracker rows (``raw_times``, ``raw_positions``,
    ``raw_quaternions``; NaN rows are dropouts) and ``truth``: one dict per segment (t0, t1,
    type, geometry with ``line``/``plane``/``axis`` as in the segments format)."""

    demonstration: Demonstration
    raw_times: np.ndarray
    raw_positions: np.ndarray
    raw_quaternions: np.ndarray
    truth: List[Dict[str, Any]]

    def labels(self, times) -> np.ndarray:
        t = np.asarray(times, float)
        starts = np.array([s["t0"] for s in self.truth])
        i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.truth) - 1)
        return np.array([self.truth[k]["type"] for k in i], dtype=object)

    def boundaries(self) -> np.ndarray:
        return np.array([s["t0"] for s in self.truth[1:]])


def _unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _perp_basis(n: np.ndarray):
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def _progress(tau: np.ndarray, duration: float, ramp: float) -> np.ndarray:
    """s(τ) ∈ [0, 1]: speed ramps up over ``ramp`` (raised cosine), holds, ramps down."""
    fine = np.linspace(0.0, duration, 2001)
    up = np.clip(fine / ramp, 0, 1)
    down = np.clip((duration - fine) / ramp, 0, 1)
    speed = 0.5 * (1 - np.cos(np.pi * np.minimum(up, down)))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))])
    s /= s[-1]
    return np.interp(tau, fine, s)


def _segment(kind: str, rng, p0: np.ndarray, q0: np.ndarray, time_scale: float = 1.0):
    """(duration, pose(τ) -> (p (m,3), q (m,4)), geometry) of one segment starting at p0, q0."""
    if kind == "stationary":
        dur = rng.uniform(0.4, 1.0)
        return dur, (lambda tau: (np.repeat(p0[None], len(tau), 0), np.repeat(q0[None], len(tau), 0))), {}
    dur = rng.uniform(0.8, 1.8)
    ramp = rng.uniform(0.06, 0.12)
    speed = rng.uniform(0.15, 0.40)  # m/s, while at speed
    omega = math.radians(rng.uniform(60.0, 120.0))  # rad/s
    # patterns large against the tracker's noise: lines ≥ 15 cm, turns 70-180°
    travel = max(speed * (dur - ramp), 0.15)
    turn = float(np.clip(omega * (dur - ramp), math.radians(70.0), math.radians(180.0)))
    hold_q = lambda tau: np.repeat(q0[None], len(tau), 0)  # noqa: E731
    hold_p = lambda tau: np.repeat(p0[None], len(tau), 0)  # noqa: E731
    if kind == "translation_line":
        d = _unit(rng)
        return dur, (lambda tau: (p0 + np.outer(_progress(tau, dur, ramp) * travel, d), hold_q(tau))), \
            {"line": {"point": p0.copy(), "direction": d}}
    if kind == "translation":
        # a helix of a tight radius: no piece of it is a line or a plane at the scale of the
        # fit tolerances (it twists out of every plane within a few centimetres)
        n = _unit(rng)
        e1, e2 = _perp_basis(n)
        radius = rng.uniform(0.04, 0.06)
        rise = radius * rng.uniform(0.3, 0.5)
        sweep = max(travel / math.hypot(radius, rise), 2 * np.pi)
        phi0 = rng.uniform(0, 2 * np.pi)
        centre = p0 - radius * (math.cos(phi0) * e1 + math.sin(phi0) * e2)

        def pose(tau):
            phi = phi0 + _progress(tau, dur, ramp) * sweep
            p = centre + radius * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2)) + np.outer(rise * (phi - phi0), n)
            return p, hold_q(tau)
        return dur, pose, {}
    if kind == "translation_plane":
        # an arc of 180-300°: wider than a line across its chord by at least its radius
        n = _unit(rng)
        e1, e2 = _perp_basis(n)
        radius = rng.uniform(0.10, 0.20)
        sweep = math.radians(rng.uniform(180.0, 300.0))
        phi0 = rng.uniform(0, 2 * np.pi)
        centre = p0 - radius * (math.cos(phi0) * e1 + math.sin(phi0) * e2)

        def pose(tau):
            phi = phi0 + _progress(tau, dur, ramp) * sweep
            return centre + radius * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2)), hold_q(tau)
        return dur, pose, {"plane": {"point": p0.copy(), "normal": n}}
    if kind == "rotation_axis":
        u = _unit(rng)
        return dur, (lambda tau: (hold_p(tau), rot.multiply(rot.from_rotvec(np.outer(_progress(tau, dur, ramp) * turn, u)), q0[None]))), \
            {"axis": {"point": p0.copy(), "direction": u, "angle_rad": turn}}
    # rotation about an axis that itself swings, by 1.5-2.5 times the turn (at least 120°):
    # no piece of it turns about one axis for long
    u0 = _unit(rng)
    w = _unit(rng)
    w = w - (w @ u0) * u0
    w /= np.linalg.norm(w)
    swing = max(math.radians(120.0), turn * rng.uniform(1.5, 2.5))
    fine = np.linspace(0.0, dur, 801)
    s = _progress(fine, dur, ramp)
    ds = np.diff(s)
    qs = [q0]
    for k in range(len(ds)):
        frac = 0.5 * (s[k] + s[k + 1])
        axis = math.cos(swing * frac) * u0 + math.sin(swing * frac) * w
        qs.append(rot.normalize(rot.multiply(rot.from_rotvec(axis * ds[k] * turn), qs[-1])))
    qs = rot.make_continuous(np.array(qs))

    def pose(tau):
        x = np.interp(tau, fine, np.arange(len(fine)))
        i = np.clip(x.astype(int), 0, len(fine) - 2)
        return hold_p(tau), rot.slerp(qs[i], qs[i + 1], x - i)
    return dur, pose, {}


def synthetic(seed: int, segments: Tuple[int, int] = (4, 7), rate_hz: float = 60.0, noise_m: float = 0.002,
              noise_deg: float = 1.0, tracker_hz: Tuple[float, float] = (20.0, 40.0), dropouts: int = 2,
              types: Optional[Tuple[str, ...]] = None) -> SyntheticDemo:
    """One random demonstration with known segments (the same seed, the same demonstration)."""
    rng = np.random.default_rng(seed)
    kinds = list(types or GENERATED_TYPES)
    count = int(rng.integers(segments[0], segments[1] + 1))
    seq: List[str] = []
    while len(seq) < count:
        k = kinds[int(rng.integers(len(kinds)))]
        if not seq or k != seq[-1]:
            seq.append(k)
    p = rng.uniform(-0.5, 0.5, size=3) + np.array([0.0, 0.0, 1.0])
    q = rot.random_rotation(rng)
    parts = []
    t = 0.0
    truth = []
    for kind in seq:
        dur, pose, geo = _segment(kind, rng, p, q)
        parts.append((t, dur, pose))
        truth.append({"t0": t, "t1": t + dur, "type": kind, "geometry": geo})
        end_p, end_q = pose(np.array([dur]))
        p, q = end_p[0], end_q[0]
        t += dur
    total = t
    # the tracker: updates at its own rate, rows at rate_hz hold the last update
    upd_hz = rng.uniform(*tracker_hz)
    upd_t = np.arange(0.0, total + 1e-9, 1.0 / upd_hz)
    up_p = np.empty((len(upd_t), 3))
    up_q = np.empty((len(upd_t), 4))
    for start, dur, pose in parts:
        m = (upd_t >= start) & (upd_t <= start + dur + 1e-12)
        if m.any():
            up_p[m], up_q[m] = pose(upd_t[m] - start)
    up_p += rng.normal(scale=noise_m, size=up_p.shape)
    up_q = rot.multiply(rot.from_rotvec(rng.normal(scale=math.radians(noise_deg), size=(len(upd_t), 3))), up_q)
    row_t = np.arange(0.0, total + 1e-9, 1.0 / 60.0)
    held = np.clip(np.searchsorted(upd_t, row_t, side="right") - 1, 0, len(upd_t) - 1)
    row_p = up_p[held].copy()
    row_q = up_q[held].copy()
    for _ in range(dropouts):
        a = rng.uniform(0.05, 0.95) * total
        gone = (row_t >= a) & (row_t < a + rng.uniform(0.05, 0.15))
        row_p[gone] = np.nan
        row_q[gone] = np.nan
    demo = Demonstration.from_samples(row_t, row_p, row_q, rate_hz=rate_hz, source=None)
    return SyntheticDemo(demo, row_t, row_p, row_q, truth)


def template_motion(kind: str, seed: int, duration: float = 3.0, noise_m: float = 0.002, noise_deg: float = 1.0) -> Demonstration:
    """A calibration template with the tracker of :func:`synthetic`: ``stationary``,
    ``rotation`` (about one axis through the hand) or ``translation`` (along one line)."""
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(-0.5, 0.5, size=3) + np.array([0.0, 0.0, 1.0])
    q0 = rot.random_rotation(rng)
    t = np.arange(0.0, duration + 1e-9, 1.0 / 60.0)
    upd_hz = rng.uniform(20.0, 40.0)
    upd_t = np.arange(0.0, duration + 1e-9, 1.0 / upd_hz)
    speed = rng.uniform(0.15, 0.40)
    omega = math.radians(rng.uniform(50.0, 120.0))
    # a back-and-forth at constant speed magnitude (a template keeps moving)
    phase = 2 * np.pi * upd_t / duration
    s = np.sin(phase) * duration / (2 * np.pi)
    if kind == "stationary":
        up_p = np.repeat(p0[None], len(upd_t), 0)
        up_q = np.repeat(q0[None], len(upd_t), 0)
    elif kind == "rotation":
        u = _unit(rng)
        up_p = np.repeat(p0[None], len(upd_t), 0)
        up_q = rot.multiply(rot.from_rotvec(np.outer(s * omega * 1.4, u)), q0[None])
    elif kind == "translation":
        d = _unit(rng)
        up_p = p0 + np.outer(s * speed * 1.4, d)
        up_q = np.repeat(q0[None], len(upd_t), 0)
    else:
        raise ValueError(kind)
    up_p = up_p + rng.normal(scale=noise_m, size=up_p.shape)
    up_q = rot.multiply(rot.from_rotvec(rng.normal(scale=math.radians(noise_deg), size=(len(upd_t), 3))), up_q)
    held = np.clip(np.searchsorted(upd_t, t, side="right") - 1, 0, len(upd_t) - 1)
    return Demonstration.from_samples(t, up_p[held], up_q[held], source=f"synthetic {kind} template (seed {seed})")
