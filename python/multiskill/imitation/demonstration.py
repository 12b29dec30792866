"""Demonstrations in: a hand's (or a held object's) poses over time, from CSV, BVH, C3D or
Qualisys TSV, resampled to a uniform rate (docs/imitation.md).

A :class:`Demonstration` keeps the uniform samples (``times``, ``positions`` in metres,
``quaternions`` scalar-first) and what resampling did (repeated rows dropped, gaps bridged).
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ..errors import FileError, InvalidArgumentError, MissingPackageError, ParseError
from . import _rotations as rot

__all__ = ["Demonstration", "DEFAULT_RATE_HZ"]

DEFAULT_RATE_HZ = 60.0  # the paper's capture rate (FASTRAK at 60 Hz)
_FORMATS = ("csv", "bvh", "c3d", "tsv")
# A quaternion column is accepted as unit if its norm is within this of 1 (trackers write
# 6-9 significant digits; anything farther is not a unit quaternion, or not a quaternion).
_UNIT_NORM_TOLERANCE = 1e-3
# The ranges of docs/input-ranges.md: positions within MAX_LENGTH_M of the origin (a hand's
# poses; beyond it interpolation overflows), and at most MAX_DEMO_SAMPLES uniform samples
# (the bound of a planned trajectory's samples: a recording's duration × rate sizes the
# resampling's arrays, and a mistyped time of 1e300 s must not ask for them).
MAX_LENGTH_M = 1e3
MAX_DEMO_SAMPLES = 1_000_000


@dataclass
class Demonstration:
    """Uniformly resampled poses of one end effector.

    ``times`` (n,) seconds from 0; ``positions`` (n, 3) metres; ``quaternions`` (n, 4) wxyz,
    sign-continuous; ``rate_hz`` the uniform rate. ``source`` is the file (or None),
    ``raw_rows`` how many rows it had, ``repeated_rows`` how many were dropped as
    sample-and-hold repeats, ``missing_rows`` how many had no pose (dropouts), ``gaps`` the
    bridged intervals ``(t0, t1)`` longer than two uniform periods. ``updates``: the rows kept
    (times from 0, positions, quaternions), which the uniform samples interpolate; None for a
    demonstration made of uniform samples directly (they are then its updates).
    """

    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    rate_hz: float = DEFAULT_RATE_HZ
    source: Optional[str] = None
    raw_rows: int = 0
    repeated_rows: int = 0
    missing_rows: int = 0
    gaps: List[Tuple[float, float]] = field(default_factory=list)
    updates: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default=None, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.times)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0]) if len(self.times) else 0.0

    @property
    def update_hz(self) -> float:
        """Distinct poses per second behind the uniform samples: the rows kept (not repeated,
        not missing) over the duration, at most ``rate_hz`` (resampling keeps no more). The
        noise of a rate fitted over a window falls with the count of updates in it."""
        kept = self.raw_rows - self.repeated_rows - self.missing_rows
        if kept < 2 or self.duration <= 0:
            return float(self.rate_hz)
        return float(min(self.rate_hz, (kept - 1) / self.duration))

    @property
    def updates_per_s(self) -> float:
        """Distinct poses per second in ``updates`` (not capped by ``rate_hz``: a rate of the
        recording itself, so the same rows played k times slower have 1/k of it)."""
        t = self._updates()[0]
        span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
        return float((len(t) - 1) / span) if span > 0 else float(self.rate_hz)

    def _updates(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.updates is not None:
            return self.updates
        return self.times, self.positions, self.quaternions

    def on_grid(self, rate_hz: float) -> "Demonstration":
        """The same recording resampled at ``rate_hz`` from its updates (not from the uniform
        samples: those are an interpolation at this demonstration's own rate, and sampling them
        again would make what another rate sees depend on this one). Times from the first
        update (0, as resampled) to the last; the counts and updates are kept."""
        t, p, q = self._updates()
        n = int(math.floor(float(t[-1] - t[0]) * rate_hz + 1e-9)) + 1
        tu = t[0] + np.arange(n) / rate_hz
        pu, qu = _interpolate(t, p, q, tu)
        return Demonstration(tu, pu, qu, float(rate_hz), self.source, self.raw_rows, self.repeated_rows,
                             self.missing_rows, list(self.gaps), (t, p, q))

    # -- construction -------------------------------------------------------------------

    @classmethod
    def from_samples(cls, times, positions, quaternions, rate_hz: float = DEFAULT_RATE_HZ,
                     source: Optional[str] = None, drop_repeats: bool = True) -> "Demonstration":
        """Resample raw samples (any, even irregular, rate; NaN rows are dropouts) to
        ``rate_hz``. Rows identical to the previous row (a sample-and-hold tracker between
        its updates) are dropped first, so interpolation runs between real updates."""
        where = source or "samples"
        t = _as_array(times, (None,), "times", where)
        p = _as_array(positions, (len(t), 3), "positions", where)
        q = _as_array(quaternions, (len(t), 4), "quaternions", where)
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and 0.1 <= rate_hz <= 10000):
            raise InvalidArgumentError(f"{where}: rate_hz must be a number in [0.1, 10000], got {rate_hz!r}")
        raw = len(t)
        ok = np.isfinite(t) & np.isfinite(p).all(1) & np.isfinite(q).all(1)
        missing = int((~ok).sum())
        t, p, q = t[ok], p[ok], q[ok]
        if len(t) and np.any(np.diff(t) < 0):
            k = int(np.argmax(np.diff(t) < 0)) + 1
            raise ParseError(f"{where}: time goes backwards at sample {k} ({t[k - 1]} then {t[k]})", source, "time")
        norms = np.linalg.norm(q, axis=1)
        if len(q) and np.any(np.abs(norms - 1.0) > 0.05):
            k = int(np.argmax(np.abs(norms - 1.0) > 0.05))
            raise ParseError(f"{where}: sample {k}: quaternion norm {norms[k]:.4f} is not 1", source, "quaternion")
        far = np.abs(p) > MAX_LENGTH_M
        if far.any():
            k = int(np.argmax(far.any(axis=1)))
            raise ParseError(f"{where}: sample {k}: position {p[k].tolist()} is beyond {MAX_LENGTH_M:g} m of the origin (check length_unit_m)",
                             source, f"sample {k}.position")
        if len(t) > 1 and not (float(t[-1]) - float(t[0])) * rate_hz < MAX_DEMO_SAMPLES:  # Python floats: inf, no overflow warning
            raise ParseError(f"{where}: from time {t[0]:g} s to {t[-1]:g} s at {rate_hz:g} Hz are more than {MAX_DEMO_SAMPLES} samples",
                             source, "time")
        repeated = 0
        if drop_repeats and len(t) > 1:
            same = np.concatenate([[False], np.all(p[1:] == p[:-1], axis=1) & np.all(q[1:] == q[:-1], axis=1)])
            same |= np.concatenate([[False], t[1:] == t[:-1]])  # equal timestamps: the first row
            keep = ~same
            # a value held much longer than the tracker's update period is a real hold (a
            # quantised tracker at rest): keep the last row of such a run, so the pose stays
            # put until then instead of being interpolated towards the next update
            starts = np.nonzero(keep)[0]
            ends = np.concatenate([starts[1:], [len(t)]]) - 1  # last row of each run
            held_for = t[np.minimum(ends + 1, len(t) - 1)] - t[starts]
            period = float(np.median(held_for[:-1])) if len(starts) > 1 else 0.0
            # (a run held exactly 3 periods is common, rows being whole periods of the writer: the
            # slack keeps it on one side whatever the last bit of its times, as when scaled)
            long_run = (ends > starts) & (held_for > 3.0 * period * (1 + 1e-9))
            long_run[-1] = ends[-1] > starts[-1]  # the recording's end: hold to its last row
            # (never a row at its run's first time: two rows at one time would make the
            # interpolation between them 0 / 0, as a recording ending on a repeated time did)
            keep[ends[long_run & (t[ends] > t[starts])]] = True
            repeated = int((~keep).sum())
            t, p, q = t[keep], p[keep], q[keep]
        if len(t) < 2:
            raise ParseError(f"{where}: fewer than two valid samples ({len(t)} of {raw})", source, "samples")
        q = rot.make_continuous(rot.normalize(q))
        t0 = t[0]
        n = int(math.floor((t[-1] - t0) * rate_hz + 1e-9)) + 1
        tu = np.arange(n) / rate_hz
        tt = t - t0
        pu, qu = _interpolate(tt, p, q, tu)
        steps = np.diff(tt)
        gaps = [(float(tt[k]), float(tt[k + 1])) for k in np.nonzero(steps > 2.0 / rate_hz)[0]] if missing else []
        return cls(tu, pu, qu, float(rate_hz), source, raw, repeated, missing, gaps, (tt, p, q))

    @classmethod
    def load(cls, path: Union[str, os.PathLike], format: Optional[str] = None,
             columns: Optional[Sequence[Union[str, int]]] = None, quaternion: str = "auto",
             joint: Optional[str] = None, markers: Optional[Sequence[str]] = None,
             rate_hz: float = DEFAULT_RATE_HZ, length_unit_m: Optional[float] = None,
             delimiter: Optional[str] = None) -> "Demonstration":
        """Read a demonstration file.

        ``format``: ``csv``, ``bvh``, ``c3d`` or ``tsv`` (Qualisys); by default from the suffix.
        CSV: ``columns`` names the 8 columns ``time x y z`` + 4 quaternion columns (names from
        the header, or 0-based indices); by default a header naming them is used, else the
        order ``time, x, y, z, q, q, q, q``. ``quaternion``: ``"wxyz"``, ``"xyzw"`` or
        ``"auto"`` (header names, else the scalar is the component that keeps one sign while
        the others change theirs; ambiguous data is an error asking for the order).
        BVH: ``joint`` names the joint whose world pose is the demonstration.
        C3D / TSV: ``markers`` names three markers on one rigid body (origin = their centroid,
        x towards the second from the first, z normal to the three).
        ``length_unit_m``: metres per file unit (default: CSV 1, BVH 0.01, TSV 0.001, C3D from
        its POINT:UNITS). ``rate_hz``: the uniform rate after resampling.
        """
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileError(f"{path}: no such file", path)
        if os.path.isdir(path):
            raise FileError(f"{path}: is a directory, not a demonstration file", path)
        fmt = (format or os.path.splitext(path)[1].lstrip(".")).lower()
        if fmt not in _FORMATS:
            raise InvalidArgumentError(f"{path}: unknown demonstration format {fmt!r} (expected one of {', '.join(_FORMATS)}; pass format=)")
        if length_unit_m is not None and not (isinstance(length_unit_m, (int, float)) and not isinstance(length_unit_m, bool)
                                              and math.isfinite(length_unit_m) and length_unit_m > 0):
            raise InvalidArgumentError(f"length_unit_m: expected a finite number > 0 (metres per file unit), got {length_unit_m!r}")
        if quaternion not in ("auto", "wxyz", "xyzw"):
            raise InvalidArgumentError(f"quaternion must be 'auto', 'wxyz' or 'xyzw', got {quaternion!r}")
        if fmt == "csv":
            t, p, q = _read_csv(path, columns, quaternion, delimiter)
            scale = 1.0 if length_unit_m is None else length_unit_m
        elif fmt == "bvh":
            t, p, q = _read_bvh(path, joint)
            scale = 0.01 if length_unit_m is None else length_unit_m
        elif fmt == "tsv":
            t, p, q = _read_qualisys_tsv(path, markers)
            scale = 0.001 if length_unit_m is None else length_unit_m
        else:
            t, p, q, unit = _read_c3d(path, markers)
            scale = unit if length_unit_m is None else length_unit_m
        return cls.from_samples(t, p * scale, q, rate_hz=rate_hz, source=path)

    # -- transforms (used by the invariance tests and the benchmark) ----------------------

    def transformed(self, rotation_wxyz, translation) -> "Demonstration":
        """The same demonstration seen in another world frame: F' = T F."""
        r = rot.to_matrix(np.asarray(rotation_wxyz, float))
        p = self.positions @ r.T + np.asarray(translation, float)
        q = rot.make_continuous(rot.multiply(np.broadcast_to(rotation_wxyz, self.quaternions.shape), self.quaternions))
        ut, up, uq = self._updates()
        moved = (ut.copy(), up @ r.T + np.asarray(translation, float),
                 rot.make_continuous(rot.multiply(np.broadcast_to(rotation_wxyz, uq.shape), uq)))
        return Demonstration(self.times.copy(), p, q, self.rate_hz, self.source, self.raw_rows,
                             self.repeated_rows, self.missing_rows, list(self.gaps), moved)

    def frames(self) -> np.ndarray:
        """(n, 4, 4) homogeneous poses F_k."""
        f = np.zeros((len(self), 4, 4))
        f[:, :3, :3] = rot.to_matrix(self.quaternions)
        f[:, :3, 3] = self.positions
        f[:, 3, 3] = 1.0
        return f


