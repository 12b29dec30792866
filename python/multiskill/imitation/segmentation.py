"""Segmentation of a demonstration by constraint type (paper §4.3.1–4.3.2; docs/imitation.md).

0. The demonstration's time scale against the calibration's templates (its pace): every time
   in the method (windows, buffers, the values' ceilings, and the instants it samples the
   tracker's updates at: ``grid_rate``) is in units of it.
1. Per frame, the decision tree of Fig. 15 on the instantaneous values: stationary
   (σ < τ_s), else rotation only (τ < τ_t), else translation only (ρ < τ_r), else free.
2. Runs no longer than the outlier buffer are absorbed by their neighbours.
3. Within rotation-only runs, greedy axis fits with the buffer τ_rbuf find patterned
   rotations (rotation_axis); within translation-only runs, greedy line and plane fits with
   τ_tbuf find translation_line / translation_plane. Free runs (rotating and translating)
   get the axis fits too: a fixed axis there is a rotation about a line in space (a door, a
   pour). What no pattern covers keeps the basic type.
4. The final filter merges neighbours of one type (patterned ones when one fit covers both).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..errors import InvalidArgumentError, ParseError
from . import _fits
from . import _rotations as rot
from .calibration import Calibration, _short, default_calibration, moving_rate, read_json
from .demonstration import Demonstration
from .values import instantaneous_values, smooth_poses

__all__ = ["Segment", "Segmentation", "segment", "time_scale", "TYPES", "FORMAT", "VERSION"]

FORMAT = "multiskill.segments"
VERSION = 1
TYPES = ("stationary", "rotation", "translation", "rotation_axis", "translation_line", "translation_plane", "free")
_BASIC = {0: "stationary", 1: "rotation", 2: "translation", 3: "free"}


@dataclass
class Segment:
    """One constrained sub-motion: frames [t0, t1], its type, its end poses and geometry
    (``{}``, ``{"axis": {point, direction, angle_rad}}``, ``{"line": {point, direction}}`` or
    ``{"plane": {point, normal}}``; numpy arrays in Python, lists in JSON)."""

    t0: float
    t1: float
    type: str
    start_position: np.ndarray
    start_quaternion: np.ndarray
    end_position: np.ndarray
    end_quaternion: np.ndarray
    geometry: Dict[str, Dict[str, Any]] = field(default_factory=dict)

    def to_dict(self) -> Dict[str, Any]:
        geo = {k: {n: (v.tolist() if isinstance(v, np.ndarray) else float(v)) for n, v in g.items()} for k, g in self.geometry.items()}
        return {"t0": float(self.t0), "t1": float(self.t1), "type": self.type,
                "start": {"position": self.start_position.tolist(), "quaternion_wxyz": self.start_quaternion.tolist()},
                "end": {"position": self.end_position.tolist(), "quaternion_wxyz": self.end_quaternion.tolist()},
                "geometry": geo}

    @classmethod
    def from_dict(cls, d: Dict[str, Any], where: str) -> "Segment":
        def vec(x, n, name):
            a = None
            if isinstance(x, list) and len(x) == n:  # before numpy reads a list of a million
                try:
                    a = np.asarray(x, dtype=float)
                except (TypeError, ValueError):
                    pass
            if a is None or a.shape != (n,) or not np.isfinite(a).all():
                raise ParseError(f"{where}.{name}: expected {n} finite numbers, got {_short(x)}", None, f"{where}.{name}")
            return a
        if not isinstance(d, dict):
            raise ParseError(f"{where}: a segment is a JSON object", None, where)
        for k in ("t0", "t1", "type", "start", "end", "geometry"):
            if k not in d:
                raise ParseError(f"{where}: missing field {k!r}", None, f"{where}.{k}")
        if d["type"] not in TYPES:
            raise ParseError(f"{where}.type: {_short(d['type'])} is not one of {', '.join(TYPES)}", None, f"{where}.type")
        for k in ("t0", "t1"):
            if isinstance(d[k], bool) or not isinstance(d[k], (int, float)) or not math.isfinite(d[k]):
                raise ParseError(f"{where}.{k}: expected a number, got {_short(d[k])}", None, f"{where}.{k}")
        if d["t1"] < d["t0"]:
            raise ParseError(f"{where}: t1 {d['t1']} is before t0 {d['t0']}", None, f"{where}.t1")
        geo = {}
        want = {"rotation_axis": ("axis", ("point", "direction")), "translation_line": ("line", ("point", "direction")),
                "translation_plane": ("plane", ("point", "normal"))}.get(d["type"])
        g = d["geometry"]
        if not isinstance(g, dict):
            raise ParseError(f"{where}.geometry: expected an object", None, f"{where}.geometry")
        if want is not None:
            key, names = want
            if key not in g or not isinstance(g[key], dict):
                raise ParseError(f"{where}.geometry: a {d['type']} segment needs geometry.{key}", None, f"{where}.geometry.{key}")
            geo[key] = {n: vec(g[key].get(n), 3, f"geometry.{key}.{n}") for n in names}
            if key == "axis":
                a = g[key].get("angle_rad")
                if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a):
                    raise ParseError(f"{where}.geometry.axis.angle_rad: expected a number", None, f"{where}.geometry.axis.angle_rad")
                geo[key]["angle_rad"] = float(a)
        for part in ("start", "end"):
            if not isinstance(d[part], dict):
                raise ParseError(f"{where}.{part}: expected an object", None, f"{where}.{part}")
        return cls(float(d["t0"]), float(d["t1"]), d["type"],
                   vec(d["start"].get("position"), 3, "start.position"), vec(d["start"].get("quaternion_wxyz"), 4, "start.quaternion_wxyz"),
                   vec(d["end"].get("position"), 3, "end.position"), vec(d["end"].get("quaternion_wxyz"), 4, "end.quaternion_wxyz"), geo)


@dataclass
class Segmentation:
    """The segments of one demonstration (``docs/imitation.md``: the JSON format)."""

    segments: List[Segment]
    rate_hz: float
    calibration: Calibration
    source: Optional[str] = None
    time_scale: float = 1.0  # how many times slower than the calibration's templates (segment())

    def labels(self, times: Sequence[float]) -> np.ndarray:
        """The type of each time (the segment that holds it; past the ends, the end ones)."""
        t = np.asarray(times, float)
        starts = np.array([s.t0 for s in self.segments])
        i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        return np.array([self.segments[k].type for k in i], dtype=object)

    def boundaries(self) -> np.ndarray:
        return np.array([s.t0 for s in self.segments[1:]])

    def shares(self) -> Dict[str, float]:
        """Fraction of the demonstration's time in each type."""
        total = sum(s.t1 - s.t0 for s in self.segments) or 1.0
        out: Dict[str, float] = {}
        for s in self.segments:
            out[s.type] = out.get(s.type, 0.0) + (s.t1 - s.t0) / total
        return out

    def to_json(self) -> Dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "source": None if self.source is None else os.path.basename(self.source),
                "rate_hz": float(self.rate_hz), "time_scale": float(self.time_scale), "calibration": self.calibration.to_dict(),
                "segments": [s.to_dict() for s in self.segments]}

    def save(self, path) -> None:
        with open(path, "w", encoding="utf-8") as f:
            json.dump(self.to_json(), f, indent=1)
            f.write("\n")

    @classmethod
    def from_json(cls, d: Dict[str, Any], path: Optional[str] = None) -> "Segmentation":
        where = path or "segments"
        try:
            if not isinstance(d, dict) or d.get("format") != FORMAT:
                raise ParseError(f"{where}: not a segments file (format must be {FORMAT!r})", path, "format")
            if d.get("version") != VERSION:
                raise ParseError(f"{where}: version {_short(d.get('version'))}; this multiskill reads version {VERSION}", path, "version")
            rate = d.get("rate_hz")
            if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not rate > 0:
                raise ParseError(f"{where}: rate_hz must be a positive number", path, "rate_hz")
            cal = Calibration.from_dict(d.get("calibration"), f"{where}: calibration")
            scale = d.get("time_scale", 1.0)  # optional: files made before it have none
            if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not scale > 0 or not math.isfinite(scale):
                raise ParseError(f"{where}: time_scale must be a positive number", path, "time_scale")
            segs = d.get("segments")
            if not isinstance(segs, list) or not segs:
                raise ParseError(f"{where}: segments must be a non-empty list", path, "segments")
            out = [Segment.from_dict(s, f"segments[{i}]") for i, s in enumerate(segs)]
        except ParseError as e:
            raise ParseError(str(e) if str(e).startswith(where) else f"{where}: {e}", path, e.field) from None
        return cls(out, float(rate), cal, d.get("source"), float(scale))

    @classmethod
    def load(cls, path) -> "Segmentation":
        path = os.fspath(path)
        return cls.from_json(read_json(path), path)


