"""The task memory (multiskill.memory, issue 14 item 5): exact round trips, crash safety,
concurrent writers, clear errors, exact candidates, deduplicated merges, the CLI."""

from __future__ import annotations

import copy
import datetime as dt
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import errors
from multiskill.memory import Memory, record_json, validate_record

from _memory_records import ARM, float_bits, make_record
from test_cli import assert_clean_error, run

WRITER = Path(__file__).with_name("_memory_records.py")


def fill(mem: Memory, n: int, **kw) -> list:
    return mem.add_many([make_record(i, **kw) for i in range(n)])


# --- round trips ---------------------------------------------------------------------------


def test_records_round_trip_exactly(tmp_path):
    path = tmp_path / "tasks.db"
    recs = [make_record(i, awkward=True) for i in range(300)]
    with Memory(path) as mem:
        ids = [mem.add(r) for r in recs[:100]] + mem.add_many(recs[100:])
    with Memory(path) as mem:  # reopened: read from the file
        assert len(mem) == 300
        for i, r in zip(ids, recs):
            got = mem.get(i)
            assert float_bits(got) == float_bits(r)  # every float bit for bit, -0.0 included
            assert record_json(got) == record_json(r)
        assert [float_bits(r) for r in mem] == [float_bits(r) for r in recs]
        # The scoring columns hold the same bits as the record.
        for r in recs[:50]:
            (c,) = [c for c in mem.candidates(r["model"]["hash"], r["hand"], r["target"], 0.0) if float_bits(c.record) == float_bits(r)]
            assert c.target.tobytes() == np.array(r["target"]).tobytes()
            assert c.start_arm.tobytes() == np.array([r["start_q"][k] for k in ARM]).tobytes()
            assert c.obstacles_start.shape == (len(r["obstacles_start"]), 10)
            assert c.obstacles_start.tobytes() == np.array(r["obstacles_start"], dtype=float).reshape(-1, 10).tobytes()
            assert c.obstacles_goal.tobytes() == np.array(r["obstacles_goal"], dtype=float).reshape(-1, 10).tobytes()
            if r["orientation"] is None:
                assert np.isnan(c.orientation).all() and c.orientation.shape == (4,)
            else:
                assert c.orientation.tobytes() == np.array(r["orientation"]).tobytes()


def test_add_takes_json_text_and_numpy(tmp_path):
    r = make_record(7)
    with Memory(tmp_path / "m.db") as mem:
        a = mem.add(json.dumps(r))
        assert mem.get(a) == r
        r2 = make_record(8)
        arrays = {**r2, "target": np.array(r2["target"]), "start_q": np.array(r2["start_q"]), "arm": np.array(ARM)}
        b = mem.add(arrays)
        assert mem.get(b) == r2 and all(type(v) is float for v in mem.get(b)["start_q"])


# --- crash safety and concurrency --------------------------------------------------------------


def _writer(path: Path, first: int, count: int, salt: int = 0, go: Path = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(WRITER), str(path), str(first), str(count), str(salt), *([str(go)] if go else [])],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


@pytest.mark.parametrize("kill_after", [1, 13, 40])
def test_sigkill_while_adding_keeps_every_committed_record(tmp_path, kill_after):
    path = tmp_path / "tasks.db"
    p = _writer(path, 0, 100000)
    committed = {}
    try:
        assert p.stdout.readline().startswith("start"), p.stderr.read()
        while len(committed) < kill_after:
            line = p.stdout.readline()
            assert line, p.stderr.read()
            i, task_id = map(int, line.split())
            committed[i] = task_id
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert p.returncode == -signal.SIGKILL
    with Memory(path) as mem:
        assert mem._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        for i, task_id in committed.items():
            assert mem.get(task_id) == make_record(i)
        # At most the records committed after the last line was read, none half-written.
        n = len(mem)
        assert n >= len(committed)
        items = list(mem.items())
        assert len(items) == n  # no task row without its record
        for task_id, rec in items:
            assert validate_record(rec) == rec
        mem.add(make_record(10**6))  # still writable
        assert len(mem) == n + 1


