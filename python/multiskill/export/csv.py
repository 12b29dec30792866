"""CSV joint trajectories.

One header line, then one row per sample::

    time,x,y,z,qx,qy,qz,qw,<joint 0>,<joint 1>,...

``time`` in seconds; ``x, y, z`` the root (pelvis) position in metres and ``qx, qy, qz, qw``
its orientation as a unit quaternion, world frame (z up); then one column per joint, named
as in ``Humanoid.joint_names``, radians (metres for prismatic joints). Numbers are written
as Python's shortest round-trip form, so a file reads back to exactly the same floats.
Reading accepts the columns in any order but requires every column exactly once.

With ``velocities=True`` the velocities and accelerations (``Trajectory.v``, ``Trajectory.a``:
Pinocchio's convention, ``dof = 6 + joints`` each) follow::

    ...,v_x,v_y,v_z,v_rx,v_ry,v_rz,v_<joint 0>,...,a_x,a_y,a_z,a_rx,a_ry,a_rz,a_<joint 0>,...

``v_x, v_y, v_z`` the root's linear velocity (m/s) and ``v_rx, v_ry, v_rz`` its angular
velocity (rad/s), both in the root's own frame; ``v_<joint>`` the joint rates (rad/s, m/s);
``a_*`` their rates (per second). Reading accepts these columns (all of either group, or
none) and checks that they are numbers; the trajectory read back recomputes ``v`` and ``a``
from its samples, so the values are not taken from the file.
"""

from __future__ import annotations

import csv as _csv
import math
import os
from pathlib import Path
from typing import List, Tuple, Union

import numpy as np

from ..errors import FileError, ParseError

__all__ = ["write_csv", "read_csv", "column_names", "velocity_column_names"]

PathLike = Union[str, "os.PathLike[str]"]


def column_names(h) -> List[str]:
    """The header for humanoid ``h``: ``time``, ``x y z qx qy qz qw``, the joint names."""
    from ..trajectory import ROOT_COLUMNS

    return ["time", *ROOT_COLUMNS, *h.joint_names]


def velocity_column_names(h) -> Tuple[List[str], List[str]]:
    """The velocity and the acceleration columns for humanoid ``h``: ``v_x ... v_rz``, then
    ``v_<joint>``; the same with ``a_``."""
    from ..trajectory import ROOT_TWIST_NAMES

    names = [*ROOT_TWIST_NAMES, *h.joint_names]
    return [f"v_{n}" for n in names], [f"a_{n}" for n in names]


def write_csv(traj, path: PathLike, velocities: bool = False) -> None:
    """Writes ``traj`` (a :class:`~multiskill.Trajectory`) to ``path``; with ``velocities``,
    its ``v`` and ``a`` as further columns."""
    cols = column_names(traj.humanoid)
    data = np.column_stack([traj.times, traj.Q])
    if velocities:
        vc, ac = velocity_column_names(traj.humanoid)
        cols = [*cols, *vc, *ac]
        data = np.column_stack([data, traj.v, traj.a])
    with open(path, "w", newline="") as f:
        f.write(",".join(cols) + "\n")
        for row in data:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def read_csv(h, path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """``(times (T,), Q (T, nq))`` from a CSV file for humanoid ``h``.

    Raises :class:`~multiskill.errors.FileError` if the file cannot be read and
    :class:`~multiskill.errors.ParseError` (with ``.path`` and ``.field``) if the header does
    not name exactly ``time``, the root columns and ``h``'s joints, or a value is not a number.
    """
    p = str(path)
    try:
        f = open(p, newline="")
    except OSError as e:
        raise FileError(f"{p}: cannot read the trajectory: {e.strerror or e}", path=p) from e
    with f:
        rows = list(_csv.reader(f))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise ParseError(f"{p}: empty file (expected a header line naming the columns)", path=p, field="header")
    header = [c.strip() for c in rows[0]]
    expected = column_names(h)
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise ParseError(f"{p}: header: column {dup[0]!r} appears more than once", path=p, field=f"header.{dup[0]}")
    # Velocity and acceleration columns are optional, but a group comes whole.
    n_base = len(expected)
    for group in velocity_column_names(h):
        present = [c for c in group if c in header]
        if present:
            lacking = [c for c in group if c not in header]
            if lacking:
                raise ParseError(f"{p}: header: has {present[0]!r} but not {lacking[0]!r} (the {group[0][0]}_ columns come all or none)", path=p, field=f"header.{lacking[0]}")
            expected = [*expected, *group]
    missing = [c for c in expected if c not in header]
    unknown = [c for c in header if c not in expected]
    if missing or unknown:
        parts = []
        if missing:
            parts.append(f"missing column{'s' if len(missing) > 1 else ''} {', '.join(map(repr, missing[:5]))}" + (" ..." if len(missing) > 5 else ""))
        if unknown:
            parts.append(f"unknown column{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown[:5]))}" + (" ..." if len(unknown) > 5 else ""))
        field = f"header.{(missing or unknown)[0]}"
        raise ParseError(
            f"{p}: header: {'; '.join(parts)} (model {h.name!r} needs: time, x, y, z, qx, qy, qz, qw, then its {len(h.joint_names)} joints)",
            path=p,
            field=field,
        )
    order = [header.index(c) for c in expected]
    data = np.empty((len(rows) - 1, len(expected)))
    for i, r in enumerate(rows[1:]):
        line = i + 2
        if len(r) != len(header):
            raise ParseError(f"{p}: line {line}: {len(r)} values, the header names {len(header)} columns", path=p, field=f"line {line}")
        for j, k in enumerate(order):
            try:
                v = float(r[k])
            except ValueError:
                raise ParseError(f"{p}: line {line}, column {expected[j]!r}: {r[k]!r} is not a number", path=p, field=f"line {line}.{expected[j]}") from None
            if not math.isfinite(v):
                raise ParseError(f"{p}: line {line}, column {expected[j]!r}: {r[k]!r} is not finite", path=p, field=f"line {line}.{expected[j]}")
            data[i, j] = v
    if len(data) == 0:
        raise ParseError(f"{p}: no samples after the header", path=p, field="rows")
    bad = np.nonzero(np.diff(data[:, 0]) <= 0)[0]
    if len(bad):
        line = int(bad[0]) + 3
        raise ParseError(f"{p}: line {line}: time {data[bad[0] + 1, 0]!r} does not increase", path=p, field=f"line {line}.time")
    return data[:, 0].copy(), data[:, 1:n_base].copy()