def _interpolate(tt: np.ndarray, p: np.ndarray, q: np.ndarray, tu: np.ndarray):
    """Poses at times ``tu`` between the rows at ``tt`` (increasing, at least two): positions
    linearly, orientations by SLERP; held at the ends."""
    idx = np.clip(np.searchsorted(tt, tu, side="right") - 1, 0, len(tt) - 2)
    u = np.clip((tu - tt[idx]) / (tt[idx + 1] - tt[idx]), 0.0, 1.0)
    pu = p[idx] + (p[idx + 1] - p[idx]) * u[:, None]
    return pu, rot.make_continuous(rot.slerp(q[idx], q[idx + 1], u))


def _as_array(x, shape, name, where) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise InvalidArgumentError(f"{where}: {name} is not numeric ({e})") from None
    want = tuple(shape)
    if a.ndim != len(want) or any(w is not None and w != s for w, s in zip(want, a.shape)):
        raise InvalidArgumentError(f"{where}: {name} has shape {a.shape}, expected {tuple('n' if w is None else w for w in want)}")
    return a


# -- CSV ----------------------------------------------------------------------------------

_TIME_NAMES = {"t", "time", "timestamp", "time_s", "sec", "seconds"}
_POS_NAMES = [("x", "px", "pos_x", "position_x", "tx"), ("y", "py", "pos_y", "position_y", "ty"), ("z", "pz", "pos_z", "position_z", "tz")]
_QUAT_NAMES = {"w": ("qw", "quat_w", "rw", "orientation_w", "w"), "x": ("qx", "quat_x", "rx", "orientation_x"),
               "y": ("qy", "quat_y", "ry", "orientation_y"), "z": ("qz", "quat_z", "rz", "orientation_z")}


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _read_csv(path: str, columns, quaternion: str, delimiter: Optional[str]):
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise FileError(f"{path}: cannot read ({e})", path) from None
    if delimiter is None:
        first = next((ln for ln in text.splitlines() if ln.strip()), "")
        delimiter = max([",", ";", "\t", " "], key=first.count) if first else ","
    rows = [r for r in csv.reader(text.splitlines(), delimiter=delimiter, skipinitialspace=True)]
    rows = [[c.strip() for c in r if c.strip() != ""] for r in rows]
    rows = [(i + 1, r) for i, r in enumerate(rows) if r]
    if not rows:
        raise ParseError(f"{path}: empty file", path, "rows")
    header: Optional[List[str]] = None
    if not all(_is_number(c) for c in rows[0][1]):
        header = [c.lower() for c in rows[0][1]]
        rows = rows[1:]
    if not rows:
        raise ParseError(f"{path}: a header but no data rows", path, "rows")
    ncol = len(header) if header else len(rows[0][1])
    idx, order = _csv_columns(path, header, ncol, columns, quaternion)
    data = np.empty((len(rows), 8))
    for r, (line, cells) in enumerate(rows):
        if len(cells) != ncol:
            raise ParseError(f"{path}: row {line}: {len(cells)} columns, expected {ncol}", path, f"row {line}")
        for j, c in enumerate(idx):
            try:
                data[r, j] = float(cells[c])
            except ValueError:
                name = header[c] if header else f"column {c + 1}"
                raise ParseError(f"{path}: row {line}, column {c + 1} ({name}): {cells[c]!r} is not a number", path, f"row {line}.{name}") from None
    t, p, q4 = data[:, 0], data[:, 1:4], data[:, 4:8]
    norms = np.linalg.norm(q4, axis=1)
    bad = np.abs(norms - 1.0) > _UNIT_NORM_TOLERANCE
    if bad.any():
        k = int(np.argmax(bad))
        raise ParseError(f"{path}: row {rows[k][0]}: columns {idx[4] + 1}-{idx[7] + 1} are not a unit quaternion (norm {norms[k]:.5f})",
                         path, f"row {rows[k][0]}.quaternion")
    if order == "auto":
        order = _detect_scalar(path, q4)
    q = q4 if order == "wxyz" else q4[:, [3, 0, 1, 2]]
    return t, p, q