def test_processes_creating_one_memory_at_once_all_open_it(tmp_path):
    # A regression: SQLite answers the WAL pragma "busy" at once, without its busy wait,
    # while another process is switching the new file, so one opener in a few dozen failed.
    openers, rounds = 6, 30
    ps = [
        subprocess.Popen([sys.executable, str(WRITER), "--open-rounds", str(tmp_path), str(rounds), str(k)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for k in range(openers)
    ]
    try:
        for p in ps:
            assert p.stdout.readline() == "ready\n", p.stderr.read()
        for r in range(rounds):
            (tmp_path / f"go-{r}").touch()
            answers = [p.stdout.readline() for p in ps]
            assert answers == [f"{r} ok\n"] * openers, answers
            with Memory(tmp_path / f"{r}.db") as mem:
                assert len(mem) == openers
    finally:
        for p in ps:
            p.kill()
            p.wait()


def test_processes_adding_at_once_lose_nothing(tmp_path):
    path = tmp_path / "shared.db"  # created by the writers themselves, at once
    count, writers = 100, 3
    go = path.with_name("go")
    ps = [_writer(path, k * 1000, count, salt=k, go=go) for k in range(writers)]
    for p in ps:
        assert p.stdout.readline() == "ready\n", p.stderr.read()
    go.touch()
    outs = [p.communicate(timeout=300) for p in ps]
    for p, (out, err) in zip(ps, outs):
        assert p.returncode == 0, err
    spans = []
    expected = {}
    for k, (out, _) in enumerate(outs):
        lines = out.split("\n")
        spans.append((float(lines[0].split()[1]), float(lines[-2].split()[1])))
        for line in lines[1:-2]:
            i, task_id = map(int, line.split())
            expected[task_id] = make_record(i, salt=k)
    # The writers overlapped in time (else the test would prove nothing).
    assert max(s for s, _ in spans) < min(e for _, e in spans), spans
    assert len(expected) == count * writers
    with Memory(path) as mem:
        assert len(mem) == count * writers
        for task_id, rec in expected.items():
            assert mem.get(task_id) == rec


# --- errors naming the file ---------------------------------------------------------------------


def test_schema_version_mismatch_names_the_file(tmp_path):
    path = tmp_path / "tasks.db"
    with Memory(path) as mem:
        fill(mem, 3)
    for v in (2, 0):
        con = sqlite3.connect(path)
        con.execute(f"PRAGMA user_version = {v}")
        con.commit()
        con.close()
        with pytest.raises(errors.MemoryVersionError) as e:
            Memory(path)
        assert str(path) in str(e.value) and f"version {v}" in str(e.value)
        assert e.value.found == v and e.value.expected == 1 and e.value.path == str(path)
        assert isinstance(e.value, ms.TaskMemoryError) and isinstance(e.value, ms.MultiskillError)


@pytest.mark.parametrize("damage", ["truncate", "overwrite"])
def test_corrupt_file_names_the_file(tmp_path, damage):
    path = tmp_path / "tasks.db"
    with Memory(path) as mem:
        fill(mem, 400)
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 3]
    else:  # garbage over every page but the first (the schema)
        rng = np.random.default_rng(0)
        data[4096:] = rng.bytes(len(data) - 4096)
    path.write_bytes(bytes(data))
    with pytest.raises(errors.CorruptMemoryError) as e:
        with Memory(path) as mem:
            len(mem)
            list(mem)
    assert str(path) in str(e.value) and "damaged" in str(e.value)


def test_files_that_are_not_memories(tmp_path):
    text = tmp_path / "notes.db"
    text.write_text("hello, this is not SQLite at all\n" * 10)
    with pytest.raises(errors.NotAMemoryError, match=r"notes\.db: not a task memory \(not an SQLite file\)"):
        Memory(text)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    with pytest.raises(errors.NotAMemoryError, match=r"other\.sqlite: an SQLite database but not a task memory"):
        Memory(other)
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE meta (key TEXT, value TEXT)")
    con.execute("INSERT INTO meta VALUES ('format', 'something-else')")
    con.commit()
    con.close()
    with pytest.raises(errors.NotAMemoryError, match="something-else"):
        Memory(other)
    with pytest.raises(errors.MemoryFileError, match="is a directory") as e:
        Memory(tmp_path)
    assert isinstance(e.value, OSError)
    with pytest.raises(errors.MemoryFileError, match="does not exist"):
        Memory(tmp_path / "no" / "such" / "folder.db")
    # An empty file (touched) becomes a memory.
    empty = tmp_path / "empty.db"
    empty.touch()
    with Memory(empty) as mem:
        assert len(mem) == 0


def _read_only(path: Path, on: bool) -> None:
    """Makes a file or folder read-only, also for root (which writes whatever the modes):
    the immutable attribute then, as root may set it."""
    if os.geteuid() == 0:
        p = subprocess.run(["chattr", "+i" if on else "-i", str(path)], capture_output=True, text=True)
        if p.returncode != 0:
            pytest.skip(f"running as root and chattr cannot make {path} read-only: {p.stderr.strip()}")
    else:
        path.chmod((0o555 if path.is_dir() else 0o444) if on else (0o755 if path.is_dir() else 0o644))


def test_read_only_location_names_the_file(tmp_path):
    ro_file = tmp_path / "tasks.db"
    with Memory(ro_file) as mem:
        fill(mem, 2)
    _read_only(ro_file, True)
    try:
        with pytest.raises(errors.MemoryFileError) as e:
            Memory(ro_file)
    finally:
        _read_only(ro_file, False)
    assert str(e.value).startswith(f"{ro_file}: the task memory is read-only") and isinstance(e.value, OSError)
    ro_dir = tmp_path / "ro"
    ro_dir.mkdir()
    _read_only(ro_dir, True)
    try:
        with pytest.raises(errors.MemoryFileError) as e:
            Memory(ro_dir / "new.db")
    finally:
        _read_only(ro_dir, False)
    assert str(e.value).startswith(f"{ro_dir / 'new.db'}: the folder {ro_dir} is not writable"), str(e.value)


def test_other_misuse(tmp_path):
    path = tmp_path / "tasks.db"
    mem = Memory(path, cell_size=0.05)
    (a,) = fill(mem, 1)
    with pytest.raises(errors.UnknownTaskError, match=r"tasks\.db: no task 999") as e:
        mem.get(999)
    assert isinstance(e.value, KeyError) and e.value.task_id == 999
    with pytest.raises(ms.InvalidArgumentError, match="id: expected a task id"):
        mem.get("1")
    with pytest.raises(ms.InvalidArgumentError, match="cell_size"):
        Memory(path, cell_size=0.1)
    assert Memory(path).cell_size == 0.05
    with pytest.raises(ms.InvalidArgumentError, match="cell_size"):
        Memory(tmp_path / "x.db", cell_size=-1)
    with pytest.raises(ms.InvalidArgumentError, match="radius"):
        mem.candidates("0123456789abcdef", "left", [0, 0, 0], -0.1)
    with pytest.raises(ms.InvalidArgumentError, match="target"):
        mem.candidates("0123456789abcdef", "left", [0, 0], 0.1)
    with pytest.raises(ms.InvalidArgumentError, match="hand"):
        mem.candidates("0123456789abcdef", "both", [0, 0, 0], 0.1)
    with pytest.raises(ms.InvalidArgumentError, match="prune: say what to remove"):
        mem.prune()
    with pytest.raises(ms.InvalidArgumentError, match="the memory file itself"):
        mem.export(path)
    assert len(mem) == 1
    with pytest.raises(errors.TaskRecordError, match="^task record: expected an object"):
        mem.add([1, 2])
    mem.close()
    mem.close()
    with pytest.raises(ms.TaskMemoryError, match="closed"):
        len(mem)


# --- record validation -------------------------------------------------------------------------


def _set(rec, field, value):
    """``rec`` with ``field`` (dotted, with [i]) set to ``value`` (or removed: ``...``)."""
    r = copy.deepcopy(rec)
    keys = [k for part in field.replace("]", "").split(".") for k in part.split("[")]
    obj = r
    for k in keys[:-1]:
        obj = obj[int(k)] if isinstance(obj, list) else obj[k]
    last = int(keys[-1]) if isinstance(obj, list) else keys[-1]
    if value is ...:
        del obj[last]
    else:
        obj[last] = value
    return r


BAD_FIELDS = [
    ("target", ..., "target", "missing"),
    ("target", [1.0, 2.0], "target", "expected 3 numbers"),
    ("target[1]", "a", "target[1]", "expected a number"),
    ("target[2]", float("nan"), "target[2]", "finite"),
    ("target[0]", 1e300, "target", "from the body"),
    ("format", "multiskill-plan", "format", "multiskill-task"),
    ("version", 2, "version", "version 1"),
    ("version", True, "version", "integer"),
    ("model.hash", "ABC-1", "model.hash", "lowercase hexadecimal"),
    ("model.name", "", "model.name", "non-empty"),
    ("model.kind", "x", "model.kind", "unknown field"),
    ("hand", "both", "hand", "'left' or 'right'"),
    ("scene", 3, "scene", "string"),
    ("seed", -1, "seed", ">= 0"),
    ("seed", 1.5, "seed", "integer"),
    ("orientation", [1.0, 0.0, 0.0, 0.5], "orientation", "unit quaternion"),
    ("start_q", [0.0] * 6, "start_q", "at least 7"),
    ("goal_q", [0.0] * 7 + [1.0] * 30, "goal_q", "as start_q"),
    ("start_q[6]", 3.0, "start_q[3:7]", "unit quaternion"),
    ("arm[0]", 3, "arm[0]", ">= 7"),
    ("arm[0]", 41, "arm[0]", "< 41"),
    ("arm[1]", ARM[0], "arm", "repeat"),
    ("arm", [], "arm", "non-empty"),
    ("goal_param", [0.0], "goal_param", "expected 8 numbers"),
    ("obstacles_start", [[0.0] * 9], "obstacles_start[0]", "expected 10 numbers"),
    ("obstacles_goal", [[0, 0, 0, 0.1, -0.1, 0.1, 1, 0, 0, 0]], "obstacles_goal[0][4]", "half extent"),
    ("obstacles_goal", [[0, 0, 0, 0.1, 0.1, 0.1, 1, 1, 0, 0]], "obstacles_goal[0][6:10]", "unit quaternion"),
    ("radius", 0.0, "radius", "positive"),
    ("path", [[0.0, 0.0, 0.0]], "path", "at least 2 points"),
    ("path[1]", [0.0, 0.0], "path[1]", "expected 3 numbers"),
    ("attractors", [[0.0] * 8, [0.0] * 7], "attractors[1]", "expected 8 numbers"),
    ("stats.rrt_nodes", -1, "stats.rrt_nodes", ">= 0"),
    ("stats.time_s", -0.5, "stats.time_s", ">= 0"),
    ("stats.expansions", 3, "stats.expansions", "unknown field"),
    ("stats", ..., "stats", "missing"),
    ("mobility.stance", [0.0, 0.0], "mobility.stance", "expected 3 numbers"),
    ("mobility.skills[0]", 4, "mobility.skills[0]", "string"),
    ("attractor", [], "attractor", "unknown field"),
]


@pytest.mark.parametrize("field,value,named,says", BAD_FIELDS, ids=[f"{b[0]}={b[1]!r}"[:40] for b in BAD_FIELDS])
def test_bad_records_name_the_bad_field(tmp_path, field, value, named, says):
    bad = _set(make_record(5), field, value)
    with Memory(tmp_path / "m.db") as mem:
        with pytest.raises(errors.TaskRecordError) as e:
            mem.add(bad)
    assert e.value.field == named and f"task record: {named}: " in str(e.value) and says in str(e.value), str(e.value)
    assert isinstance(e.value, ms.InvalidArgumentError)
    if says != "from the body":  # the grid's range is the memory's (its cell size)
        with pytest.raises(errors.TaskRecordError) as e2:
            validate_record(bad)
        assert str(e2.value) == str(e.value)
    with Memory(tmp_path / "m.db") as mem:
        # A batch with one bad record adds none, and says which.
        with pytest.raises(errors.TaskRecordError, match=r"records\[2\]: task record: " + named.replace("[", r"\[").replace("]", r"\]")):
            mem.add_many([make_record(1), make_record(2), bad])
        assert len(mem) == 0


def test_validate_record_accepts_every_generated_record():
    for i in range(50):
        r = make_record(i, awkward=True)
        assert validate_record(r) == r


# --- candidates -------------------------------------------------------------------------------


@pytest.mark.parametrize("target_index", [False, True])
@pytest.mark.parametrize("cell_size", [0.1, 0.037, 0.5])
def test_candidates_are_exactly_the_tasks_within_the_radius(tmp_path, cell_size, target_index):
    rng = np.random.default_rng(int(cell_size * 1000))
    hashes = ["aa", "bb"]
    recs = []
    for i in range(600):
        if i % 5 == 0:  # on cell boundaries, where rounding could lose a point
            t = [float(k * cell_size) for k in rng.integers(-8, 8, 3)]
        else:
            t = [float(v) for v in rng.uniform(-0.6, 0.6, 3)]
        recs.append(make_record(i, model_hash=hashes[i % 2], hand="left" if i % 3 else "right", target=t))
    with Memory(tmp_path / "m.db", cell_size=cell_size, target_index=target_index) as mem:
        ids = mem.add_many(recs)
        targets = np.array([r["target"] for r in recs])
        for k in range(300):
            h, hand = hashes[k % 2], ("left", "right")[k % 3 == 0]
            if k % 7 == 0:  # a query at a stored target, distances exactly 0 and exactly r
                centre = targets[rng.integers(len(recs))].tolist()
            elif k % 7 == 1:
                centre = [float(k2 * cell_size) for k2 in rng.integers(-8, 8, 3)]
            else:
                centre = rng.uniform(-0.7, 0.7, 3).tolist()
            radius = float(rng.choice([0.0, cell_size, 2 * cell_size, rng.uniform(0, 0.4), 5.0]))
            got = [c.id for c in mem.candidates(h, hand, centre, radius)]
            want = [
                task_id for task_id, r in zip(ids, recs)
                if r["model"]["hash"] == h and r["hand"] == hand
                and (r["target"][0] - centre[0]) * (r["target"][0] - centre[0])
                + (r["target"][1] - centre[1]) * (r["target"][1] - centre[1])
                + (r["target"][2] - centre[2]) * (r["target"][2] - centre[2]) <= radius * radius
            ]
            assert got == want, (k, centre, radius)
        # After removals (the scoring rows go with their tasks), the same holds.
        gone = set(ids[::3])
        mem.remove(sorted(gone))
        for k in range(60):
            h, hand = hashes[k % 2], ("left", "right")[k % 3 == 0]
            centre, radius = rng.uniform(-0.7, 0.7, 3).tolist(), float(rng.uniform(0, 0.5))
            got = [c.id for c in mem.candidates(h, hand, centre, radius)]
            want = [
                task_id for task_id, r in zip(ids, recs)
                if task_id not in gone and r["model"]["hash"] == h and r["hand"] == hand
                and (r["target"][0] - centre[0]) * (r["target"][0] - centre[0])
                + (r["target"][1] - centre[1]) * (r["target"][1] - centre[1])
                + (r["target"][2] - centre[2]) * (r["target"][2] - centre[2]) <= radius * radius
            ]
            assert got == want, (k, centre, radius)
        assert mem._conn.execute("SELECT count(*) FROM scoring").fetchone()[0] == len(mem)
        # An exactly-at-radius point along an axis is in.
        (a,) = mem.add_many([make_record(9999, model_hash="cc", hand="left", target=[0.3, 0.0, 0.0])])
        assert [c.id for c in mem.candidates("cc", "left", [0.0, 0.0, 0.0], 0.3)] == [a]
        assert mem.candidates("cc", "left", [0.0, 0.0, 0.0], 0.2999) == []
        assert mem.candidates("cc", "right", [0.3, 0.0, 0.0], 1.0) == []
        assert (mem._index is not None) == target_index  # the path asked for was the one taken


def _within(mem_ids, recs, h, hand, centre, radius):
    return [
        i for i, r in zip(mem_ids, recs)
        if r["model"]["hash"] == h and r["hand"] == hand
        and sum((a - b) * (a - b) for a, b in zip(r["target"], centre)) <= radius * radius
    ]


def _answers(mem, queries):
    return [[(c.id, c.target.tobytes(), c.obstacles_goal.tobytes(), c.radius) for c in mem.candidates(*q)] for q in queries]


def test_target_index_follows_writes_here_and_elsewhere(tmp_path):
    """The in-process index answers as SQL does after this connection's and another's adds
    and removals (another connection changes PRAGMA data_version, as another process does)."""
    rng = np.random.default_rng(7)
    path = tmp_path / "m.db"
    recs = [make_record(i, model_hash="ab", hand=("left", "right")[i % 2], target=rng.uniform(-0.3, 0.3, 3).tolist()) for i in range(400)]
    queries = [("ab", ("left", "right")[k % 2], rng.uniform(-0.3, 0.3, 3).tolist(), float(rng.uniform(0.05, 0.3))) for k in range(40)]
    with Memory(path, target_index=True) as mem, Memory(path, target_index=False) as sql, Memory(path, target_index=False) as other:
        mem.add_many(recs[:100])
        assert _answers(mem, queries) == _answers(sql, queries) and mem._index is not None
        built = mem._index
        for step, (who, what) in enumerate([
            (mem, "add"), (other, "add"), (mem, "add"), (other, "remove"), (other, "add"),
            (mem, "remove"), (other, "add"), (mem, "add"), (other, "prune"), (mem, "add"),
        ]):
            if what == "add":
                k = 100 + 30 * step
                who.add_many(recs[k : k + 30]) if step % 2 else [who.add(r) for r in recs[k : k + 30]]
            elif what == "remove":
                who.remove(sorted(rng.choice(who.ids(), 25, replace=False).tolist()))
            else:
                who.prune(hand="left", keep_per_cell=1)
            assert _answers(mem, queries) == _answers(sql, queries), (step, who is mem, what)
        # Adds, here or elsewhere, were read into the same index; only removals rebuilt it.
        assert mem._index is not built
        n = len(mem)
        other.add_many([make_record(1000 + i, model_hash="ab", hand="left", target=rng.uniform(-0.3, 0.3, 3).tolist()) for i in range(20)])
        kept = mem._index
        assert _answers(mem, queries) == _answers(sql, queries) and mem._index is kept and mem._index.count == n + 20


def test_target_index_tail_merges_keep_answers(tmp_path):
    """Many adds after the index is built (its unsorted tail merged several times) and a
    query radius naming more cells than the grid search takes (the whole group scanned)."""
    rng = np.random.default_rng(11)
    recs = [make_record(i, model_hash="cd", hand="left", target=rng.uniform(-0.5, 0.5, 3).tolist()) for i in range(700)]
    with Memory(tmp_path / "m.db", cell_size=0.05, target_index=True) as mem:
        assert mem.candidates("cd", "left", [0, 0, 0], 1.0) == []  # built empty
        ids = []
        for k in range(0, 700, 7):
            ids += mem.add_many(recs[k : k + 7])
            centre, radius = rng.uniform(-0.5, 0.5, 3).tolist(), float(rng.choice([0.1, 0.2, 2.0]))
            assert [c.id for c in mem.candidates("cd", "left", centre, radius)] == _within(ids, recs, "cd", "left", centre, radius)
        g = mem._index.groups[("cd", "left")]
        assert len(g.ids) >= 600 and len(g.tail_ids) <= max(64, len(g.ids) // 16)  # merged, not all tail


def test_automatic_choice_moves_to_the_index_after_enough_queries(tmp_path):
    rng = np.random.default_rng(3)
    recs = [make_record(i, model_hash="ef", hand="right", target=rng.uniform(-0.4, 0.4, 3).tolist()) for i in range(300)]
    with Memory(tmp_path / "m.db") as mem:
        ids = mem.add_many(recs)
        answers = []
        for k in range(2000):
            centre = rng.uniform(-0.4, 0.4, 3).tolist()
            answers.append(([c.id for c in mem.candidates("ef", "right", centre, 0.15)], _within(ids, recs, "ef", "right", centre, 0.15)))
            if mem._index is not None:
                break
        assert mem._index is not None and k > 0  # not at once: the first queries went to SQL
        for _ in range(50):
            centre = rng.uniform(-0.4, 0.4, 3).tolist()
            answers.append(([c.id for c in mem.candidates("ef", "right", centre, 0.15)], _within(ids, recs, "ef", "right", centre, 0.15)))
        assert all(got == want for got, want in answers)


def test_scoring_of_a_task_removed_since_the_query(tmp_path):
    path = tmp_path / "m.db"
    with Memory(path, target_index=True) as mem, Memory(path) as other:
        ids = mem.add_many([make_record(i, model_hash="aa", hand="left", target=[0.01 * i, 0.0, 0.0]) for i in range(10)])
        cands = mem.candidates("aa", "left", [0.0, 0.0, 0.0], 1.0)
        assert [c.id for c in cands] == ids and all(c._row is None for c in cands)  # nothing read yet
        other.remove([ids[3], ids[7]])
        kept = mem.read_scoring(cands[:5])
        assert [c.id for c in kept] == [ids[k] for k in (0, 1, 2, 4)]
        assert all(c._row is None for c in cands[5:])  # only those asked for were read
        with pytest.raises(errors.UnknownTaskError, match=str(path)):
            cands[3].start_arm
        cands[6].obstacles_goal  # reads the rest of its query's answer at once
        assert cands[8]._row and cands[9]._row and cands[7]._row is False
        with pytest.raises(errors.UnknownTaskError):
            cands[7].radius


def test_candidate_record_is_loaded_lazily(tmp_path):
    with Memory(tmp_path / "m.db") as mem:
        (a,) = fill(mem, 1)
        r = mem.get(a)
        (c,) = mem.candidates(r["model"]["hash"], r["hand"], r["target"], 0.01)
        assert c._record is None
        assert c.record == r and c._record is not None and c.record is c.record
        assert c.start_arm.flags.writeable is False  # views of the stored bytes
    with pytest.raises(errors.InvalidArgumentError, match="target_index"):
        Memory(tmp_path / "n.db", target_index="yes")


# --- removal, pruning, merging --------------------------------------------------------------


def test_duplicates_are_stored_once_and_merges_deduplicate(tmp_path):
    a, b = tmp_path / "a.db", tmp_path / "b.db"
    with Memory(a) as ma, Memory(b) as mb:
        ids_a = ma.add_many([make_record(i) for i in range(60)])
        mb.add_many([make_record(i) for i in range(40, 100)])
        assert ma.add(make_record(5)) == ids_a[5] and len(ma) == 60
        twice = ma.add_many([make_record(200), make_record(200)])
        assert twice[0] == twice[1] and twice[0] not in ids_a and len(ma) == 61
        assert ma.remove(twice[0]) == 1
        t_a5 = next(e.added_at for e in ma.entries() if e.id == ids_a[5])
        time.sleep(0.01)
        assert ma.import_(b) == {"added": 40, "duplicates": 20}
        assert len(ma) == 100
        assert ma.import_(b) == {"added": 0, "duplicates": 60}
        assert ma.import_(a) == {"added": 0, "duplicates": 100}  # itself
        assert next(e.added_at for e in ma.entries() if e.id == ids_a[5]) == t_a5
        by_hash = {e.content_hash for e in ma.entries()}
        assert len(by_hash) == 100
        got = sorted(record_json(r) for r in ma)
        assert got == sorted(record_json(make_record(i)) for i in range(100))
        # Through a JSON-lines export.
        out = tmp_path / "a.jsonl"
        assert ma.export(out) == 100
        assert len(out.read_text().splitlines()) == 100
    with Memory(tmp_path / "c.db") as mc:
        assert mc.import_(out) == {"added": 100, "duplicates": 0}
        assert sorted(record_json(r) for r in mc) == got
        # A bad line names the file and the line; nothing of that file is added.
        lines = out.read_text().splitlines()
        bad = json.loads(lines[3])
        bad["hand"] = "middle"
        lines[3] = json.dumps(bad)
        broken = tmp_path / "broken.jsonl"
        broken.write_text("\n".join([json.dumps(make_record(500))] + lines) + "\n")
        with pytest.raises(errors.TaskRecordError, match=r"broken\.jsonl: line 5: task record: hand"):
            mc.import_(broken)
        assert len(mc) == 100


def test_remove_and_prune(tmp_path):
    with Memory(tmp_path / "m.db") as mem:
        # Two tasks in each of 10 cells for model "old" and "new" of the same name.
        recs = []
        for i in range(40):
            cell = i % 10
            recs.append(make_record(i, model_hash="0a" if i < 20 else "0b", hand="right", target=[0.05 + 0.1 * cell, 0.05, 1.05]))
        ids = []
        for r in recs:  # one at a time: increasing added_at
            ids.append(mem.add(r))
        assert mem.remove([ids[0], ids[0], 10**9]) == 1
        assert ids[0] not in mem and ids[1] in mem
        # The newest hash of "human" is 0b: the 0a tasks are superseded.
        assert mem.prune(superseded=True, dry_run=True) == ids[1:20]
        assert len(mem) == 39
        # keep_per_cell=1: per (hash, hand, cell) only the newest stays.
        would = mem.prune(keep_per_cell=1, dry_run=True)
        assert would == sorted(ids[1:10] + ids[20:30])
        assert mem.prune(keep_per_cell=1) == would
        assert len(mem) == 20
        added = {e.id: e.added_at for e in mem.entries()}
        assert added[ids[19]] < added[ids[30]]
        cut = dt.datetime.fromtimestamp((added[ids[19]] + added[ids[30]]) / 2)
        assert mem.prune(older_than=cut) == ids[10:20]
        assert mem.prune(older_than=dt.timedelta(days=1)) == []
        assert mem.prune(model="0b", hand="left") == []
        assert mem.prune(model="human") == ids[30:40]
        assert len(mem) == 0


def test_stats_count_by_model_hand_scene(tmp_path):
    with Memory(tmp_path / "m.db") as mem:
        mem.add_many([make_record(i, scene=None if i < 3 else "shelf") for i in range(10)])
        mem.add_many([make_record(i, model="hoap3", model_hash="ff") for i in range(4)])
        s = mem.stats()
    assert s["tasks"] == 14 and s["cell_size"] == 0.1 and s["schema_version"] == 1
    assert s["by_model"] == [{"name": "hoap3", "hash": "ff", "tasks": 4}, {"name": "human", "hash": "0123456789abcdef", "tasks": 10}]
    assert s["by_hand"] == {"left": 7, "right": 7}
    assert s["by_scene"] == [{"scene": None, "tasks": 3}, {"scene": "shelf", "tasks": 7}, {"scene": "table_reach", "tasks": 4}]
    assert s["file_bytes"] > 0 and s["first_added"] <= s["last_added"]


# --- the CLI ---------------------------------------------------------------------------------


def test_cli_memory_subcommands(tmp_path):
    path = tmp_path / "tasks.db"
    with Memory(path) as mem:
        ids = fill(mem, 12)
    p = run("memory", "stats", path, "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["tasks"] == 12
    p = run("memory", "stats", "--memory", path)
    assert p.returncode == 0 and "tasks    12" in p.stdout, p.stdout
    p = run("memory", "list", path, "--hand", "right", "--json")
    assert p.returncode == 0 and [r["id"] for r in json.loads(p.stdout)] == ids[1::2]
    p = run("memory", "list", path, "--limit", "3")
    assert p.returncode == 0 and len(p.stdout.splitlines()) == 4
    p = run("memory", "show", path, str(ids[4]))
    assert p.returncode == 0 and json.loads(p.stdout) == {"id": ids[4], "record": make_record(4)}
    p = run("memory", "show", str(ids[4]), "--memory", path)
    assert p.returncode == 0 and json.loads(p.stdout)["id"] == ids[4]
    out = tmp_path / "out.jsonl"
    p = run("memory", "export", path, out)
    assert p.returncode == 0 and len(out.read_text().splitlines()) == 12
    p = run("memory", "export", path, "-", "--hand", "left")
    assert p.returncode == 0 and [json.loads(x) for x in p.stdout.splitlines()] == [make_record(i) for i in range(0, 12, 2)]
    other = tmp_path / "other.db"
    with Memory(other) as mem:
        fill(mem, 15)
    merged = tmp_path / "merged.db"  # merge creates its memory
    p = run("memory", "merge", merged, path, other, "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert [(m["added"], m["duplicates"]) for m in d["merged"]] == [(12, 0), (3, 12)] and d["tasks"] == 15
    p = run("memory", "prune", merged, "--keep-per-cell", "0", "--dry-run")
    assert p.returncode == 0 and p.stdout.startswith("would remove 15 tasks") and len(Memory(merged)) == 15
    p = run("memory", "prune", merged, "--hand", "left", "--json")
    assert p.returncode == 0 and len(json.loads(p.stdout)["removed"]) == 8 and len(Memory(merged)) == 7
    p = run("memory", "prune", merged, "--older-than", "1d")
    assert p.returncode == 0 and p.stdout.startswith("removed 0 tasks")


def test_cli_memory_bad_input(tmp_path):
    path = tmp_path / "tasks.db"
    with Memory(path) as mem:
        fill(mem, 2)
    notdb = tmp_path / "notes.txt"
    notdb.write_text("not a database\n")
    assert_clean_error(run("memory", "stats", tmp_path / "missing.db"), "missing.db: no such task memory file")
    assert not (tmp_path / "missing.db").exists()
    assert_clean_error(run("memory", "list", notdb), "notes.txt: not a task memory")
    assert_clean_error(run("memory", "show", path, "999"), "no task 999")
    assert_clean_error(run("memory", "show", path, "abc"), "not an integer")
    assert_clean_error(run("memory", "show", path), "expected one task id")
    assert_clean_error(run("memory", "prune", path), "say what to remove")
    assert_clean_error(run("memory", "prune", path, "--older-than", "soon"), "--older-than 'soon'")
    assert_clean_error(run("memory", "merge", path, tmp_path / "nothere.db"), "nothere.db: no such file")
    assert_clean_error(run("memory", "stats", path, "--memory", path), "given twice")
    con = sqlite3.connect(path)
    con.execute("PRAGMA user_version = 7")
    con.commit()
    con.close()
    assert_clean_error(run("memory", "stats", path), "schema version 7")
    for p in (run("memory", "stats", path), run("memory", "show", path, "1")):
        assert len(p.stderr.strip().splitlines()) <= 2  # usage line at most, then the one-line error