# -- the algorithm --------------------------------------------------------------------------

def _runs(labels: np.ndarray) -> List[List[int]]:
    """[[label, start, stop], ...] of equal consecutive labels."""
    out: List[List[int]] = []
    for k, v in enumerate(labels):
        if out and out[-1][0] == v:
            out[-1][2] = k + 1
        else:
            out.append([int(v), k, k + 1])
    return out


def _absorb_short(runs: List[List[Any]], buffer: int) -> List[List[Any]]:
    """Runs of at most ``buffer`` frames are outliers: the shortest first, each goes to its
    neighbours (to both halves when they differ), and equal neighbours join."""
    runs = [list(r) for r in runs]
    while len(runs) > 1:
        k = min(range(len(runs)), key=lambda i: runs[i][2] - runs[i][1])
        if runs[k][2] - runs[k][1] > buffer:
            break
        if k == 0:
            runs[1][1] = runs[0][1]
            del runs[0]
        elif k == len(runs) - 1:
            runs[-2][2] = runs[-1][2]
            del runs[-1]
        else:
            a, b = runs[k - 1], runs[k + 1]
            if a[0] == b[0]:
                a[2] = b[2]
                del runs[k:k + 2]
            else:
                mid = (runs[k][1] + runs[k][2]) // 2
                a[2] = mid
                b[1] = mid
                del runs[k]
    return runs