def _csv_columns(path, header, ncol, columns, quaternion) -> Tuple[List[int], str]:
    if columns is not None:
        if len(columns) != 8:
            raise InvalidArgumentError(f"{path}: columns= must name 8 columns (time, x, y, z and 4 quaternion columns), got {len(columns)}")
        idx = []
        for c in columns:
            if isinstance(c, int):
                if not 0 <= c < ncol:
                    raise InvalidArgumentError(f"{path}: column index {c} out of range (the file has {ncol} columns)")
                idx.append(c)
            else:
                if header is None or str(c).lower() not in header:
                    raise InvalidArgumentError(f"{path}: no column named {c!r}" + (f" (header: {', '.join(header)})" if header else " (the file has no header)"))
                idx.append(header.index(str(c).lower()))
        return idx, quaternion
    if header is not None:
        def find(names):
            for n in names:
                if n in header:
                    return header.index(n)
            return None
        ti = find(_TIME_NAMES)
        pi = [find(n) for n in _POS_NAMES]
        qi = {k: find(v) for k, v in _QUAT_NAMES.items()}
        if ti is not None and None not in pi and None not in qi.values():
            return [ti] + pi + [qi["w"], qi["x"], qi["y"], qi["z"]], "wxyz"
        if ncol != 8:
            raise ParseError(f"{path}: header {', '.join(header)}: cannot tell the time, position and quaternion columns; pass columns=", path, "header")
    elif ncol != 8:
        raise ParseError(f"{path}: {ncol} columns; without a header, expected 8 (time, x, y, z, 4 quaternion components); pass columns=", path, "columns")
    return list(range(8)), quaternion


