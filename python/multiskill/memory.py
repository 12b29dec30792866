"""The task memory: solved reaching tasks, remembered in one SQLite file (paper §4).

    >>> import multiskill as ms
    >>> with ms.Memory("tasks.db") as mem:                      # doctest: +SKIP
    ...     task_id = mem.add(record)                            # a task record (a dict)
    ...     near = mem.candidates(record["model"]["hash"], "right", [0.4, -0.2, 1.0], 0.1)

A *task record* is a plain, JSON-able dict (format ``multiskill-task``, version 1; fields in
:func:`validate_record` and ``docs/task-memory.md``), everything in the body frame at the
start of the reach, so that a task remembered in one place helps the same task elsewhere.
The planner's Rust side produces records as JSON text; :meth:`Memory.add` takes either.

Storage: Python's standard-library ``sqlite3`` rather than ``rusqlite`` in the core. The
memory is not on the planner's hot path (one query per plan, one insert per solved task), so
Python's speed does not matter there, and the standard library needs no compiled dependency
(SQLite itself ships with Python). The core stays free of storage code.

The file (``docs/task-memory.md``):

- a ``meta`` table names the format (``multiskill-task-memory``) and holds the grid's cell
  size; ``PRAGMA user_version`` is the schema version (:data:`SCHEMA_VERSION`). Another
  SQLite file is told apart (:class:`NotAMemoryError`), another version refused
  (:class:`MemoryVersionError`).
- ``tasks``: one row per task: id, content hash, time added, model, hand, skill, scene, cell.
- ``scoring``: the pre-filter's key (model hash, hand, the target's grid cell, id) and the
  similarity's scoring fields (target, and little-endian float64 blobs), clustered by that
  key (WITHOUT ROWID, 16 kB pages), so that :meth:`Memory.candidates` reads a few runs of
  pages and parses no JSON.
- ``records``: the full record as canonical JSON text (sorted keys, Python's ``repr`` of
  floats, which round-trips every float64 exactly), read only when asked for.
- ``demonstrations`` (made on the first :meth:`Memory.add_demonstration`; a file without it
  is still a version-1 memory, and an older reader ignores it): demonstrated tasks (paper
  §4.3), a demonstration's segments (docs/imitation.md) by name, whose segment ends are the
  constrained attractors of later relocations (``ms.plan(..., memory=mem,
  demonstration=name)``).
- a content hash (SHA-256 of that text) is unique: a record identical to a stored one is
  stored once (:meth:`Memory.add` returns the stored id), which is how merges deduplicate.

Concurrency: WAL journal, ``synchronous=FULL``, every write one ``BEGIN IMMEDIATE``
transaction, and a busy timeout (``timeout``, 30 s), so several processes may add at once and
nothing is lost; a killed process leaves every committed record and no half-written one.
Open one :class:`Memory` per process (a connection must not cross a ``fork``).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import re
import sqlite3
import time
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from .errors import (
    CorruptMemoryError,
    FileError,
    InvalidArgumentError,
    MemoryFileError,
    MemoryVersionError,
    NotAMemoryError,
    ParseError,
    TaskMemoryError,
    TaskRecordError,
    UnknownTaskError,
)

__all__ = [
    "Memory",
    "Candidate",
    "StoredTask",
    "validate_record",
    "record_json",
    "RECORD_FORMAT",
    "RECORD_VERSION",
    "FILE_FORMAT",
    "SCHEMA_VERSION",
    "DEFAULT_CELL_SIZE",
]

#: The task record's format name and version (the ``format`` and ``version`` fields).
RECORD_FORMAT = "multiskill-task"
RECORD_VERSION = 1
#: The memory file's format name (``meta.format``) and schema version (``PRAGMA user_version``).
FILE_FORMAT = "multiskill-task-memory"
SCHEMA_VERSION = 1
#: The pre-filter grid's cell size for a new file, m. Only speed depends on it (the answer of
#: ``candidates`` is exact for any size): a cell about the query radius keeps both the cells a
#: query names (≤ 27 at radius = cell) and the rows it reads (at 100,000 tasks, radius and
#: cell 0.1 m: 20 cells, 631 rows for 141 answers) small. 0.1 m is that radius for the reaches
#: the similarity compares: a hand's length, within which a remembered target's attractors
#: stay useful (bench/memory.py measures cells of 0.05-0.2 m).
DEFAULT_CELL_SIZE = 0.1

#: How far a unit quaternion may be from norm 1: a quaternion written with 7 significant digits.
_UNIT_TOLERANCE = 1e-6
#: A grid coordinate's range (21 bits each, packed in one integer column).
_CELL_BITS = 21
_CELL_HALF = 1 << (_CELL_BITS - 1)
#: Above this many cells in a query's bounding box the query filters by model and hand alone
#: (the exact distance still decides): naming more cells costs more than it saves.
_MAX_QUERY_CELLS = 1000
_SQLITE_MAGIC = b"SQLite format 3\x00"
_PAGE = 256  # rows per page when iterating
#: What building the in-process target index costs per stored task, s: reading its key and
#: target from the file and making the arrays (measured 2-3 µs at 100,000 tasks). The
#: automatic choice (``Memory(target_index=None)``) builds the index once the SQL queries have
#: cost about that much (the ski-rental rule: never more than twice the better choice made
#: knowing how many queries will come), so it needs the figure only to within a factor.
_INDEX_SECONDS_PER_TASK = 3e-6
#: Candidates per statement when reading their scoring rows (their cells and, without
#: json_each, their ids one parameter each: under SQLite's oldest limit of 999 parameters).
_READ_CHUNK = 400


def _sqlite_has_json_each() -> bool:
    try:
        sqlite3.connect(":memory:").execute("SELECT value FROM json_each('[1]')").fetchall()
        return True
    except sqlite3.Error:
        return False


_HAS_JSON_EACH = _sqlite_has_json_each()

_KEYS = (
    "format", "version", "model", "hand", "skill", "scene", "seed", "target", "orientation",
    "start_q", "goal_q", "arm", "start_param", "goal_param", "obstacles_start", "obstacles_goal",
    "radius", "path", "attractors", "stats", "mobility",
)
_STATS_INT = ("rrt_nodes", "collision_checks", "reach_checks")


# --- record validation -----------------------------------------------------------------------


def _fail(field: str, what: str) -> TaskRecordError:
    return TaskRecordError(f"task record: {field}: {what}" if field else f"task record: {what}", field=field)


def _is_seq(x: Any) -> bool:
    return isinstance(x, (list, tuple, np.ndarray))


def _number(x: Any, field: str) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise _fail(field, f"expected a number, got {type(x).__name__} {x!r}"[:200])
    f = float(x)
    if not math.isfinite(f):
        raise _fail(field, f"expected a finite number, got {f!r}")
    return f


def _integer(x: Any, field: str, lo: Optional[int] = None, hi: Optional[int] = None) -> int:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        raise _fail(field, f"expected an integer, got {type(x).__name__} {x!r}"[:200])
    i = int(x)
    if lo is not None and i < lo:
        raise _fail(field, f"expected an integer >= {lo}, got {i}")
    if hi is not None and i >= hi:
        raise _fail(field, f"expected an integer < {hi}, got {i}")
    return i


def _string(x: Any, field: str) -> str:
    if not isinstance(x, str):
        raise _fail(field, f"expected a string, got {type(x).__name__} {x!r}"[:200])
    if not x:
        raise _fail(field, "expected a non-empty string")
    return x


def _numbers(x: Any, field: str, length: Optional[int] = None, min_length: int = 0) -> List[float]:
    if isinstance(x, list) and set(map(type, x)) <= {float} and math.isfinite(sum(x)):
        out = list(x)  # all floats and finite (a finite sum has no inf or NaN): the usual case
    elif not _is_seq(x):
        raise _fail(field, f"expected a list of numbers, got {type(x).__name__}")
    else:  # element by element, to name the bad one
        out = [_number(v, f"{field}[{i}]") for i, v in enumerate(x)]
    if length is not None and len(out) != length:
        raise _fail(field, f"expected {length} numbers, got {len(out)}")
    if len(out) < min_length:
        raise _fail(field, f"expected at least {min_length} numbers, got {len(out)}")
    return out


def _unit(q: Sequence[float], field: str) -> None:
    n = math.sqrt(sum(v * v for v in q))
    if abs(n - 1.0) > _UNIT_TOLERANCE:
        raise _fail(field, f"expected a unit quaternion, its norm is {n!r}")


def _mapping(x: Any, field: str, keys: Sequence[str], optional: Sequence[str] = ()) -> Mapping[str, Any]:
    if not isinstance(x, Mapping):
        raise _fail(field, f"expected an object, got {type(x).__name__}")
    prefix = f"{field}." if field else ""
    for k in keys:
        if k not in x:
            raise _fail(f"{prefix}{k}", "missing")
    extra = sorted(str(k) for k in x if k not in keys and k not in optional)
    if extra:
        raise _fail(f"{prefix}{extra[0]}", f"unknown field (a version-{RECORD_VERSION} record has: {', '.join([*keys, *optional])})")
    return x


def _boxes(x: Any, field: str) -> List[List[float]]:
    if not _is_seq(x):
        raise _fail(field, "expected a list of boxes [cx, cy, cz, hx, hy, hz, qw, qx, qy, qz]")
    out = []
    for i, b in enumerate(x):
        f = f"{field}[{i}]"
        box = _numbers(b, f, length=10)
        for j in (3, 4, 5):
            if box[j] < 0.0:
                raise _fail(f"{f}[{j}]", f"a half extent must not be negative, got {box[j]!r}")
        _unit(box[6:10], f"{f}[6:10]")
        out.append(box)
    return out


def validate_record(d: Any) -> Dict[str, Any]:
    """Checks a task record (version 1) and returns it normalised: a new dict of plain lists,
    floats and ints (numpy arrays and tuples accepted). A bad field raises
    :class:`~multiskill.errors.TaskRecordError` whose ``.field`` names it (``target[2]``,
    ``stats.rrt_nodes``, ``obstacles_goal[1][6:10]``).

    Fields (everything in the body frame at the start of the reach; m, rad)::

        format "multiskill-task", version 1
        model {name, hash (lowercase hex of the model's kinematics)}
        hand "left" | "right", skill (e.g. "reach_right"), scene str | None, seed int | None
        target [x, y, z], orientation [w, x, y, z] | None (unit)
        start_q, goal_q: whole configurations (equal lengths >= 7, root quaternion unit)
        arm: indices into q of the hand's arm joints (distinct, 7 <= i < len(q))
        start_param, goal_param: the reach skill's parameters (equal lengths >= 1)
        obstacles_start, obstacles_goal: boxes [cx, cy, cz, hx, hy, hz, qw, qx, qy, qz]
        radius: the radius those obstacles were picked within (> 0)
        path: the palm's path [[x, y, z]...] (>= 2 points)
        attractors: reach parameters [[...]...] (each as long as start_param)
        stats {rrt_nodes, collision_checks, reach_checks (ints >= 0), time_s (>= 0)}
        mobility {skills [str...], stance [x, y, yaw], steps [{skill, param, memo?}...]} (the
            plan's skills; where the body stood when it reached, in the start's body frame; the
            mobility motions' skills and parameters, start's body frame, and what a motion's
            making searched for when it did: a walk's footsteps [foot 0|1, x, y, yaw]...)
    """
    if isinstance(d, (str, bytes)):
        raise _fail("", "expected a dict (parse JSON text first, or pass it to Memory.add)")
    r = _mapping(d, "", _KEYS)
    if r["format"] != RECORD_FORMAT:
        raise _fail("format", f"expected {RECORD_FORMAT!r}, got {r['format']!r}"[:200])
    version = _integer(r["version"], "version")
    if version != RECORD_VERSION:
        raise _fail("version", f"this multiskill reads task records of version {RECORD_VERSION}, got {version}")
    model = _mapping(r["model"], "model", ("name", "hash"))
    name = _string(model["name"], "model.name")
    mhash = _string(model["hash"], "model.hash")
    if any(c not in "0123456789abcdef" for c in mhash):
        raise _fail("model.hash", f"expected lowercase hexadecimal, got {mhash!r}"[:200])
    hand = r["hand"]
    if hand not in ("left", "right"):
        raise _fail("hand", f"expected 'left' or 'right', got {hand!r}"[:200])
    skill = _string(r["skill"], "skill")
    scene = None if r["scene"] is None else _string(r["scene"], "scene")
    seed = None if r["seed"] is None else _integer(r["seed"], "seed", 0, 1 << 64)
    target = _numbers(r["target"], "target", length=3)
    orientation = None
    if r["orientation"] is not None:
        orientation = _numbers(r["orientation"], "orientation", length=4)
        _unit(orientation, "orientation")
    start_q = _numbers(r["start_q"], "start_q", min_length=7)
    goal_q = _numbers(r["goal_q"], "goal_q", min_length=7)
    if len(goal_q) != len(start_q):
        raise _fail("goal_q", f"expected {len(start_q)} numbers (as start_q), got {len(goal_q)}")
    _unit(start_q[3:7], "start_q[3:7]")
    _unit(goal_q[3:7], "goal_q[3:7]")
    if not _is_seq(r["arm"]) or len(r["arm"]) == 0:
        raise _fail("arm", "expected a non-empty list of joint indices into q")
    arm = [_integer(v, f"arm[{i}]", 7, len(start_q)) for i, v in enumerate(r["arm"])]
    if len(set(arm)) != len(arm):
        raise _fail("arm", f"indices repeat: {arm}")
    start_param = _numbers(r["start_param"], "start_param", min_length=1)
    goal_param = _numbers(r["goal_param"], "goal_param", length=len(start_param))
    obstacles_start = _boxes(r["obstacles_start"], "obstacles_start")
    obstacles_goal = _boxes(r["obstacles_goal"], "obstacles_goal")
    radius = _number(r["radius"], "radius")
    if radius <= 0.0:
        raise _fail("radius", f"expected a positive radius, got {radius!r}")
    if not _is_seq(r["path"]) or len(r["path"]) < 2:
        raise _fail("path", "expected a list of at least 2 points [x, y, z]")
    path = [_numbers(p, f"path[{i}]", length=3) for i, p in enumerate(r["path"])]
    if not _is_seq(r["attractors"]):
        raise _fail("attractors", "expected a list of reach parameters")
    attractors = [_numbers(a, f"attractors[{i}]", length=len(start_param)) for i, a in enumerate(r["attractors"])]
    st = _mapping(r["stats"], "stats", (*_STATS_INT, "time_s"))
    stats: Dict[str, Any] = {k: _integer(st[k], f"stats.{k}", 0) for k in _STATS_INT}
    stats["time_s"] = _number(st["time_s"], "stats.time_s")
    if stats["time_s"] < 0.0:
        raise _fail("stats.time_s", f"expected a time >= 0, got {stats['time_s']!r}")
    mob = _mapping(r["mobility"], "mobility", ("skills", "stance", "steps"))
    if not _is_seq(mob["skills"]):
        raise _fail("mobility.skills", "expected a list of skill names")
    skills = [_string(s, f"mobility.skills[{i}]") for i, s in enumerate(mob["skills"])]
    stance = _numbers(mob["stance"], "mobility.stance", length=3)
    if not _is_seq(mob["steps"]):
        raise _fail("mobility.steps", "expected a list of {skill, param}")
    steps = []
    for i, st in enumerate(mob["steps"]):
        st = _mapping(st, f"mobility.steps[{i}]", ("skill", "param"), optional=("memo",))
        step = {"skill": _string(st["skill"], f"mobility.steps[{i}].skill"), "param": _numbers(st["param"], f"mobility.steps[{i}].param", min_length=1)}
        # What the motion's making searched for (a walk's footsteps, four numbers each), so
        # that a replay skips the search; absent when there was none.
        if "memo" in st:
            step["memo"] = _numbers(st["memo"], f"mobility.steps[{i}].memo", min_length=1)
        steps.append(step)
    return {
        "format": RECORD_FORMAT,
        "version": RECORD_VERSION,
        "model": {"name": name, "hash": mhash},
        "hand": hand,
        "skill": skill,
        "scene": scene,
        "seed": seed,
        "target": target,
        "orientation": orientation,
        "start_q": start_q,
        "goal_q": goal_q,
        "arm": arm,
        "start_param": start_param,
        "goal_param": goal_param,
        "obstacles_start": obstacles_start,
        "obstacles_goal": obstacles_goal,
        "radius": radius,
        "path": path,
        "attractors": attractors,
        "stats": stats,
        "mobility": {"skills": skills, "stance": stance, "steps": steps},
    }


def record_json(record: Mapping[str, Any]) -> str:
    """A (validated) record's canonical JSON text: sorted keys, no spaces, floats as Python's
    ``repr`` (which reads back as the same float64). Its SHA-256 is the content hash."""
    return json.dumps(record, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _parse_record(x: Any, where: str = "") -> Dict[str, Any]:
    """A record from a dict or JSON text, validated; ``where`` prefixes error messages."""
    if isinstance(x, (bytes, bytearray)):
        x = x.decode("utf-8", errors="replace")
    if isinstance(x, str):
        try:
            x = json.loads(x)
        except json.JSONDecodeError as e:
            raise TaskRecordError(f"{where}task record: not JSON: {e}", field="") from None
    try:
        return validate_record(x)
    except TaskRecordError as e:
        if not where:
            raise
        raise TaskRecordError(f"{where}{e}", field=e.field) from None


# --- the grid --------------------------------------------------------------------------------


def _pack_cell(cx: int, cy: int, cz: int) -> int:
    return ((cx + _CELL_HALF) << (2 * _CELL_BITS)) | ((cy + _CELL_HALF) << _CELL_BITS) | (cz + _CELL_HALF)


def _cell_of(target: Sequence[float], cell_size: float) -> int:
    c = [math.floor(v / cell_size) for v in target]
    if any(not -_CELL_HALF <= k < _CELL_HALF for k in c):
        raise _fail("target", f"more than {_CELL_HALF * cell_size:g} m from the body: {list(target)}")
    return _pack_cell(*c)


def _axis_cells(t: float, r: float, c: float) -> List[Tuple[int, float]]:
    """The cells k along one axis whose slab [k c, (k+1) c] lies within r of t, with the
    squared distance from t to the slab."""
    out = []
    for k in range(math.floor((t - r) / c), math.floor((t + r) / c) + 1):
        d = max(k * c - t, 0.0, t - (k + 1) * c)
        out.append((k, d * d))
    return out


def _f64(x: Any) -> bytes:
    return np.asarray(x, dtype="<f8").tobytes()


# --- results ---------------------------------------------------------------------------------


class Candidate:
    """A stored task whose target lies within the query's radius: the similarity's scoring
    fields as numpy arrays (read-only, made on first use), the full record on demand.

    ``id``; ``target`` (3,); ``orientation`` (4,) w, x, y, z, NaN if the task had none;
    ``start_arm`` (k,): ``start_q[arm]``; ``start_param``: the reach's start landmark;
    ``radius``: the local obstacles' radius; ``obstacles_start`` (n, 10), ``obstacles_goal``
    (m, 10): boxes centre, half extents, quaternion w, x, y, z; ``record``: the full dict
    (parsed from the file when first asked for). All in the body frame of the task's start.

    A query answered by the memory's in-process target index knows only the ids and targets;
    the other fields are read from the file on first use, for every candidate of that query
    not read yet, in one statement (or for a chosen few: :meth:`Memory.read_scoring`). A task
    another process removed meanwhile raises :class:`~multiskill.errors.UnknownTaskError`.
    """

    __slots__ = ("id", "_target", "_row", "_group", "_cell", "_batch", "_memory", "_record", "_record_json")

    def __init__(
        self,
        task_id: int,
        target: Sequence[float],
        row: Optional[Tuple[Any, ...]],
        memory: "Memory",
        group: Optional[Tuple[str, str]] = None,
        cell: Optional[int] = None,
        batch: Optional[List["Candidate"]] = None,
    ) -> None:
        self.id: int = task_id
        self._target = target
        # (id, tx, ty, tz, orientation, start_arm, obstacles_start, obstacles_goal, start_param,
        # radius), None until read, False if the task was gone when read.
        self._row: Any = row
        self._group, self._cell = group, cell  # (model_hash, hand), cell: the scoring row's key, with id
        self._batch = batch  # the candidates of the same query, read together
        self._memory = memory
        self._record: Optional[Dict[str, Any]] = None
        self._record_json: Optional[str] = None

    def _scoring(self) -> Tuple[Any, ...]:
        if self._row is None:
            self._memory.read_scoring([c for c in (self._batch or [self]) if c._row is None])
        if self._row is False:
            raise UnknownTaskError(f"{self._memory.path}: task {self.id} was removed from the task memory", self._memory.path, self.id)
        return self._row

    # Each array is made on access, a view of the row's bytes (cheap: no copy), so that a
    # candidate the scorer never looks at costs nothing.
    @property
    def target(self) -> np.ndarray:
        return np.array(self._target, dtype=float)

    @property
    def orientation(self) -> np.ndarray:
        b = self._scoring()[4]
        return np.full(4, np.nan) if b is None else np.frombuffer(b, dtype="<f8")

    @property
    def start_arm(self) -> np.ndarray:
        return np.frombuffer(self._scoring()[5], dtype="<f8")

    @property
    def obstacles_start(self) -> np.ndarray:
        return np.frombuffer(self._scoring()[6], dtype="<f8").reshape(-1, 10)

    @property
    def obstacles_goal(self) -> np.ndarray:
        return np.frombuffer(self._scoring()[7], dtype="<f8").reshape(-1, 10)

    @property
    def start_param(self) -> np.ndarray:
        return np.frombuffer(self._scoring()[8], dtype="<f8")

    @property
    def radius(self) -> float:
        return float(self._scoring()[9])

    @property
    def record(self) -> Dict[str, Any]:
        if self._record is None:
            self._record = json.loads(self.record_json)
        return self._record

    @property
    def record_json(self) -> str:
        """The record's JSON text, as stored (what the core reads)."""
        if self._record_json is None:
            self._record_json = self._memory.get_json(self.id)
        return self._record_json

    def __repr__(self) -> str:
        t = self._target
        return f"Candidate(id={self.id}, target=[{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}])"


class _Batch(list):
    """The candidates of one query answered by the target index (read together), and the
    query's ball: (x, y, z, radius²)."""

    ball: Tuple[float, float, float, float]


class _TargetGroup:
    """The stored targets of one model (hash) and hand: sorted by (cell, id) in numpy arrays,
    and those added since in a short unsorted tail."""

    __slots__ = ("cells", "ids", "xyz", "tail_cells", "tail_ids", "tail_xyz")

    def __init__(self, cells: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> None:
        self.cells, self.ids, self.xyz = cells, ids, xyz
        self.tail_cells: List[int] = []
        self.tail_ids: List[int] = []
        self.tail_xyz: List[Tuple[float, float, float]] = []

    def add(self, cell: int, task_id: int, x: float, y: float, z: float) -> None:
        self.tail_cells.append(cell)
        self.tail_ids.append(task_id)
        self.tail_xyz.append((x, y, z))
        # Merged when the tail is a sixteenth of the sorted part: a query's brute-force scan
        # of the tail then costs at most that fraction of a whole-group scan, and the sort's
        # cost per added task stays constant (amortised).
        if len(self.tail_ids) > max(64, len(self.ids) // 16):
            cells, ids, xyz = self._with_tail(self.cells, self.ids, self.xyz)
            order = np.lexsort((ids, cells))
            self.cells, self.ids, self.xyz = cells[order], ids[order], xyz[order]
            self.tail_cells, self.tail_ids, self.tail_xyz = [], [], []

    def _with_tail(self, cells: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.tail_ids:
            return cells, ids, xyz
        return (
            np.concatenate([cells, np.array(self.tail_cells, dtype=np.int64)]),
            np.concatenate([ids, np.array(self.tail_ids, dtype=np.int64)]),
            np.concatenate([xyz, np.array(self.tail_xyz, dtype=float)]),
        )

    def within(self, cells: Optional[List[int]], t: np.ndarray, r2: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ids, cells, targets) in id order of the tasks whose target is within sqrt(r2) of
        t, among the named cells (None: all)."""
        if cells is None:
            ids, cs, xyz = self.ids, self.cells, self.xyz
        else:
            want = np.asarray(cells, dtype=np.int64)
            lo = np.searchsorted(self.cells, want, "left")
            spans = np.searchsorted(self.cells, want, "right") - lo
            keep = spans > 0
            lo, spans = lo[keep], spans[keep]
            # The indices lo[k] .. lo[k] + spans[k] - 1 of every named cell, in one array.
            starts = np.cumsum(spans) - spans
            pick = np.repeat(lo - starts, spans) + np.arange(int(spans.sum()))
            ids, cs, xyz = self.ids[pick], self.cells[pick], self.xyz[pick]
        cs, ids, xyz = self._with_tail(cs, ids, xyz)
        # The same sum, in the same order, as the SQL path's expression: the same answer for
        # a target at exactly the radius.
        d = xyz - t
        inside = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2] <= r2
        ids, cs, xyz = ids[inside], cs[inside], xyz[inside]
        order = np.argsort(ids, kind="stable")
        return ids[order], cs[order], xyz[order]


class _TargetIndex:
    """Every stored task's (model hash, hand, cell, id, target), in this process: answers
    :meth:`Memory.candidates` without SQL. Kept current by :meth:`Memory._index_current`."""

    def __init__(self, rows: List[Tuple[Any, ...]], version: int) -> None:
        self.groups: Dict[Tuple[str, str], _TargetGroup] = {}
        self.version = version  # PRAGMA data_version when last brought up to date
        self.count = 0
        self.max_id = 0
        # rows come in the scoring table's key order (model_hash, hand, cell, id).
        start = 0
        for k in range(1, len(rows) + 1):
            if k == len(rows) or rows[k][:2] != rows[start][:2]:
                part = rows[start:k]
                cells = np.array([r[2] for r in part], dtype=np.int64)  # exact: beyond float's 2^53
                ids = np.array([r[3] for r in part], dtype=np.int64)
                xyz = np.array([r[4:7] for r in part], dtype=float).reshape(-1, 3)
                self.groups[rows[start][:2]] = _TargetGroup(cells, ids, xyz)
                start = k
        self.count = len(rows)
        self.max_id = max((r[3] for r in rows), default=0)

    def add(self, rows: Iterable[Tuple[Any, ...]]) -> None:
        for mh, hand, cell, task_id, x, y, z in rows:
            g = self.groups.get((mh, hand))
            if g is None:
                g = self.groups[(mh, hand)] = _TargetGroup(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)))
            g.add(cell, task_id, x, y, z)
            self.count += 1
            self.max_id = max(self.max_id, task_id)


class StoredTask(NamedTuple):
    """A stored task as :meth:`Memory.entries` gives it."""

    id: int
    added_at: float  # Unix time (s) the task was first added (kept by merges)
    content_hash: str  # SHA-256 (hex) of the record's canonical JSON
    record: Dict[str, Any]


# --- the memory ------------------------------------------------------------------------------

_SCHEMA = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL) WITHOUT ROWID",
    # AUTOINCREMENT: an id, once removed, never names another task.
    """CREATE TABLE tasks (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        content_hash TEXT NOT NULL UNIQUE,
        added_at REAL NOT NULL,
        model_name TEXT NOT NULL,
        model_hash TEXT NOT NULL,
        hand TEXT NOT NULL,
        skill TEXT NOT NULL,
        scene TEXT,
        cell INTEGER NOT NULL)""",
    # The pre-filter and the scoring columns, clustered by their key: the tasks of one grid
    # cell lie together, so a query reads a few runs of pages rather than one page per task
    # (measured 7x faster at 100,000 tasks than a rowid table under an index).
    """CREATE TABLE scoring (
        model_hash TEXT NOT NULL,
        hand TEXT NOT NULL,
        cell INTEGER NOT NULL,
        id INTEGER NOT NULL,
        tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
        orientation BLOB,
        start_arm BLOB NOT NULL,
        obstacles_start BLOB NOT NULL,
        obstacles_goal BLOB NOT NULL,
        start_param BLOB NOT NULL,
        radius REAL NOT NULL,
        PRIMARY KEY (model_hash, hand, cell, id)) WITHOUT ROWID""",
    # The JSON apart from the scoring columns, read only when a record is asked for.
    "CREATE TABLE records (id INTEGER PRIMARY KEY, json TEXT NOT NULL)",
)
#: A new file's page size: a scoring row is ~1 kB, and a WITHOUT ROWID table wants rows under
#: ~1/20 of a page (SQLite's advice); 16 kB pages also measured faster than 4 or 64 kB.
_PAGE_SIZE = 16384

_CANDIDATE_COLUMNS = "id, tx, ty, tz, orientation, start_arm, obstacles_start, obstacles_goal, start_param, radius"
_TASK_COLUMNS = "content_hash, added_at, model_name, model_hash, hand, skill, scene, cell"
_SCORING_COLUMNS = "model_hash, hand, cell, id, tx, ty, tz, orientation, start_arm, obstacles_start, obstacles_goal, start_param, radius"


def _when(x: Any, name: str) -> float:
    """A Unix time from a datetime (naive = local time) or an age (timedelta) before now."""
    if isinstance(x, _dt.timedelta):
        return time.time() - x.total_seconds()
    if isinstance(x, _dt.datetime):
        return x.timestamp()
    raise InvalidArgumentError(f"{name}: expected a datetime or a timedelta (an age), got {type(x).__name__}")


class Memory:
    """A task memory in one SQLite file (created when missing).

    ``Memory(path, cell_size=None, timeout=30.0, target_index=None)``: ``cell_size`` (m) is the pre-filter
    grid's, fixed when the file is created (default :data:`DEFAULT_CELL_SIZE`; another value
    for an existing file is an error); ``timeout`` (s) how long a write waits for another
    process's. Errors: :class:`~multiskill.errors.TaskMemoryError` subclasses naming the file.

    ``add(record) -> id``, ``add_many(records)``, ``get(id)``, ``len(mem)``, ``id in mem``,
    ``remove(ids)``, ``prune(...)``, ``candidates(model_hash, hand, target, radius)``,
    ``export(path)``, ``import_(path)``, ``stats()``; iterating gives the records in id
    order (``items()``: ``(id, record)``; ``entries()``: :class:`StoredTask`). A context
    manager; ``close()``.

    ``target_index``: how :meth:`candidates` finds the tasks near a target. ``False``: by SQL,
    in the file's grid (a query reads every scoring row of the cells the ball touches).
    ``True``: from an index of every task's target held in this process (numpy arrays,
    ~40 bytes a task, read from the file at the first query), which answers with the ids and
    targets alone; the scoring arrays are read when first used (:class:`Candidate`). The index
    follows other processes' writes (``PRAGMA data_version``: tasks added since are read, and
    a removal elsewhere rebuilds it) and this one's. ``None`` (default): SQL until the
    queries have cost about what building the index would, then the index: a process that
    queries once does not pay for it, one that queries many times does (measured in
    ``bench/memory.py``).
    """

    def __init__(
        self,
        path: Union[str, os.PathLike],
        cell_size: Optional[float] = None,
        timeout: float = 30.0,
        target_index: Optional[bool] = None,
    ) -> None:
        self.path = os.fspath(path)
        self._conn: Optional[sqlite3.Connection] = None
        if target_index not in (None, True, False):
            raise InvalidArgumentError(f"target_index: expected True, False or None (automatic), got {target_index!r}"[:200])
        self._target_index = target_index
        self._index: Optional[_TargetIndex] = None
        self._index_stale = False  # this process removed tasks: rebuild
        self._index_grown = False  # this process added tasks: read those above max_id
        self._sql_seconds = 0.0  # time spent in SQL candidate queries (the automatic choice)
        self._index_estimate: Optional[float] = None
        if cell_size is not None:
            if isinstance(cell_size, bool) or not isinstance(cell_size, (int, float)) or not (math.isfinite(cell_size) and cell_size > 0):
                raise InvalidArgumentError(f"cell_size: expected a positive number of metres, got {cell_size!r}")
        if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not (timeout >= 0 and math.isfinite(timeout)):
            raise InvalidArgumentError(f"timeout: expected a number of seconds >= 0, got {timeout!r}")
        self._check_path()
        try:
            conn = sqlite3.connect(self.path, timeout=float(timeout), isolation_level=None)
        except sqlite3.Error as e:
            raise self._translate(e) from None
        self._conn = conn
        self._timeout = float(timeout)
        try:
            self._open(cell_size)
        except BaseException:
            conn.close()
            self._conn = None
            raise

    # --- opening ---

    def _check_path(self) -> None:
        p = Path(self.path)
        if p.is_dir():
            raise MemoryFileError(f"{self.path}: is a directory, not a task memory file", self.path)
        parent = p.parent
        if not parent.is_dir():
            raise MemoryFileError(f"{self.path}: cannot create the task memory: the folder {parent} does not exist", self.path)
        if p.exists():
            try:
                with open(p, "rb") as f:
                    head = f.read(len(_SQLITE_MAGIC))
            except OSError as e:
                raise MemoryFileError(f"{self.path}: cannot read the task memory: {e.strerror or e}", self.path) from None
            if head and head != _SQLITE_MAGIC:
                raise NotAMemoryError(f"{self.path}: not a task memory (not an SQLite file)", self.path)
            if not os.access(p, os.W_OK):
                raise MemoryFileError(f"{self.path}: the task memory is read-only (no write permission)", self.path)
        # The WAL journal lives beside the file (<path>-wal, -shm): the folder must be writable.
        if not os.access(parent, os.W_OK | os.X_OK):
            raise MemoryFileError(
                f"{self.path}: the folder {parent} is not writable (the memory and its WAL journal, "
                f"{p.name}-wal, are written there)",
                self.path,
            )

    def _open(self, cell_size: Optional[float]) -> None:
        with self._sql():
            c = self._conn
            tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if not tables:
                self._create(cell_size)
                tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if "meta" not in tables:
                raise NotAMemoryError(f"{self.path}: an SQLite database but not a task memory (it has no meta table)", self.path)
            meta = dict(c.execute("SELECT key, value FROM meta"))
            if meta.get("format") != FILE_FORMAT:
                raise NotAMemoryError(
                    f"{self.path}: an SQLite database but not a task memory (meta.format is {meta.get('format')!r}, "
                    f"not {FILE_FORMAT!r})",
                    self.path,
                )
            version = c.execute("PRAGMA user_version").fetchone()[0]
            if version != SCHEMA_VERSION:
                why = "written by a newer multiskill: upgrade" if version > SCHEMA_VERSION else "written by an older multiskill"
                raise MemoryVersionError(
                    f"{self.path}: task memory schema version {version}, this multiskill reads version {SCHEMA_VERSION} ({why})",
                    self.path, found=version, expected=SCHEMA_VERSION,
                )
            try:
                self.cell_size = float(meta["cell_size"])
            except (KeyError, ValueError):
                raise CorruptMemoryError(f"{self.path}: the task memory's meta.cell_size is missing or not a number", self.path) from None
            if cell_size is not None and float(cell_size) != self.cell_size:
                raise InvalidArgumentError(
                    f"cell_size: {self.path} was made with cell size {self.cell_size:g} m, not {cell_size:g} "
                    f"(leave cell_size out to open it)"
                )
            mode = self._use_wal()
            if mode.lower() != "wal":
                raise MemoryFileError(f"{self.path}: SQLite cannot use a WAL journal here (journal mode {mode!r})", self.path)
            c.execute("PRAGMA synchronous = FULL")
            # Up to 64 MB of page cache (SQLite's default is 2 MB): a query reads a few hundred
            # rows scattered over the scoring columns (~1 kB a task), which then stay in memory.
            c.execute("PRAGMA cache_size = -65536")

    def _use_wal(self) -> str:
        """Switches the file to the WAL journal (a no-op once it is), returning the mode SQLite
        reports. SQLite answers this pragma "busy" at once, without waiting in its busy
        handler, while another process holds the file (several processes opening a new memory
        at the same moment), so it is retried here until the memory's timeout."""
        deadline = time.monotonic() + self._timeout
        pause = 0.001
        while True:
            try:
                return self._conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            except sqlite3.OperationalError as e:
                busy = (getattr(e, "sqlite_errorcode", 0) & 0xFF) in (sqlite3.SQLITE_BUSY, sqlite3.SQLITE_LOCKED)
                if not busy or time.monotonic() + pause > deadline:
                    raise
                time.sleep(pause)
                pause = min(2 * pause, 0.05)

    def _create(self, cell_size: Optional[float]) -> None:
        c = self._conn
        c.execute(f"PRAGMA page_size = {_PAGE_SIZE}")  # takes effect only on an empty file
        c.execute("BEGIN IMMEDIATE")
        try:
            # Another process may have created it between our look and the lock.
            if not c.execute("SELECT 1 FROM sqlite_master WHERE type = 'table'").fetchone():
                for stmt in _SCHEMA:
                    c.execute(stmt)
                size = DEFAULT_CELL_SIZE if cell_size is None else float(cell_size)
                c.executemany(
                    "INSERT INTO meta (key, value) VALUES (?, ?)",
                    [("format", FILE_FORMAT), ("cell_size", repr(size)), ("created", _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))],
                )
                c.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            c.execute("COMMIT")
        except BaseException:
            c.execute("ROLLBACK")
            raise

    # --- errors ---

    def _translate(self, e: sqlite3.Error) -> TaskMemoryError:
        code = getattr(e, "sqlite_errorcode", None)
        primary = None if code is None else code & 0xFF
        msg = str(e)
        if primary == sqlite3.SQLITE_CORRUPT or "malformed" in msg:
            return CorruptMemoryError(f"{self.path}: the task memory is damaged ({msg})", self.path)
        if primary == sqlite3.SQLITE_NOTADB or "not a database" in msg:
            return NotAMemoryError(f"{self.path}: not a task memory (SQLite: {msg})", self.path)
        if primary == sqlite3.SQLITE_READONLY or "readonly" in msg:
            return MemoryFileError(f"{self.path}: the task memory cannot be written ({msg})", self.path)
        if primary in (sqlite3.SQLITE_CANTOPEN, sqlite3.SQLITE_IOERR, sqlite3.SQLITE_FULL, sqlite3.SQLITE_PERM):
            return MemoryFileError(f"{self.path}: {msg}", self.path)
        if primary in (sqlite3.SQLITE_BUSY, sqlite3.SQLITE_LOCKED):
            return TaskMemoryError(f"{self.path}: another process held the task memory for longer than the timeout ({msg})", self.path)
        return TaskMemoryError(f"{self.path}: {msg}", self.path)

    def _sql(self) -> "_SqlErrors":
        if self._conn is None:
            raise TaskMemoryError(f"{self.path}: the task memory is closed", self.path)
        return _SqlErrors(self)

    def _write(self) -> "_Transaction":
        """``with self._write() as c:`` one ``BEGIN IMMEDIATE`` transaction, committed at the
        end, rolled back on an exception."""
        return _Transaction(self)

    # --- records ---

    def _task_row(self, rec: Dict[str, Any], added_at: float) -> Tuple[str, Tuple[Any, ...]]:
        text = record_json(rec)
        digest = hashlib.sha256(text.encode()).hexdigest()
        t = rec["target"]
        ori = rec["orientation"]
        start_arm = [rec["start_q"][i] for i in rec["arm"]]
        cell = _cell_of(t, self.cell_size)
        row = (digest, added_at, rec["model"]["name"], rec["model"]["hash"], rec["hand"], rec["skill"], rec["scene"], cell)
        scoring = (
            t[0], t[1], t[2],
            None if ori is None else _f64(ori), _f64(start_arm),
            _f64(np.asarray(rec["obstacles_start"], dtype=float).reshape(-1, 10)),
            _f64(np.asarray(rec["obstacles_goal"], dtype=float).reshape(-1, 10)),
            _f64(rec["start_param"]), float(rec["radius"]),
        )
        return text, (row, scoring)

    def _insert(self, c: sqlite3.Connection, text: str, rows: Tuple[Tuple[Any, ...], Tuple[Any, ...]]) -> Tuple[int, bool]:
        """Inserts one task in the open transaction: (id, whether it was new)."""
        row, scoring = rows
        cur = c.execute(f"INSERT OR IGNORE INTO tasks ({_TASK_COLUMNS}) VALUES ({', '.join('?' * len(row))})", row)
        if cur.rowcount == 0:
            return c.execute("SELECT id FROM tasks WHERE content_hash = ?", (row[0],)).fetchone()[0], False
        task_id = cur.lastrowid
        c.execute(f"INSERT INTO scoring ({_SCORING_COLUMNS}) VALUES ({', '.join('?' * 13)})", (row[3], row[4], row[7], task_id, *scoring))
        c.execute("INSERT INTO records (id, json) VALUES (?, ?)", (task_id, text))
        return task_id, True

    def add(self, record: Union[Mapping[str, Any], str, bytes]) -> int:
        """Stores a task record (a dict or its JSON text; checked by :func:`validate_record`)
        in one transaction; returns its id. A record identical to a stored one is not stored
        again: its id is returned."""
        return self._add_rows([self._row_of(record, "", time.time())])[0]

    def add_many(self, records: Iterable[Union[Mapping[str, Any], str, bytes]]) -> List[int]:
        """Stores several records in one transaction (all or none); returns their ids in order.
        A bad record's error names it: ``records[3]: task record: target: ...``."""
        if isinstance(records, (str, bytes, Mapping)):
            raise InvalidArgumentError("records: expected a list of task records (for one, use add)")
        now = time.time()
        return self._add_rows([self._row_of(r, f"records[{i}]: ", now) for i, r in enumerate(records)])

    def _row_of(self, record: Any, where: str, added_at: float) -> Tuple[str, Tuple[Any, ...]]:
        """A record (dict or JSON text) checked and made a row; ``where`` prefixes errors."""
        rec = _parse_record(record, where)
        try:
            return self._task_row(rec, added_at)
        except TaskRecordError as e:  # the target out of this file's grid
            if not where:
                raise
            raise TaskRecordError(f"{where}{e}", field=e.field) from None

    def _add_rows(self, rows: List[Tuple[str, Tuple[Any, ...]]]) -> List[int]:
        ids = []
        with self._write() as c:
            for text, row in rows:
                ids.append(self._insert(c, text, row)[0])
        return ids

    def get(self, task_id: int) -> Dict[str, Any]:
        """The record stored under ``task_id`` (a new dict each call)."""
        return json.loads(self.get_json(task_id))

    def get_json(self, task_id: int) -> str:
        """The record stored under ``task_id`` as its JSON text (what the core reads)."""
        task_id = self._id(task_id)
        with self._sql():
            row = self._conn.execute("SELECT json FROM records WHERE id = ?", (task_id,)).fetchone()
        if row is None:
            raise UnknownTaskError(f"{self.path}: no task {task_id} in the task memory", self.path, task_id)
        return row[0]

    def _id(self, x: Any, name: str = "id") -> int:
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
            raise InvalidArgumentError(f"{name}: expected a task id (an integer), got {type(x).__name__} {x!r}"[:200])
        return int(x)

    def __contains__(self, task_id: Any) -> bool:
        if isinstance(task_id, (bool, np.bool_)) or not isinstance(task_id, (int, np.integer)):
            return False
        with self._sql():
            return self._conn.execute("SELECT 1 FROM tasks WHERE id = ?", (int(task_id),)).fetchone() is not None

    def __len__(self) -> int:
        with self._sql():
            return self._conn.execute("SELECT count(*) FROM tasks").fetchone()[0]

    def remove(self, ids: Union[int, Iterable[int]]) -> int:
        """Removes the tasks with these ids (ids not stored are passed over); returns how many
        were removed."""
        if isinstance(ids, (int, np.integer)) and not isinstance(ids, bool):
            ids = [ids]
        ids = [self._id(i, f"ids[{k}]") for k, i in enumerate(ids)]
        with self._write() as c:
            n = self._delete(c, ids)
        self._index_stale = self._index_stale or n > 0
        return n

    @staticmethod
    def _delete(c: sqlite3.Connection, ids: Sequence[int]) -> int:
        n = 0
        for k in range(0, len(ids), 500):
            chunk = ids[k : k + 500]
            marks = ", ".join("?" * len(chunk))
            # The scoring rows by their whole key (a WITHOUT ROWID table has no index on id).
            keys = c.execute(f"SELECT model_hash, hand, cell, id FROM tasks WHERE id IN ({marks})", chunk).fetchall()
            c.executemany("DELETE FROM scoring WHERE model_hash = ? AND hand = ? AND cell = ? AND id = ?", keys)
            n += c.execute(f"DELETE FROM tasks WHERE id IN ({marks})", chunk).rowcount
            c.execute(f"DELETE FROM records WHERE id IN ({marks})", chunk)
        return n

    # --- queries ---

    def candidates(self, model_hash: str, hand: str, target: Any, radius: float) -> List[Candidate]:
        """The stored tasks of this model (its kinematics hash) and hand whose target lies
        within ``radius`` (m) of ``target`` (body frame): ``|t - t'|² <= radius²``, in id order.
        The index names the grid cells the ball touches; the exact distance decides."""
        if not isinstance(model_hash, str) or not model_hash:
            raise InvalidArgumentError(f"model_hash: expected the model's hash (a hex string), got {model_hash!r}"[:200])
        if hand not in ("left", "right"):
            raise InvalidArgumentError(f"hand: expected 'left' or 'right', got {hand!r}"[:200])
        try:
            tx, ty, tz = (_number(v, f"target[{i}]") for i, v in enumerate(target))
        except (TypeError, ValueError, TaskRecordError) as e:
            raise InvalidArgumentError(f"target: expected 3 finite numbers [x, y, z] ({e})") from None
        if isinstance(radius, bool) or not isinstance(radius, (int, float, np.integer, np.floating)) or not (math.isfinite(radius) and radius >= 0):
            raise InvalidArgumentError(f"radius: expected a distance >= 0 in metres, got {radius!r}")
        r = float(radius)
        c = self.cell_size
        # Rounding of floor(t / c) against k c may put a point a hair outside its cell's box.
        reach = r + 1e-9 * c
        xs, ys, zs = _axis_cells(tx, reach, c), _axis_cells(ty, reach, c), _axis_cells(tz, reach, c)
        where = "model_hash = ? AND hand = ?"
        args: List[Any] = [model_hash, hand]
        cells: Optional[List[int]] = None
        if len(xs) * len(ys) * len(zs) <= _MAX_QUERY_CELLS:
            r2 = reach * reach
            cells = [
                _pack_cell(kx, ky, kz)
                for kx, dx in xs
                for ky, dy in ys
                if dx + dy <= r2
                for kz, dz in zs
                if dx + dy + dz <= r2
            ]
            where += f" AND cell IN ({', '.join('?' * len(cells))})"
            args += cells
        if self._use_index():
            self._index_current()
            group = self._index.groups.get((model_hash, hand))
            if group is None:
                return []
            ids, in_cells, xyz = group.within(cells, np.array([tx, ty, tz]), r * r)
            key = (model_hash, hand)
            batch = _Batch()
            batch.ball = (tx, ty, tz, r * r)
            for task_id, cell, p in zip(ids.tolist(), in_cells.tolist(), xyz.tolist()):
                batch.append(Candidate(task_id, p, None, self, key, cell, batch))
            return list(batch)
        sql = (
            f"SELECT {_CANDIDATE_COLUMNS} FROM scoring WHERE "
            f"{where} AND (tx - ?) * (tx - ?) + (ty - ?) * (ty - ?) + (tz - ?) * (tz - ?) <= ? ORDER BY id"
        )
        args += [tx, tx, ty, ty, tz, tz, r * r]
        t0 = time.perf_counter()
        with self._sql():
            rows = self._conn.execute(sql, args).fetchall()
        self._sql_seconds += time.perf_counter() - t0
        return [Candidate(row[0], row[1:4], row, self) for row in rows]

    def read_scoring(self, candidates: Sequence[Candidate]) -> List[Candidate]:
        """Reads the scoring fields of those of ``candidates`` not read yet, a few statements
        for all (each candidate otherwise reads its query's whole answer when first used);
        returns the candidates still stored, in order (another process may have removed some
        since the query)."""
        todo: Dict[Tuple[str, str], List[Candidate]] = {}
        for c in candidates:
            if c._row is None:
                todo.setdefault(c._group, []).append(c)
        if len(todo) == 1:
            (group,) = todo.values()
            batch = group[0]._batch
            if batch is not None and len(group) == len(batch) and all(c._batch is batch for c in group):
                # A query's whole answer: read as the SQL way reads it (the ball's distance
                # in the cells that hold its tasks), which is faster than naming every id.
                self._read_ball(group)
                todo = {}
        for (model_hash, hand), group in todo.items():
            for k in range(0, len(group), _READ_CHUNK):
                chunk = group[k : k + _READ_CHUNK]
                cells = sorted({c._cell for c in chunk})
                by_id = {c.id: c for c in chunk}
                # "+id": the named cells' rows, which lie together, are scanned rather than
                # each (cell, id) pair sought apart (measured 2x faster). The ids as one JSON
                # parameter where SQLite has json_each (built in since 3.38): the statement's
                # text then depends on the number of cells alone and is prepared once.
                ids = "SELECT value FROM json_each(?)" if _HAS_JSON_EACH else ", ".join("?" * len(by_id))
                sql = (
                    f"SELECT {_CANDIDATE_COLUMNS} FROM scoring WHERE model_hash = ? AND hand = ? "
                    f"AND cell IN ({', '.join('?' * len(cells))}) AND +id IN ({ids})"
                )
                with self._sql():
                    args = [json.dumps(list(by_id))] if _HAS_JSON_EACH else list(by_id)
                    rows = self._conn.execute(sql, [model_hash, hand, *cells, *args]).fetchall()
                for row in rows:
                    by_id[row[0]]._row = row
                for c in chunk:
                    if c._row is None:
                        c._row = False
        return [c for c in candidates if c._row is not False]

    def _read_ball(self, group: List[Candidate]) -> None:
        (model_hash, hand), (tx, ty, tz, r2) = group[0]._group, group[0]._batch.ball
        cells = sorted({c._cell for c in group})
        sql = (
            f"SELECT {_CANDIDATE_COLUMNS} FROM scoring WHERE model_hash = ? AND hand = ? AND cell IN ({', '.join('?' * len(cells))}) "
            "AND (tx - ?) * (tx - ?) + (ty - ?) * (ty - ?) + (tz - ?) * (tz - ?) <= ?"
        )
        with self._sql():
            rows = self._conn.execute(sql, [model_hash, hand, *cells, tx, tx, ty, ty, tz, tz, r2]).fetchall()
        by_id = {c.id: c for c in group}
        for row in rows:
            c = by_id.get(row[0])  # a task another process added since is not in the answer
            if c is not None:
                c._row = row
        for c in group:
            if c._row is None:
                c._row = False

    # --- the in-process target index ---

    def _use_index(self) -> bool:
        if self._index is not None or self._target_index:
            return True
        if self._target_index is False:
            return False
        if self._index_estimate is None:
            with self._sql():
                top = self._conn.execute("SELECT max(id) FROM tasks").fetchone()[0] or 0
            self._index_estimate = top * _INDEX_SECONDS_PER_TASK
        return self._sql_seconds >= self._index_estimate

    def _index_current(self) -> None:
        """Builds the target index, or brings it up to date with the file: the tasks added
        since (ids grow with every commit: writers are serialised) are read; a count that
        then differs means another process removed some, and the index is rebuilt."""
        c = self._conn
        with self._sql():
            # Read before the snapshot: a commit after it makes the next query look again.
            version = c.execute("PRAGMA data_version").fetchone()[0]
            idx = self._index
            if idx is not None and not self._index_stale:
                elsewhere = version != idx.version
                if not (elsewhere or self._index_grown):
                    return
                c.execute("BEGIN")
                try:
                    new = c.execute(
                        "SELECT s.model_hash, s.hand, s.cell, s.id, s.tx, s.ty, s.tz FROM tasks t JOIN scoring s "
                        "ON s.model_hash = t.model_hash AND s.hand = t.hand AND s.cell = t.cell AND s.id = t.id "
                        "WHERE t.id > ? ORDER BY t.id",
                        (idx.max_id,),
                    ).fetchall()
                    # Only another process can have removed tasks this one does not know of.
                    count = c.execute("SELECT count(*) FROM tasks").fetchone()[0] if elsewhere else None
                finally:
                    c.execute("COMMIT")
                idx.add(new)
                idx.version = version
                self._index_grown = False
                if count is None or count == idx.count:
                    return
            c.execute("BEGIN")
            try:
                # In the key's order (the table's own): the index's groups come sorted.
                rows = c.execute("SELECT model_hash, hand, cell, id, tx, ty, tz FROM scoring ORDER BY model_hash, hand, cell, id").fetchall()
            finally:
                c.execute("COMMIT")
            self._index = _TargetIndex(rows, version)
            self._index_stale = self._index_grown = False

    def entries(self, model: Optional[str] = None, hand: Optional[str] = None, scene: Optional[str] = None) -> Iterator[StoredTask]:
        """The stored tasks in id order, optionally those of a model (name or hash), a hand, a
        scene. Read a page at a time: other processes may write meanwhile."""
        where, args = self._scope(model, hand, scene)
        last = 0
        while True:
            with self._sql():
                rows = self._conn.execute(
                    f"SELECT t.id, t.added_at, t.content_hash, r.json FROM tasks t JOIN records r ON r.id = t.id "
                    f"WHERE t.id > ? AND {where} ORDER BY t.id LIMIT {_PAGE}",
                    [last, *args],
                ).fetchall()
            for i, added, digest, text in rows:
                yield StoredTask(i, added, digest, json.loads(text))
            if len(rows) < _PAGE:
                return
            last = rows[-1][0]

    def items(self) -> Iterator[Tuple[int, Dict[str, Any]]]:
        """``(id, record)`` pairs in id order."""
        for e in self.entries():
            yield e.id, e.record

    def __iter__(self) -> Iterator[Dict[str, Any]]:
        for e in self.entries():
            yield e.record

    def ids(self) -> List[int]:
        with self._sql():
            return [r[0] for r in self._conn.execute("SELECT id FROM tasks ORDER BY id")]

    @staticmethod
    def _scope(model: Optional[str], hand: Optional[str], scene: Optional[str]) -> Tuple[str, List[Any]]:
        where, args = ["1"], []
        if model is not None:
            if not isinstance(model, str) or not model:
                raise InvalidArgumentError(f"model: expected a model name or hash, got {model!r}"[:200])
            where.append("(t.model_name = ? OR t.model_hash = ?)")
            args += [model, model]
        if hand is not None:
            if hand not in ("left", "right"):
                raise InvalidArgumentError(f"hand: expected 'left' or 'right', got {hand!r}"[:200])
            where.append("t.hand = ?")
            args.append(hand)
        if scene is not None:
            if not isinstance(scene, str):
                raise InvalidArgumentError(f"scene: expected a scene name, got {scene!r}"[:200])
            where.append("t.scene = ?")
            args.append(scene)
        return " AND ".join(where), args

    # --- upkeep ---

    def prune(
        self,
        *,
        model: Optional[str] = None,
        hand: Optional[str] = None,
        scene: Optional[str] = None,
        older_than: Union[_dt.datetime, _dt.timedelta, None] = None,
        keep_per_cell: Optional[int] = None,
        superseded: bool = False,
        dry_run: bool = False,
    ) -> List[int]:
        """Removes tasks, in one transaction; returns the ids removed (with ``dry_run``, those
        that would be), in order.

        Within the scope ``model`` (name or hash), ``hand``, ``scene`` (all tasks when none is
        given), removes those meeting any of:

        - ``older_than``: added before a datetime, or longer ago than a timedelta;
        - ``keep_per_cell=N``: beyond the newest N of their grid cell (per model and hand): a
          memory grown by repeated learning keeps a bounded density where it has many;
        - ``superseded``: of a model whose newest task has another hash (the model's
          kinematics changed since: its old tasks' postures no longer apply).

        With a scope and no criterion, removes the whole scope; with neither, nothing is
        assumed: it is an error.
        """
        criteria = older_than is not None or keep_per_cell is not None or superseded
        if not criteria and model is None and hand is None and scene is None:
            raise InvalidArgumentError(
                "prune: say what to remove: model, hand, scene, older_than, keep_per_cell or superseded (to empty the memory, use remove(mem.ids()))"
            )
        where, args = self._scope(model, hand, scene)
        selects: List[Tuple[str, List[Any]]] = []
        if older_than is not None:
            selects.append((f"SELECT t.id FROM tasks t WHERE {where} AND t.added_at < ?", [*args, _when(older_than, "older_than")]))
        if keep_per_cell is not None:
            n = self._id(keep_per_cell, "keep_per_cell")
            if n < 0:
                raise InvalidArgumentError(f"keep_per_cell: expected a count >= 0, got {n}")
            selects.append((
                f"SELECT id FROM (SELECT t.id, row_number() OVER (PARTITION BY t.model_hash, t.hand, t.cell "
                f"ORDER BY t.added_at DESC, t.id DESC) AS rank FROM tasks t WHERE {where}) WHERE rank > ?",
                [*args, n],
            ))
        if superseded:
            selects.append((
                f"SELECT t.id FROM tasks t WHERE {where} AND t.model_hash != (SELECT u.model_hash FROM tasks u "
                f"WHERE u.model_name = t.model_name ORDER BY u.added_at DESC, u.id DESC LIMIT 1)",
                args,
            ))
        if not selects:
            selects.append((f"SELECT t.id FROM tasks t WHERE {where}", args))
        sql = " UNION ".join(s for s, _ in selects) + " ORDER BY 1"
        all_args = [a for _, a in selects for a in a]
        with self._write() as c:
            ids = [r[0] for r in c.execute(sql, all_args)]
            if not dry_run:
                self._delete(c, ids)
        self._index_stale = self._index_stale or (bool(ids) and not dry_run)
        return ids

    def export(self, path: Union[str, os.PathLike], model: Optional[str] = None, hand: Optional[str] = None, scene: Optional[str] = None) -> int:
        """Writes the records (optionally of a model, hand, scene) as JSON lines, one canonical
        record a line, in id order; returns how many. Written to a temporary file first, then
        renamed: a reader never sees half a file."""
        out = Path(os.fspath(path))
        if out.exists() and out.resolve() == Path(self.path).resolve():
            raise InvalidArgumentError(f"path: {out} is the memory file itself; export writes JSON lines to another file")
        tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        n = 0
        try:
            with open(tmp, "w", encoding="utf-8") as f:
                for e in self.entries(model, hand, scene):
                    f.write(record_json(e.record) + "\n")
                    n += 1
            os.replace(tmp, out)
        except OSError as e:
            raise MemoryFileError(f"{out}: cannot write the export: {e.strerror or e}", str(out)) from None
        finally:
            if tmp.exists():
                tmp.unlink()
        return n

    def import_(self, path: Union[str, os.PathLike]) -> Dict[str, int]:
        """Adds the records of another memory file or of a JSON-lines export, in one
        transaction; records identical to stored ones are counted once. A memory file's
        tasks keep the time they were first added. Returns ``{"added": n, "duplicates": m}``."""
        src = os.fspath(path)
        p = Path(src)
        if p.is_dir():
            raise MemoryFileError(f"{src}: is a directory, not a task memory or a JSON-lines export", src)
        try:
            with open(p, "rb") as f:
                head = f.read(len(_SQLITE_MAGIC))
        except OSError as e:
            raise MemoryFileError(f"{src}: cannot read: {e.strerror or e}", src) from None
        rows = []
        if head == _SQLITE_MAGIC:
            with Memory(src) as other:
                for e in other.entries():
                    rows.append(self._row_of(e.record, f"{src}: task {e.id}: ", e.added_at))
        else:
            now = time.time()
            with open(p, encoding="utf-8", errors="replace") as f:
                for k, line in enumerate(f, 1):
                    if line.strip():
                        rows.append(self._row_of(line, f"{src}: line {k}: ", now))
        added = 0
        with self._write() as c:
            for text, row in rows:
                added += self._insert(c, text, row)[1]
        return {"added": added, "duplicates": len(rows) - added}

    def stats(self) -> Dict[str, Any]:
        """Counts by model, hand, scene and skill; the file's size (with its WAL journal); the
        first and last times a task was added (ISO 8601, UTC)."""
        with self._sql():
            c = self._conn
            n, first, last = c.execute("SELECT count(*), min(added_at), max(added_at) FROM tasks").fetchone()
            by_model = [
                {"name": a, "hash": b, "tasks": k}
                for a, b, k in c.execute("SELECT model_name, model_hash, count(*) FROM tasks GROUP BY model_name, model_hash ORDER BY model_name, model_hash")
            ]
            by_hand = dict(c.execute("SELECT hand, count(*) FROM tasks GROUP BY hand ORDER BY hand"))
            by_scene = [{"scene": s, "tasks": k} for s, k in c.execute("SELECT scene, count(*) FROM tasks GROUP BY scene ORDER BY scene")]
            by_skill = dict(c.execute("SELECT skill, count(*) FROM tasks GROUP BY skill ORDER BY skill"))
        size = sum(os.path.getsize(f) for f in (self.path, self.path + "-wal") if os.path.exists(f))

        def iso(t: Optional[float]) -> Optional[str]:
            return None if t is None else _dt.datetime.fromtimestamp(t, _dt.timezone.utc).isoformat(timespec="seconds")

        return {
            "path": self.path,
            "schema_version": SCHEMA_VERSION,
            "cell_size": self.cell_size,
            "tasks": n,
            "file_bytes": size,
            "by_model": by_model,
            "by_hand": by_hand,
            "by_scene": by_scene,
            "by_skill": by_skill,
            "first_added": iso(first),
            "last_added": iso(last),
        }

    # --- demonstrated tasks (paper §4.3) ---

    _DEMONSTRATIONS = """CREATE TABLE IF NOT EXISTS demonstrations (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL UNIQUE,
        added_at REAL NOT NULL,
        source TEXT,
        kinds TEXT NOT NULL,
        json TEXT NOT NULL)"""

    def _has_demonstrations(self) -> bool:
        with self._sql():
            return self._conn.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'demonstrations'").fetchone() is not None

    def add_demonstration(self, segments: Any, name: str, replace: bool = False) -> int:
        """Remembers a demonstration's segments under ``name``: a segmentation (anything with
        ``to_json()``), its dict, its JSON text, or a segments file's path. Checked as the
        planner reads it (every field; an error names the bad one). ``replace``: a name in use
        is replaced (else an error). Returns its id."""
        from . import _native

        if not isinstance(name, str) or not name.strip():
            raise InvalidArgumentError(f"name: expected a non-empty string, got {name!r}")
        text, kinds = checked_segments(segments)
        try:
            source = json.loads(text).get("source")
        except ValueError:  # read by the core, not by Python's json (an integer of 5000 digits)
            source = None
        with self._write() as c:
            c.execute(self._DEMONSTRATIONS)
            if c.execute("SELECT 1 FROM demonstrations WHERE name = ?", (name,)).fetchone():
                if not replace:
                    raise InvalidArgumentError(f"name: {self.path} already has a demonstration {name!r} (replace=True replaces it)")
                c.execute("DELETE FROM demonstrations WHERE name = ?", (name,))
            cur = c.execute(
                "INSERT INTO demonstrations (name, added_at, source, kinds, json) VALUES (?, ?, ?, ?, ?)",
                (name, time.time(), source if isinstance(source, str) else None, ",".join(kinds), text),
            )
            return int(cur.lastrowid)

    def demonstration(self, name: str) -> Dict[str, Any]:
        """The segments (a dict, the segments file's content) remembered under ``name``."""
        row = None
        if self._has_demonstrations():
            with self._sql():
                row = self._conn.execute("SELECT json FROM demonstrations WHERE name = ?", (name,)).fetchone()
        if row is None:
            known = ", ".join(d["name"] for d in self.demonstrations()) or "none"
            raise InvalidArgumentError(f"demonstration: {self.path} has no demonstration {name!r} (it has: {known})")
        return json.loads(row[0])

    def demonstrations(self) -> List[Dict[str, Any]]:
        """The remembered demonstrations: id, name, source, segment types, time added (ISO 8601)."""
        if not self._has_demonstrations():
            return []
        with self._sql():
            rows = self._conn.execute("SELECT id, name, source, kinds, added_at FROM demonstrations ORDER BY id").fetchall()
        return [
            {"id": i, "name": n, "source": src, "segments": k.split(","), "added": _dt.datetime.fromtimestamp(t, _dt.timezone.utc).isoformat(timespec="seconds")}
            for i, n, src, k, t in rows
        ]

    def remove_demonstration(self, name: str) -> bool:
        """Forgets the demonstration ``name``; whether there was one."""
        if not self._has_demonstrations():
            return False
        with self._write() as c:
            return c.execute("DELETE FROM demonstrations WHERE name = ?", (name,)).rowcount > 0

    # --- lifetime ---

    def close(self) -> None:
        """Closes the file (again: nothing). Committed tasks are on disk already."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        self._index = None

    def __enter__(self) -> "Memory":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self) -> str:
        state = "closed" if self._conn is None else f"cell {self.cell_size:g} m"
        return f"Memory({self.path!r}, {state})"


class _SqlErrors:
    """Turns SQLite's errors into the memory's, naming the file."""

    def __init__(self, memory: Memory) -> None:
        self.memory = memory

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind, e, tb) -> bool:
        if isinstance(e, sqlite3.Error) and not isinstance(e, sqlite3.ProgrammingError):
            raise self.memory._translate(e) from None
        return False


def segments_text(segments: Any) -> str:
    """A demonstration's segments as the JSON text the planner reads: from a segmentation
    (``to_json()``), a dict, JSON text, or the path of a segments file."""
    if hasattr(segments, "to_json") and callable(segments.to_json):
        out = segments.to_json()
        return out if isinstance(out, str) else json.dumps(out)
    if isinstance(segments, Mapping):
        return json.dumps(segments, allow_nan=False)
    if isinstance(segments, os.PathLike) or (isinstance(segments, str) and not segments.lstrip().startswith("{")):
        p = Path(segments)
        try:
            return p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise FileError(f"{p}: cannot read the segments file: {e}", str(p)) from None
    if isinstance(segments, str):
        return segments
    raise InvalidArgumentError(f"segments: expected a segmentation, a dict, JSON text or a path, got {type(segments).__name__}")


_SEGMENTS_FIELD = re.compile(r"(segments\[\d+\][\w.\[\]]*|format|version|segments): ")
_SERDE_LINE = re.compile(r" at line (\d+) column \d+$")


def checked_segments(segments: Any, argument: str = "segments", named_by: Optional[str] = None) -> Tuple[str, List[str]]:
    """A demonstration's segments as the planner reads them (:func:`segments_text`), checked
    by the core: the text and its segments' types. Given a file's path, an error is a
    FileError or a ParseError naming the file and the field (``segments[2].end``) or the line,
    and ``named_by`` (the field that named the file) after it; given the segments themselves,
    an InvalidArgumentError naming ``argument`` and the field."""
    from . import _native

    try:
        text = segments_text(segments)
    except FileError as e:
        raise FileError(f"{e} (named by {named_by})" if named_by else str(e), e.path) from None
    if not (isinstance(segments, os.PathLike) or (isinstance(segments, str) and not segments.lstrip().startswith("{"))):
        try:
            return text, _native._check_segments(text)
        except InvalidArgumentError as e:
            raise InvalidArgumentError(f"{argument}: {str(e).removeprefix('segments: ')}") from None
    path = str(segments)
    try:
        return text, _native._check_segments(text)
    except InvalidArgumentError as e:
        why = str(e).removeprefix("segments: ")
        named = _SEGMENTS_FIELD.match(why)
        line = _SERDE_LINE.search(why)
        field = named.group(1) if named else f"line {line.group(1)}" if line else "segments"
        by = f" (named by {named_by})" if named_by else ""
        raise ParseError(f"{path}: {why if named else f'{field}: {why}'}{by}", path, field) from None


class _Transaction:
    def __init__(self, memory: Memory) -> None:
        self.memory = memory
        self.errors = memory._sql()

    def __enter__(self) -> sqlite3.Connection:
        c = self.memory._conn
        with self.errors:
            c.execute("BEGIN IMMEDIATE")
        return c

    def __exit__(self, kind, e, tb) -> bool:
        c = self.memory._conn
        with self.errors:
            if e is None:
                try:
                    c.execute("COMMIT")
                except BaseException:
                    if c.in_transaction:
                        c.execute("ROLLBACK")
                    raise
                # This connection's own commits leave PRAGMA data_version as it was: the
                # target index looks for tasks added here at the next query.
                self.memory._index_grown = True
                return False
            if c.in_transaction:
                c.execute("ROLLBACK")
        if isinstance(e, sqlite3.Error) and not isinstance(e, sqlite3.ProgrammingError):
            raise self.memory._translate(e) from None
        return False