# A pattern must be large against its own fit tolerance: a line at least PATTERN_SIZE × τ_tfit
# long, a plane as wide, an axis turned PATTERN_SIZE × τ_rfit. A fit's direction is then known to
# about 1 / PATTERN_SIZE rad: 20 for 3°, the precision asked of an axis. Sizes, not durations,
# so a faster or slower demonstration gets the same patterns; and since any smooth path is
# locally a line, a plane or an axis, only a large piece is one.
PATTERN_SIZE = 20.0


def _line_size(p: np.ndarray) -> float:
    c, d, _ = _fits.fit_line(p)
    return float(np.ptp((p - c) @ d)) if len(p) > 1 else 0.0


def _path_length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _plane_size(p: np.ndarray) -> float:
    """The plane's narrower in-plane extent (a line's is noise)."""
    if len(p) < 3:
        return 0.0
    c = p - p.mean(axis=0)
    w, v = np.linalg.eigh(c.T @ c)
    return float(np.ptp(c @ v[:, 1]))


def _trim(dist: np.ndarray, i: int, j: int, tol: float) -> Tuple[int, int]:
    """Drop leading and trailing rows beyond the final fit's tolerance (they belong to the
    neighbours: a fit admits up to a buffer of outliers past its true end)."""
    while j - i > 2 and dist[j - 1 - i] > tol:
        j -= 1
    k = 0
    while j - (i + k) > 2 and dist[k] > tol:
        k += 1
    return i + k, j


def _verified(residuals, i: int, j: int, tol: float, buf: int):
    """Shrink [i, j) until its own final fit passes the buffer rule and has no outlier at
    either end (the tracker tests each row against the fit so far, which turns as rows come
    in). ``residuals(i, j)`` gives the final fit's residual per row."""
    while j - i >= 3:
        dist = residuals(i, j)
        i2, j2 = _trim(dist, i, j, tol)
        if (i2, j2) != (i, j):
            i, j = i2, j2
            continue
        cut = _fits._too_many(dist > tol, buf)
        if cut is None:
            return i, j
        j = i + cut
    return None


def _candidates(a: int, b: int, grow, accept, step: int) -> List[Tuple[float, int, int]]:
    """A maximal fit grown from every ``step``-th start of [a, b), with its score where
    ``accept`` takes it."""
    out = []
    for i in range(a, b - 2, step):
        piece = grow(i)
        if piece is not None:
            score = accept(*piece)
            if score is not None:
                out.append((score, piece[0], piece[1]))
    return out