def _detect_scalar(path: str, q4: np.ndarray) -> str:
    """Scalar first or last, from the data. The sign of a quaternion is free, and most
    trackers keep the scalar non-negative; so the scalar is the end component that never
    changes sign while the other end does. Continuity alone cannot tell (a fixed permutation
    of components keeps every inner product), so otherwise the order is ambiguous."""
    first, last = q4[:, 0], q4[:, 3]
    eps = 1e-9
    first_one_sign = bool(np.all(first >= -eps) or np.all(first <= eps))
    last_one_sign = bool(np.all(last >= -eps) or np.all(last <= eps))
    if first_one_sign and not last_one_sign:
        return "wxyz"
    if last_one_sign and not first_one_sign:
        return "xyzw"
    raise ParseError(
        f"{path}: cannot tell whether the quaternion is scalar-first (w, x, y, z) or scalar-last (x, y, z, w): "
        f"{'both end columns keep one sign' if first_one_sign else 'both end columns change sign'}; pass quaternion='wxyz' or 'xyzw' "
        "(or a header with qw, qx, qy, qz)", path, "quaternion")


# -- BVH (a small forward pass: OFFSET + CHANNELS per joint) -------------------------------

def _read_bvh(path: str, joint: Optional[str]):
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise FileError(f"{path}: cannot read ({e})", path) from None
    names: List[str] = []
    parents: List[int] = []
    offsets: List[np.ndarray] = []
    channels: List[List[str]] = []
    stack: List[int] = []
    pending: Optional[int] = None
    i = 0
    motion_at = None
    for i, line in enumerate(lines):
        tok = line.split()
        if not tok:
            continue
        head = tok[0].upper()
        where = f"{path}: line {i + 1}"
        if head in ("ROOT", "JOINT", "END"):
            name = " ".join(tok[1:]) if head != "END" else f"{names[stack[-1]] if stack else '?'}_end"
            names.append(name)
            parents.append(stack[-1] if stack else -1)
            offsets.append(np.zeros(3))
            channels.append([])
            pending = len(names) - 1
        elif head == "{":
            if pending is None:
                raise ParseError(f"{where}: '{{' without a joint", path, f"line {i + 1}")
            stack.append(pending)
            pending = None
        elif head == "}":
            if not stack:
                raise ParseError(f"{where}: unbalanced '}}'", path, f"line {i + 1}")
            stack.pop()
        elif head in ("OFFSET", "CHANNELS") and not stack:
            raise ParseError(f"{where}: {head} outside a joint's braces", path, f"line {i + 1}.{head}")
        elif head == "OFFSET":
            try:
                if len(tok) != 4:
                    raise ValueError("not three numbers")
                offsets[stack[-1]] = np.array([float(v) for v in tok[1:4]])
            except ValueError:
                raise ParseError(f"{where}: OFFSET needs three numbers", path, f"line {i + 1}.OFFSET") from None
        elif head == "CHANNELS":
            try:
                n = int(tok[1])
            except (ValueError, IndexError):
                raise ParseError(f"{where}: CHANNELS needs a count", path, f"line {i + 1}.CHANNELS") from None
            ch = [c.upper() for c in tok[2:]]
            if len(ch) != n or any(c not in ("XPOSITION", "YPOSITION", "ZPOSITION", "XROTATION", "YROTATION", "ZROTATION") for c in ch):
                raise ParseError(f"{where}: CHANNELS {n} {' '.join(tok[2:])}: unknown channel or wrong count", path, f"line {i + 1}.CHANNELS")
            channels[stack[-1]] = ch
        elif head == "MOTION":
            motion_at = i
            break
    if not names or motion_at is None:
        raise ParseError(f"{path}: not a BVH file (no HIERARCHY joints or no MOTION section)", path, "MOTION")
    frames_n = frame_time = None
    data_start = None
    for j in range(motion_at + 1, len(lines)):
        s = lines[j].strip()
        if s.lower().startswith("frames:"):
            try:
                frames_n = int(s.split(":", 1)[1])
            except ValueError:
                raise ParseError(f"{path}: line {j + 1}: bad 'Frames:'", path, "Frames") from None
        elif s.lower().startswith("frame time:"):
            try:
                frame_time = float(s.split(":", 1)[1])
            except ValueError:
                raise ParseError(f"{path}: line {j + 1}: bad 'Frame Time:'", path, "Frame Time") from None
            data_start = j + 1
            break
    if frames_n is None or frame_time is None or not (math.isfinite(frame_time) and frame_time > 0):
        raise ParseError(f"{path}: MOTION needs 'Frames:' and a positive 'Frame Time:'", path, "Frame Time")
    if frames_n < 0:
        raise ParseError(f"{path}: 'Frames: {frames_n}' is negative", path, "Frames")
    if joint is None:
        joint = names[0]
    if joint not in names:
        raise InvalidArgumentError(f"{path}: no joint named {joint!r} (joints: {', '.join(n for n in names if not n.endswith('_end'))})")
    width = sum(len(c) for c in channels)
    rows = [ln.split() for ln in lines[data_start:] if ln.strip()]
    if len(rows) < frames_n:
        raise ParseError(f"{path}: 'Frames: {frames_n}' but {len(rows)} frame rows", path, "Frames")
    motion = np.empty((frames_n, width))
    for r in range(frames_n):
        if len(rows[r]) != width:
            raise ParseError(f"{path}: line {data_start + r + 1}: {len(rows[r])} values, the channels need {width}", path, f"frame {r}")
        try:
            motion[r] = [float(v) for v in rows[r]]
        except ValueError:
            raise ParseError(f"{path}: line {data_start + r + 1}: a value is not a number", path, f"frame {r}") from None
    chain = []
    k = names.index(joint)
    while k >= 0:
        chain.append(k)
        k = parents[k]
    chain.reverse()
    start = np.cumsum([0] + [len(c) for c in channels])
    pos = np.empty((frames_n, 3))
    mats = np.empty((frames_n, 3, 3))
    for r in range(frames_n):
        rw, pw = np.eye(3), np.zeros(3)
        for jn in chain:
            vals = motion[r, start[jn]:start[jn + 1]]
            local_t = offsets[jn].copy()
            rot_axes, rot_vals = "", []
            for c, v in zip(channels[jn], vals):
                if c.endswith("POSITION"):
                    local_t["XYZ".index(c[0])] = v  # position channels replace the offset
                else:
                    rot_axes += c[0]
                    rot_vals.append(math.radians(v))
            if not any(c.endswith("POSITION") for c in channels[jn]):
                local_t = offsets[jn]
            pw = pw + rw @ local_t
            rw = rw @ rot.euler_matrix(rot_axes, rot_vals)
        pos[r], mats[r] = pw, rw
    t = np.arange(frames_n) * frame_time
    return t, pos, rot.from_matrix(mats)


