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

from dataclasses import dataclass

import numpy as np

from . import _rotations as rot
from .demonstration import Demonstration

__all__ = ["InstantValues", "instantaneous_values", "local_rates"]


def _window_bounds(n: int, half: int, side: int):
    """Frames [lo, hi) of each frame's window: k-half..k+half (side 0), k..k+2·half (side +1,
    ahead of k) or k-2·half..k (side -1, behind it); shrunk at the ends of the recording."""
    k = np.arange(n)
    lo = k - half * (1 + side)
    hi = k + half * (1 - side)
    return np.clip(lo, 0, n - 1), np.clip(hi, 0, n - 1) + 1


def _window_slopes(y: np.ndarray, half: int, f: float, side: int = 0) -> np.ndarray:
    """Least-squares slope (per second) of each column over each frame's window
    (``_window_bounds``)."""
    n = len(y)
    c = np.concatenate([np.zeros((1, y.shape[1])), np.cumsum(y, axis=0)])
    idx = np.arange(n, dtype=float)
    ci = np.concatenate([[0.0], np.cumsum(idx)])
    cii = np.concatenate([[0.0], np.cumsum(idx * idx)])
    cy = np.concatenate([np.zeros((1, y.shape[1])), np.cumsum(y * idx[:, None], axis=0)])
    lo, hi = _window_bounds(n, half, side)
    m = (hi - lo).astype(float)
    sx = ci[hi] - ci[lo]
    sxx = cii[hi] - cii[lo]
    sy = c[hi] - c[lo]
    sxy = cy[hi] - cy[lo]
    den = (m * sxx - sx * sx)
    den = np.where(den > 0, den, np.inf)
    out = (m[:, None] * sxy - sx[:, None] * sy) / den[:, None]
    return out * f


def local_rates(demo: Demonstration, window_s: float, side: int = 0):
    """Per frame: linear velocity v (m/s) and angular velocity ω (rad/s, world axes), fitted
    over a window centred on the frame (side 0), ahead of it (+1) or behind it (-1)."""
    f = demo.rate_hz
    half = max(1, int(round(0.5 * window_s * f)))
    v = _window_slopes(demo.positions, half, f, side)
    # ω from the slope of the rotation vectors of the window's frames relative to frame k
    # (small within a window: a hand turns far less than 90° in it); every frame at once, one
    # offset within the window at a time
    n = len(demo)
    q = demo.quaternions
    lo, hi = _window_bounds(n, half, side)
    k = np.arange(n)
    inv = rot.conjugate(q)
    m = np.zeros(n)
    st = np.zeros(n)
    stt = np.zeros(n)
    sr = np.zeros((n, 3))
    str_ = np.zeros((n, 3))
    for off in range(-2 * half, 2 * half + 1):
        j = k + off
        ok = (j >= lo) & (j < hi)
        if not ok.any():
            continue
        jj = np.clip(j, 0, n - 1)
        rel = rot.to_rotvec(rot.multiply(q[jj], inv)) * ok[:, None]
        t = off * ok
        m += ok
        st += t
        stt += t * t
        sr += rel
        str_ += t[:, None] * rel
    den = m * stt - st * st
    omega = np.where(den[:, None] > 0, (m[:, None] * str_ - st[:, None] * sr) / np.where(den > 0, den, 1.0)[:, None], 0.0) * f
    return v, omega


@dataclass
class InstantValues:
    """Per frame k: the three values; and the local velocities they came from."""

    stationary: np.ndarray
    rotational: np.ndarray
    translational: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    rate_hz: float


def instantaneous_values(demo: Demonstration, length_scale_m: float, window_s: float, side: int = 0) -> InstantValues:
    """The values of every frame over a window centred on it (side 0), ahead of it (+1) or
    behind it (-1): see ``local_rates``."""
    f = demo.rate_hz
    v, w = local_rates(demo, window_s, side)
    rk = rot.to_matrix(rot.from_rotvec(w / f))
    rho = np.sum((rk - np.eye(3)) ** 2, axis=(1, 2)) * f * f
    tk = v / f
    tau = 2.0 * np.sum(tk * tk, axis=1) * f * f / (length_scale_m ** 2)
    return InstantValues(rho + tau, rho, tau, v, w, f)


def _savgol_centre_weights(half: int) -> np.ndarray:
    x = np.arange(-half, half + 1, dtype=float)
    return np.linalg.pinv(np.stack([np.ones_like(x), x, x * x], axis=1))[0]


def smooth_poses(demo: Demonstration, window_s: float):
    """Positions and orientations (wxyz) smoothed by a local quadratic over ``window_s``
    (Savitzky–Golay; the ends mirrored about the end value). The fits of the segmentation
    run on these, so their tolerances are of the smoothed noise."""
    half = max(1, int(round(0.5 * window_s * demo.rate_hz)))
    half = min(half, (len(demo) - 1) // 2)
    if half < 1:
        return demo.positions.copy(), demo.quaternions.copy()
    w = _savgol_centre_weights(half)[::-1]

    def run(y):
        yp = np.concatenate([2 * y[0] - y[half:0:-1], y, 2 * y[-1] - y[-2:-half - 2:-1]])
        return np.stack([np.convolve(yp[:, c], w, mode="valid") for c in range(y.shape[1])], axis=1)
    return run(demo.positions), rot.normalize(run(rot.make_continuous(demo.quaternions)))