def _largest_first(cands, still_ok) -> List[Tuple[Any, int, int]]:
    """Non-overlapping pieces from candidates ``(score, start, stop, tag)``, the largest first;
    one that overlaps pieces already taken is cut to its largest free part and kept if
    ``still_ok(tag, start, stop)``. (Grown left to right only, a fit that starts inside the
    previous sub-motion would cover the next.)"""
    taken: List[Tuple[Any, int, int]] = []
    for score, i, j, tag in sorted(cands, key=lambda c: -c[0]):
        cuts = sorted((ti, tj) for _, ti, tj in taken if ti < j and tj > i)
        if cuts:
            free, at = [], i
            for ti, tj in cuts:
                if ti > at:
                    free.append((at, ti))
                at = max(at, tj)
            if at < j:
                free.append((at, j))
            if not free:
                continue
            i, j = max(free, key=lambda f: f[1] - f[0])
            if j - i < 3 or not still_ok(tag, i, j):
                continue
        taken.append((tag, i, j))
    return sorted(taken, key=lambda x: x[1])


def _fill(a: int, b: int, pieces: List[Tuple[str, int, int]], rest: str) -> List[Tuple[str, int, int]]:
    out: List[Tuple[str, int, int]] = []
    at = a
    for kind, i, j in sorted(pieces, key=lambda x: x[1]):
        if i > at:
            out.append((rest, at, i))
        out.append((kind, i, j))
        at = j
    if at < b:
        out.append((rest, at, b))
    return out