# -- markers → a rigid frame ---------------------------------------------------------------

def _frame_of_markers(a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """Origin = centroid; x = a→b; z = x × (a→c); y = z × x (Gram–Schmidt). Rows where a
    marker is missing (NaN) or the three are collinear come back NaN (gaps)."""
    x = b - a
    z = np.cross(x, c - a)
    with np.errstate(invalid="ignore", divide="ignore"):
        nx = np.linalg.norm(x, axis=1, keepdims=True)
        nz = np.linalg.norm(z, axis=1, keepdims=True)
        x = x / nx
        z = z / nz
    y = np.cross(z, x)
    m = np.stack([x, y, z], axis=2)
    bad = ~np.isfinite(m).all(axis=(1, 2)) | (nz[:, 0] < 1e-9 * np.maximum(nx[:, 0], 1e-12) ** 2)
    q = np.full((len(a), 4), np.nan)
    if (~bad).any():
        q[~bad] = rot.from_matrix(m[~bad])
    p = (a + b + c) / 3.0
    p[bad] = np.nan
    return p, q


def _pick_markers(path: str, labels: List[str], markers) -> List[int]:
    if markers is None or len(markers) != 3:
        raise InvalidArgumentError(f"{path}: markers= must name three markers on one rigid body (markers: {', '.join(labels)})")
    out = []
    for m in markers:
        if m not in labels:
            raise InvalidArgumentError(f"{path}: no marker named {m!r} (markers: {', '.join(labels)})")
        out.append(labels.index(m))
    return out


def _read_qualisys_tsv(path: str, markers):
    """Qualisys Track Manager 3D export: KEY<TAB>value header lines (NO_OF_FRAMES, FREQUENCY,
    MARKER_NAMES...), optionally a ``Frame Time`` column header, then rows of X Y Z per
    marker in mm; 0.000 for all three coordinates marks a missing marker."""
    try:
        with open(path, encoding="utf-8-sig") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise FileError(f"{path}: cannot read ({e})", path) from None
    meta: Dict[str, List[str]] = {}
    j = 0
    while j < len(lines):
        cells = lines[j].split("\t")
        if cells and re.fullmatch(r"[A-Z_][A-Z0-9_]*", cells[0] or "") and not _is_number(cells[0]):
            meta[cells[0]] = cells[1:]
            j += 1
        else:
            break
    if "MARKER_NAMES" not in meta or "FREQUENCY" not in meta:
        raise ParseError(f"{path}: not a Qualisys TSV export (no MARKER_NAMES or FREQUENCY header)", path, "MARKER_NAMES")
    labels = [m for m in meta["MARKER_NAMES"] if m]
    try:
        freq = float(meta["FREQUENCY"][0])
    except (ValueError, IndexError):
        raise ParseError(f"{path}: FREQUENCY is not a number", path, "FREQUENCY") from None
    if not (math.isfinite(freq) and freq > 0):
        raise ParseError(f"{path}: FREQUENCY must be a positive number", path, "FREQUENCY")
    idx = _pick_markers(path, labels, markers)
    lead = 0
    if j < len(lines) and lines[j].split("\t")[:1] == ["Frame"]:
        head = lines[j].split("\t")
        lead = 2 if len(head) > 1 and head[1] == "Time" else 1
        j += 1
    rows = [(k + 1, ln.split("\t")) for k, ln in enumerate(lines) if k >= j and ln.strip()]
    need = lead + 3 * len(labels)
    n = len(rows)
    pts = np.empty((n, 3, 3))
    times = np.empty(n)
    for r, (line, cells) in enumerate(rows):
        cells = [c for c in cells]
        while cells and cells[-1] == "":
            cells.pop()
        if len(cells) < need:
            raise ParseError(f"{path}: row {line}: {len(cells)} columns, {need} expected ({len(labels)} markers × 3{' + frame, time' if lead else ''})", path, f"row {line}")
        try:
            times[r] = float(cells[1]) if lead == 2 else r / freq
        except ValueError:
            raise ParseError(f"{path}: row {line}, column 2 (Time): {cells[1]!r} is not a number", path, f"row {line}.Time") from None
        for a, m in enumerate(idx):
            for c in range(3):
                col = lead + 3 * m + c
                try:
                    pts[r, a, c] = float(cells[col])
                except ValueError:
                    raise ParseError(f"{path}: row {line}, column {col + 1} ({labels[m]} {'XYZ'[c]}): {cells[col]!r} is not a number",
                                     path, f"row {line}.{labels[m]} {'XYZ'[c]}") from None
    missing = np.all(pts == 0.0, axis=2)
    pts[missing] = np.nan
    p, q = _frame_of_markers(pts[:, 0], pts[:, 1], pts[:, 2])
    return times, p, q


def _read_c3d(path: str, markers):
    try:
        import c3d  # the maintained pure-Python C3D reader (optional extra "imitation")
    except ImportError:
        raise MissingPackageError("reading C3D needs the 'c3d' package: pip install 'multiskill[imitation]'", "c3d") from None
    try:
        with open(path, "rb") as f:
            reader = c3d.Reader(f)
            labels = [s.strip() for s in reader.point_labels]
            idx = _pick_markers(path, labels, markers)
            rate = float(reader.point_rate)
            unit_text = ""
            try:
                unit_text = reader.get("POINT:UNITS").string_value.strip().lower()
            except Exception:  # a file without POINT:UNITS: C3D's default is mm
                unit_text = "mm"
            frames = []
            for _, points, _analog in reader.read_frames():
                sel = points[idx, :4].astype(float)
                xyz = sel[:, :3].copy()
                xyz[sel[:, 3] < 0] = np.nan  # residual -1: the marker was not seen
                frames.append(xyz)
    except (MissingPackageError, InvalidArgumentError):
        raise
    except Exception as e:  # the reader's own errors on a damaged file
        raise ParseError(f"{path}: not a readable C3D file ({type(e).__name__}: {e})", path, "c3d") from None
    if not frames:
        raise ParseError(f"{path}: no frames", path, "frames")
    if not (math.isfinite(rate) and rate > 0):
        raise ParseError(f"{path}: the point rate {rate} is not a positive number", path, "POINT:RATE")
    pts = np.stack(frames)
    unit = {"mm": 0.001, "cm": 0.01, "m": 1.0}.get(unit_text, 0.001)
    p, q = _frame_of_markers(pts[:, 0], pts[:, 1], pts[:, 2])
    return np.arange(len(pts)) / rate, p, q, unit
