"""Instantaneous values of a demonstration (paper §4.3.1), per unit time.

The paper's D_k = F_{k+1} F_k⁻¹ between two frames 1/60 s apart is as large as a tracker's
noise (2 mm, 1°), so D_k here is the one-frame displacement of a local fit: over a window
of ``window_s`` around frame k, positions and orientations (rotation vectors relative to
frame k) are fitted by least-squares lines in time; their slopes v_k, ω_k give
R_k = exp(ω_k / f) and t_k = v_k / f. D_k is taken in world axes about the hand's own
position (t_k is the hand's displacement): about the world origin, t_k = p_{k+1} − R_k p_k
would call a hand that only turns "translating" in proportion to its distance from the
origin, and labels would change when the world frame moves.

    rotational value     ρ_k = ‖R_k − I‖²_F · f²                 (≈ 2 ω², rad²/s²)
    translational value  τ_k = 2 ‖t_k‖² · f² / L²                 (≈ 2 (v / L)²)
    stationary value     σ_k = ρ_k + τ_k = ‖D_k − I‖²_F · f²      (translation scaled by 1/L)

f is the uniform rate, so the values are per unit time: the same motion at another rate
has the same values. L (metres per radian) scales translations to the rotations' units;
the calibration takes it from its templates (docs/imitation.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _rotations as rot
from .demonstration import Demonstration

__all__ = ["InstantValues", "instantaneous_values", "local_rates"]


def _offset_weights(half: float):
    """The window of each frame as (offset, weight) pairs: offsets within ``half`` frames of
    the frame. ``half`` is in frames and need not be whole: the frame that the window's edge
    cuts counts by the share of it inside, so a window is as long in seconds at any rate."""
    whole = int(math.floor(half + 1e-9))
    part = half - whole
    one = [(o, 1.0) for o in range(0, whole + 1)] + ([(whole + 1, part)] if part > 1e-9 else [])
    return [(-o, w) for o, w in one[:0:-1]] + one


def _half_frames(window_s: float, f: float) -> float:
    return max(1.0, 0.5 * window_s * f)


def local_rates(demo: Demonstration, window_s: float, with_noise_gain: bool = False):
    """Per frame: linear velocity v (m/s) and angular velocity ω (rad/s, world axes), the
    weighted least-squares slopes over a window of ``window_s`` centred on the frame, shrunk
    at the ends of the recording. ω is the
    slope of the rotation vectors of the window's frames relative to frame k (small within a
    window: a hand turns far less than 90° in it). Every frame at once, one offset at a time.
    ``with_noise_gain``: also how many times noisier each frame's values are than a full
    window's (1 but near the ends)."""
    f = demo.rate_hz
    n = len(demo)
    q = demo.quaternions
    p = demo.positions
    k = np.arange(n)
    inv = rot.conjugate(q)
    m = np.zeros(n)
    st = np.zeros(n)
    stt = np.zeros(n)
    sy = np.zeros((n, 6))
    sty = np.zeros((n, 6))
    for off, weight in _offset_weights(_half_frames(window_s, f)):
        j = k + off
        w = ((j >= 0) & (j < n)) * weight
        jj = np.clip(j, 0, n - 1)
        y = np.concatenate([p[jj] - p, rot.to_rotvec(rot.multiply(q[jj], inv))], axis=1) * w[:, None]
        m += w
        st += w * off
        stt += w * off * off
        sy += y
        sty += off * y
    den = m * stt - st * st
    slope = np.where(den[:, None] > 1e-12, (m[:, None] * sty - st[:, None] * sy) / np.where(den > 1e-12, den, 1.0)[:, None], 0.0) * f
    if with_noise_gain:
        # a slope's variance goes as 1 / Σw(t - t̄)²: a window shrunk at the recording's ends
        # spreads its frames less, and its values are that much noisier than a full window's
        spread = stt - np.where(m > 0, st * st / np.where(m > 0, m, 1.0), 0.0)
        return slope[:, :3], slope[:, 3:], float(spread.max()) / np.maximum(spread, 1e-12)
    return slope[:, :3], slope[:, 3:]


@dataclass
class InstantValues:
    """Per frame k: the three values; and the local velocities they came from."""

    stationary: np.ndarray
    rotational: np.ndarray
    translational: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    rate_hz: float
    noise_gain: np.ndarray = None  # per frame: the noise of its values against a full window's


def instantaneous_values(demo: Demonstration, length_scale_m: float, window_s: float) -> InstantValues:
    """The values of every frame over a window centred on it (``local_rates``)."""
    f = demo.rate_hz
    v, w, gain = local_rates(demo, window_s, with_noise_gain=True)
    rk = rot.to_matrix(rot.from_rotvec(w / f))
    rho = np.sum((rk - np.eye(3)) ** 2, axis=(1, 2)) * f * f
    tk = v / f
    tau = 2.0 * np.sum(tk * tk, axis=1) * f * f / (length_scale_m ** 2)
    return InstantValues(rho + tau, rho, tau, v, w, f, gain)


def smooth_poses(demo: Demonstration, window_s: float):
    """Positions and orientations (wxyz) smoothed by a local quadratic over ``window_s``
    (Savitzky–Golay, the edge frames weighted as in ``local_rates``). Near the recording's
    ends the window slides inside it and the quadratic is read off at the frame: mirroring
    the data about the end value would leave the end frame unsmoothed, with all its noise.
    The fits of the segmentation run on these, so their tolerances are of the smoothed noise."""
    n = len(demo)
    half = min(_half_frames(window_s, demo.rate_hz), (n - 1) / 2.0)
    if half < 1:
        return demo.positions.copy(), demo.quaternions.copy()
    offsets = _offset_weights(half)
    lo_off = min(o for o, _ in offsets)
    hi_off = max(o for o, _ in offsets)
    k = np.arange(n)
    shift = np.maximum(0, -(k + lo_off)) - np.maximum(0, k + hi_off - (n - 1))
    y = np.concatenate([demo.positions, rot.make_continuous(demo.quaternions)], axis=1)
    ata = np.zeros((n, 3, 3))
    aty = np.zeros((n, 3, y.shape[1]))
    for off0, weight in offsets:
        off = (off0 + shift).astype(float)
        j = k + off0 + shift
        w = ((j >= 0) & (j < n)) * weight
        basis = np.stack([np.ones(n), off, off * off], axis=1) * np.sqrt(w)[:, None]
        ata += basis[:, :, None] * basis[:, None, :]
        aty += basis[:, :, None] * (y[np.clip(j, 0, n - 1)] * np.sqrt(w)[:, None])[:, None, :]
    coef = np.linalg.solve(ata, aty)  # per frame: the quadratic in the offset from the frame
    out = coef[:, 0, :]
    return out[:, :3], rot.normalize(out[:, 3:])