def _pattern_pieces_translation(p: np.ndarray, a: int, b: int, cal: Calibration, buf: int, rate_hz: float):
    """Line and plane pieces anywhere in [a, b), the longest first; the rest free."""
    tol = cal.tau_tfit
    size = PATTERN_SIZE * tol
    step = max(1, buf // 4)

    def grow(kind):
        def g(i):
            j = _fits.track(p, i, b, kind, tol, buf)
            if j - i < 3:
                return None
            fit = _fits.fit_line if kind == "line" else _fits.fit_plane
            return _verified(lambda i_, j_: fit(p[i_:j_])[2], i, j, tol, buf)
        return g

    lines = _candidates(a, b, grow("line"), lambda i, j: _path_length(p[i:j]) if _line_size(p[i:j]) >= size else None, step)
    planes = _candidates(a, b, grow("plane"), lambda i, j: _path_length(p[i:j]) if _plane_size(p[i:j]) >= size else None, step)
    # a plane through a line and the start of what follows it fits a while: a plane piece
    # counts only where it is more than a line, at least twice the longest line inside it;
    # and an end of it that a line pattern covers and that leaves the plane of the rest is that
    # line's (a plane fitted through an arc and the first part of a line leaving it tilts to
    # hold both: its normal is then wrong by as much as the line's share)
    window_frames = cal.window_s * rate_hz
    planes = [c for c in (_plane_without_line_ends(p, i, j, lines, tol, size, buf, window_frames) for _, i, j in planes) if c is not None]
    valid = []
    for score, i, j in planes:
        inside = [_path_length(p[max(i, li):min(j, lj)]) for _, li, lj in lines if li < j and lj > i]
        if score >= 2.0 * max(inside, default=0.0):
            valid.append((score, i, j, "translation_plane"))
    def still_ok(tag, i, j):
        return _line_size(p[i:j]) >= size if tag == "translation_line" else _plane_size(p[i:j]) >= size

    taken = _largest_first([(s_, i, j, "translation_line") for s_, i, j in lines] + valid, still_ok)
    return _fill(a, b, taken, "translation")


def _leaves_plane(p: np.ndarray, rest: slice, tail: slice, tol: float, buf: int, window_frames: float) -> bool:
    """Whether the rows ``tail`` run out of the plane fitted to the rows ``rest`` as a line
    does: beyond the tolerance (the buffer rule), along a direction out of that plane by more
    than its normal is known to (3 standard errors: the rest's residual over its narrower
    in-plane spread, one independent row per smoothing window). An arc's own end is off the
    plane of the rest of it only by that fit's tilt."""
    c, nrm, dist = _fits.fit_plane(p[rest])
    if _fits._too_many(np.abs((p[tail] - c) @ nrm) > tol, buf) is None:
        return False
    x = p[rest] - c
    spread = float(np.sqrt(np.linalg.eigvalsh(x.T @ x / len(x))[1]))
    independent = max(1.0, len(x) / max(window_frames, 1.0))
    known = 3.0 * float(np.sqrt(np.mean(dist ** 2))) / max(spread * math.sqrt(independent), 1e-12)
    _, d, _ = _fits.fit_line(p[tail])
    return abs(float(d @ nrm)) > math.sin(min(known, 1.0))


def _plane_without_line_ends(p: np.ndarray, i: int, j: int, lines, tol: float, size: float, buf: int, window_frames: float):
    """A plane piece [i, j) with an end cut back where a line pattern runs over it out of the
    plane of the rest (``_leaves_plane``): the longest such line at each end; (path length,
    start, stop), or None if what is left is no plane."""
    lo, hi = i, j
    for _, li, lj in sorted(lines, key=lambda c: c[1] - c[2]):  # the longest lines first
        if hi == j and i < li < j <= lj + buf and j - li >= 3 and li - i >= 3:  # over the end
            if _leaves_plane(p, slice(i, li), slice(li, j), tol, buf, window_frames):
                hi = li
        elif lo == i and li - buf <= i < lj < j and lj - i >= 3 and j - lj >= 3:  # over the start
            if _leaves_plane(p, slice(lj, j), slice(i, lj), tol, buf, window_frames):
                lo = lj
    if hi - lo < 3 or _plane_size(p[lo:hi]) < size:
        return None
    return _path_length(p[lo:hi]), lo, hi


def _pattern_pieces_rotation(q: np.ndarray, a: int, b: int, cal: Calibration, buf: int, rest: str = "rotation"):
    tol = cal.tau_rfit
    step = max(1, buf // 4)

    def grow(i):
        rv = rot.to_rotvec(rot.multiply(q[i:b], rot.conjugate(q[i])[None, :]))
        j = _fits.track(rv, 0, b - i, "axis", tol, buf) + i
        if j - i < 3:
            return None
        return _verified(lambda i_, j_: _fits.fit_axis(rot.to_rotvec(rot.multiply(q[i_:j_], rot.conjugate(q[i_])[None, :])))[1], i, j, tol, buf)

    def accept(i, j):
        rv = rot.to_rotvec(rot.multiply(q[i:j], rot.conjugate(q[i])[None, :]))
        turn = float(np.linalg.norm(rv, axis=1).max())
        return turn if turn >= PATTERN_SIZE * tol else None

    axes = _largest_first([(s_, i, j, "rotation_axis") for s_, i, j in _candidates(a, b, grow, accept, step)],
                          lambda tag, i, j: accept(i, j) is not None)
    return _fill(a, b, axes, rest)


def _axis_point(p: np.ndarray, q: np.ndarray, a: int, b: int, u: np.ndarray) -> np.ndarray:
    """The point of a fixed rotation axis that best explains how the hand moved while it
    turned: p_k = c + R_k (p_a - c) in least squares (a door's hinge); the point nearest the
    start position along the axis."""
    r = rot.to_matrix(q[a:b]) @ rot.to_matrix(q[a]).T
    amat = (np.eye(3)[None] - r).reshape(-1, 3)
    bvec = (p[a:b] - np.einsum("kij,j->ki", r, p[a])).reshape(-1)
    c, *_ = np.linalg.lstsq(amat, bvec, rcond=None)
    return c - ((c - p[a]) @ u) * u


def _geometry(kind: str, p: np.ndarray, q: np.ndarray, a: int, b: int, moving=None) -> Dict[str, Dict[str, Any]]:
    if kind == "translation_line":
        c, d, _ = _fits.fit_line(p[a:b])
        d = d if d @ (p[b - 1] - p[a]) >= 0 else -d
        return {"line": {"point": c, "direction": d}}
    if kind == "translation_plane":
        c, n, _ = _fits.fit_plane(p[a:b])
        return {"plane": {"point": c, "normal": n}}
    if kind == "rotation_axis":
        rv = rot.to_rotvec(rot.multiply(q[a:b], rot.conjugate(q[a])[None, :]))
        # the direction from the turns between frames half the piece apart, every pair: each
        # is about the axis, and the noise of no single frame (the start's, say, that every
        # rotation relative to it carries) sets it
        m = max(1, (b - a) // 2)
        steps = rot.to_rotvec(rot.multiply(q[a + m:b], rot.conjugate(q[a:b - m])))
        u, _ = _fits.fit_axis(steps)
        if rv[-1] @ u < 0:
            u = -u
        angle = float(rv[-1] @ u)
        point = _axis_point(p, q, a, b, u) if moving else p[a:b].mean(axis=0)
        return {"axis": {"point": point, "direction": u, "angle_rad": angle}}
    return {}


def _joint_fit_ok(kind: str, p, q, a: int, b: int, cal: Calibration, buf: int) -> bool:
    if kind == "translation_line":
        return _fits._too_many(_fits.fit_line(p[a:b])[2] > cal.tau_tfit, buf) is None
    if kind == "translation_plane":
        return _fits._too_many(_fits.fit_plane(p[a:b])[2] > cal.tau_tfit, buf) is None
    if kind == "rotation_axis":
        rv = rot.to_rotvec(rot.multiply(q[a:b], rot.conjugate(q[a])[None, :]))
        return _fits._too_many(_fits.fit_axis(rv)[1] > cal.tau_rfit, buf) is None
    return True


# The time scale is kept within 4× of the templates' pace: beyond, the scaled window (0.05 s
# to 0.8 s for the default 0.2 s) holds fewer than three 60 Hz frames, or spans whole
# sub-motions of a hand's deliberate movement.
TIME_SCALE_RANGE = (0.25, 4.0)
# The method's samples per second at the templates' pace (the paper's 60 Hz): at time scale s
# a demonstration is sampled at GRID_RATE_HZ / s, so a window holds as many samples at any pace
# and the same motion played faster or slower is sampled at the same instants of its own time.
GRID_RATE_HZ = 60.0


def _frames(seconds: float, f: float) -> int:
    """The frames a duration spans at ``f`` (at least one), rounded up. A duration that is a
    whole count of frames stays that count: on the method's grid, 0.2 s × scale at 60 Hz ÷ scale
    is 12 frames, and rounding 12.000000000000002 up to 13 would make the buffer a matter of the
    last bit of the scale."""
    return max(1, int(math.ceil(seconds * f - 1e-9)))


def grid_rate(demo: Demonstration, scale: float) -> float:
    """The rate the method samples ``demo`` at, for time scale ``scale``: GRID_RATE_HZ / scale,
    but never fewer than three samples in all. Both follow a recording played k times slower
    (÷ k), and neither depends on the rate it was resampled at: sampled alike, it is cut alike.
    (A tracker faster than the grid has updates between its samples, as it had between a 60 Hz
    resampling's: the noise ceilings count the updates a window holds, ``grid_updates_per_s``;
    sampling every update of a 1 kHz recording would make its cost grow with its tracker.)"""
    t = demo._updates()[0]
    span = float(t[-1] - t[0])
    return max(GRID_RATE_HZ / scale, 2.0 / span if span > 0 else 0.0)


def grid_updates_per_s(grid: Demonstration) -> float:
    """The tracker updates per second that samples at the grid's rate hold: the recording's, at
    most one per sample (as ``Demonstration.update_hz`` is for the uniform samples)."""
    return min(grid.rate_hz, grid.updates_per_s)


def time_scale(demo: Demonstration, cal: Calibration) -> float:
    """How many times slower than the calibration templates the demonstration moves: the
    templates' pace over its own (the median rate of its clearly moving frames), measured
    with the calibration at that scale (a fixed point: windows, samples and ceilings scale with
    it, so the same motion played k times slower gets k times the scale; the ceilings here
    ÷ scale², as if the tracker scaled with the motion: with the tracker's noise model, ÷ scale³,
    the fixed point is not unique, and only "clearly moving" is asked of them). The iteration
    starts where the scaled window holds as many of the recording's updates as the templates'
    window held of theirs: a start of the recording's own, so the same rows played k times
    slower start, step and stop at k times the scales, and end at k times this one. The pace
    is measured on the start's grid throughout (on a grid that moves with each step the median
    jitters by a few 1e-3 as the samples move, and the steps wander: from the same rows at
    times × 1.5 they ended 0.5 % apart); on a fixed grid each step cuts the gap to the fixed
    point about tenfold, and the iteration runs to 1e-9. Where nothing clearly moves at the
    start, it starts again twice as slow, up to the range's end. 1 where there is too little
    motion to measure a pace at any scale (under two windows of moving frames) or no pace in
    the calibration."""
    if cal.pace_rad_s <= 0:
        return 1.0
    lo, hi = TIME_SCALE_RANGE
    scale = float(np.clip(cal.update_hz / demo.updates_per_s, lo, hi)) if cal.update_hz > 0 else 1.0
    paced = False
    grid = demo.on_grid(grid_rate(demo, scale))
    for _ in range(40):
        c = cal.at_time_scale(scale)
        rate = moving_rate(instantaneous_values(grid, c.length_scale_m, c.window_s), c.tau_s)
        if len(rate) < 2 * c.window_s * grid.rate_hz - 1e-9:  # (often a whole 24 frames: not 24 + 1 ulp)
            if paced:
                return scale
            if scale >= hi:
                return 1.0
            # nothing clearly moves at this pace (a start faster than the motion: its
            # ceilings are high); twice as slow, a multiple of the start still
            scale = min(2.0 * scale, hi)
            grid = demo.on_grid(grid_rate(demo, scale))
            continue
        paced = True
        new = float(np.clip(cal.pace_rad_s / np.median(rate), lo, hi))
        if abs(math.log(new / scale)) < 1e-9:  # (each step cuts the gap ~10×: a few steps)
            return new
        scale = new
    return scale


def segment(demo: Demonstration, calibration: Optional[Calibration] = None) -> Segmentation:
    """Segment a demonstration into constrained sub-motions (types: ``TYPES``)."""
    if not isinstance(demo, Demonstration):
        raise InvalidArgumentError(f"segment: expected a Demonstration, got {type(demo).__name__}")
    cal = default_calibration() if calibration is None else calibration
    if not isinstance(cal, Calibration):
        raise InvalidArgumentError(f"segment: calibration= must be a Calibration, got {type(cal).__name__}")
    if len(demo) < 3:
        raise InvalidArgumentError(f"segment: {demo.source or 'the demonstration'} has {len(demo)} frames; at least 3 are needed")
    # every time in the method (windows, buffers, the values' ceilings, and the instants it
    # samples the recording at) is in units of the demonstration's own pace, so the same motion
    # played faster or slower, or resampled at another rate, is cut alike
    scale = time_scale(demo, cal)
    grid = demo.on_grid(grid_rate(demo, scale))
    f = grid.rate_hz
    n = len(grid)
    given, cal = cal, cal.at_time_scale(scale, grid_updates_per_s(grid))
    v = instantaneous_values(grid, cal.length_scale_m, cal.window_s)
    p, q = smooth_poses(grid, cal.window_s)
    # stationary: neither value above its own noise ceiling. (The stationary value's ceiling
    # τ_s adds the rotational noise to the translational: a slow translation hides under it.)
    # not rotating: below the noise ceiling plus the wobble beyond noise, per unit of
    # translation, that the translation template carried (none for a noise-only template)
    # (the ceilings are for a full window: near the recording's ends, where the window is cut
    # short, they grow as much as its values' noise does)
    gain = v.noise_gain
    not_rotating = v.rotational < cal.tau_r * gain + cal.rot_per_trans * v.translational
    not_translating = v.translational < cal.tau_t * gain + cal.trans_per_rot * v.rotational
    cls = np.full(n, 3)
    cls[not_rotating] = 2
    cls[not_translating] = 1
    cls[not_rotating & not_translating] = 0
    buf, rbuf, tbuf = (_frames(x, f) for x in (cal.basic_buffer_s, cal.rbuf_s, cal.tbuf_s))
    # a run of the tree is an outlier at least as long as what one aberrant tracker update
    # disturbs: the values of every frame whose window holds it or a frame interpolated from
    # it, a window and one update period (the calibration's floor is the window alone)
    runs = _absorb_short(_runs(cls), _frames(max(cal.basic_buffer_s, cal.window_s + 1.0 / grid_updates_per_s(grid)), f))
    pieces: List[List[Any]] = []  # [type, start, stop, door]
    for label, a, b in runs:
        kind = _BASIC[label]
        if kind == "translation":
            pieces += [[k, i, j, None] for k, i, j in _pattern_pieces_translation(p, a, b, cal, tbuf, f)]
        elif kind == "rotation":
            pieces += [[k, i, j, None] for k, i, j in _pattern_pieces_rotation(q, a, b, cal, rbuf)]
        elif kind == "free":
            # rotating and translating: a patterned rotation still, where the axis keeps its
            # direction (the paper fits the instantaneous axes only); its point is then the
            # hinge that best explains the translation (a door, a pour about the spout)
            pieces += [[k, i, j, True if k == "rotation_axis" else None] for k, i, j in _pattern_pieces_rotation(q, a, b, cal, rbuf, rest="free")]
        else:
            pieces.append([kind, a, b, None])
    # final filter: short unpatterned leftovers between pieces are outliers; neighbours of one
    # type join (patterned ones only where one fit covers both)
    merged: List[List[Any]] = []
    for piece in pieces:
        if merged and merged[-1][0] == piece[0] and merged[-1][3] is None and piece[3] is None and _joint_fit_ok(piece[0], p, q, merged[-1][1], piece[2], cal, max(rbuf, tbuf)):
            merged[-1][2] = piece[2]
        else:
            merged.append(list(piece))
    # boundaries between two motions: a hand comes to rest between constrained sub-motions,
    # and a fit notices the change only once the new motion has left its tolerance; so the
    # boundary moves to the least stationary value within a ramp and a window of it
    reach = max(1, int(round((cal.window_s / 2 + cal.basic_buffer_s / 2) * f)))
    for k in range(1, len(merged)):
        a_, b_ = merged[k - 1], merged[k]
        # (not next to a leftover the last step absorbs: moved, it would outgrow the buffer)
        if a_[0] != "stationary" and b_[0] != "stationary" and min(a_[2] - a_[1], b_[2] - b_[1]) > buf:
            lo = max(a_[1] + 2, b_[1] - reach)
            hi = min(b_[2] - 2, b_[1] + reach)
            if hi > lo:
                m = lo + int(np.argmin(v.stationary[lo:hi]))
                a_[2], b_[1] = m, m
    merged = [m_ for m_ in merged if m_[2] > m_[1]]
    changed = True
    while changed and len(merged) > 1:
        changed = False
        for k, piece in enumerate(merged):
            if piece[2] - piece[1] <= buf and piece[0] in ("translation", "rotation", "free", "stationary"):
                if 0 < k < len(merged) - 1:
                    a_, b_ = merged[k - 1], merged[k + 1]
                    mid = (piece[1] + piece[2]) // 2
                    a_[2], b_[1] = mid, mid
                elif k == 0:
                    merged[1][1] = piece[1]
                else:
                    merged[-2][2] = piece[2]
                del merged[k]
                # rejoin equal neighbours the removal brought together
                if 0 < k < len(merged) and merged[k - 1][0] == merged[k][0] and merged[k - 1][3] is None and merged[k][3] is None \
                        and _joint_fit_ok(merged[k][0], p, q, merged[k - 1][1], merged[k][2], cal, max(rbuf, tbuf)):
                    merged[k - 1][2] = merged[k][2]
                    del merged[k]
                changed = True
                break
    segs = []
    t = grid.times
    half_step = 0.5 / f  # a change between frames k-1 and k is placed between them

    def at(k: int) -> float:
        return float(t[0]) if k <= 0 else float(t[-1]) if k >= n - 1 else float(t[k]) - half_step
    for kind, a, b, door in merged:
        last = min(b, n - 1)
        segs.append(Segment(at(a), at(b), kind, p[a].copy(), q[a].copy(), p[last].copy(), q[last].copy(),
                            _geometry(kind, p, q, a, max(b, a + 2) if b - a < 2 else b, door)))
    return Segmentation(segs, demo.rate_hz, given, demo.source, scale)
