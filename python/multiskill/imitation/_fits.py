"""Line, plane and axis fits (principal axes of a 3×3 scatter), and the greedy trackers
with an outlier buffer (paper §4.3.2) built on running sums, so growing a fit by one frame
costs one 3×3 eigen-decomposition."""

from __future__ import annotations

from typing import Tuple

import numpy as np


def fit_line(x: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total-least-squares line: (point, unit direction, distance of each row)."""
    c = x.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((x - c).T, bias=True) if len(x) > 1 else np.eye(3))
    d = v[:, 2]
    r = x - c
    dist = np.linalg.norm(r - np.outer(r @ d, d), axis=1)
    return c, d, dist


def fit_plane(x: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total-least-squares plane: (point, unit normal, distance of each row)."""
    c = x.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((x - c).T, bias=True) if len(x) > 1 else np.eye(3))
    nrm = v[:, 0]
    return c, nrm, np.abs((x - c) @ nrm)


def fit_axis(rotvecs: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """A line through the origin for rotation vectors r_k = θ_k u (one fixed axis u):
    (unit direction, perpendicular residual of each row in radians)."""
    w, v = np.linalg.eigh(rotvecs.T @ rotvecs)
    u = v[:, 2]
    return u, np.linalg.norm(rotvecs - np.outer(rotvecs @ u, u), axis=1)


class _Sums:
    def __init__(self, x: np.ndarray, centred: bool):
        self.s1 = np.concatenate([np.zeros((1, 3)), np.cumsum(x, axis=0)])
        self.s2 = np.concatenate([np.zeros((1, 3, 3)), np.cumsum(x[:, :, None] * x[:, None, :], axis=0)])
        self.centred = centred

    def scatter(self, i: int, j: int):
        n = j - i
        s1 = self.s1[j] - self.s1[i]
        s2 = self.s2[j] - self.s2[i]
        if not self.centred:
            return np.zeros(3), s2
        c = s1 / n
        return c, s2 / n - np.outer(c, c)


def _too_many(flags: np.ndarray, buffer: int):
    """Index of the first outlier of the first window of 2·buffer rows that holds more than
    ``buffer`` outliers, or None. (The paper's frame buffer: aberrant frames in it, not only
    consecutive ones, so a fit cannot zig-zag through a path that leaves it every few frames.)"""
    span = 2 * buffer
    if len(flags) <= buffer:
        return None
    c = np.concatenate([[0], np.cumsum(flags)])
    counts = c[np.minimum(np.arange(len(flags)) + span, len(flags))] - c[: len(flags)]
    bad = np.nonzero(counts > buffer)[0]
    if not len(bad):
        return None
    k = int(bad[0])
    return k + int(np.argmax(flags[k:]))


def track(x: np.ndarray, start: int, stop: int, kind: str, tolerance: float, buffer: int) -> int:
    """Grow a fit of ``kind`` ("line", "plane": points; "axis": rotation vectors through the
    origin) from ``start``; each new row is tested against the fit of the rows before it.
    Rows beyond ``tolerance`` are outliers; the fit ends at the first outlier of a window of
    2·``buffer`` rows holding more than ``buffer`` of them. Returns the end (exclusive).
    (Every prefix's fit at once: running sums, one batched eigen-decomposition.)"""
    seed = {"line": 2, "plane": 3, "axis": 2}[kind]
    first = min(stop, start + seed)
    if first >= stop:
        return stop
    seg = x[start:stop]
    s1 = np.cumsum(seg, axis=0)
    s2 = np.cumsum(seg[:, :, None] * seg[:, None, :], axis=0)
    js = np.arange(first, stop)  # the row tested; its fit uses rows start..j-1
    cnt = (js - start).astype(float)
    a1 = s1[js - start - 1]
    a2 = s2[js - start - 1]
    if kind == "axis":
        centre = np.zeros_like(a1)
        scatter = a2
    else:
        centre = a1 / cnt[:, None]
        scatter = a2 / cnt[:, None, None] - centre[:, :, None] * centre[:, None, :]
    _, vecs = np.linalg.eigh(scatter)
    r = x[js] - centre
    if kind == "plane":
        dist = np.abs(np.einsum("ki,ki->k", r, vecs[:, :, 0]))
    else:
        d = vecs[:, :, 2]
        along = np.einsum("ki,ki->k", r, d)
        dist = np.linalg.norm(r - along[:, None] * d, axis=1)
    cut = _too_many(dist > tolerance, buffer)
    return stop if cut is None else int(js[cut])
