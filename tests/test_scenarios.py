"""The paper's scenarios (examples/*.toml) through the planner, and how the planner ends when
it cannot succeed.

- every shipped scene loads, its humanoid's standing start is valid, and it is solved for a
  few fixed seeds; every returned plan passes an independent re-check at fine resolution and
  puts the hand on the target;
- the hard scenes cannot be solved by the reach alone from the start, the reach-only ones can;
- the same seed gives the same plan (skill list and trajectory);
- a target 30 m away ends with a status, not an exception; a world where nothing is valid
  ends at once (infeasible start), one where almost every motion collides by its time limit
  (within 50 ms of it);
- a smaller k1 recruits more mobility skills (the paper's remark on Fig. 10);
- Ctrl-C stops a search that would run for a minute (KeyboardInterrupt within seconds), and
  so does a progress callback that raises.

The planner is called as `multiskill._native._plan` (the public `ms.plan` wraps it).
"""

from __future__ import annotations

import select
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import _native

from conftest import package_installed

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: Scene name → whether the reach alone solves it from the standing pose.
SCENARIOS = {
    "book_shelf": False,
    "table_reach": False,
    "low_target": False,
    "complex_reach": True,
    "hoap3_obstacles": False,
    "hoap3_marker": False,
    "human_obstacles": False,
    "human_marker": False,
    "romeo_table": False,
    "hoap3_box": False,
    "palm_down_reach": False,
    "fig13_a": True,
    "fig13_b": True,
    "fig14": True,
}

#: The relocation scenes (`kind = "relocate"`), planned and checked in tests/test_relocation.py.
RELOCATIONS = {"fig17_cup"}

#: Every scene is planned from seeds 0..5 (no seed picked by hand); at least 5 of the 6 must
#: be solved within the 10 s limit (the planner is deterministic per seed; the one allowed
#: miss is a search that takes longer than the limit on a loaded 2-core machine, as about
#: 4 % of Romeo's do).
SEEDS = range(6)
MIN_SOLVED = 5


def _needs(name: str):
    if name.startswith("romeo") and not package_installed("example-robot-data"):
        return pytest.mark.skip(reason="Romeo needs `pip install example-robot-data`")
    return []


def _load(name: str):
    scene = ms.Scene.load(EXAMPLES / f"{name}.toml")
    return scene, scene.load_humanoid()


def test_every_example_is_listed():
    shipped = {p.stem for p in EXAMPLES.glob("*.toml")}
    assert shipped == set(SCENARIOS) | RELOCATIONS, "a scene in examples/ without a test here, or the reverse"
    for name in RELOCATIONS:
        assert ms.Scene.load(EXAMPLES / f"{name}.toml").relocation is not None, name


@pytest.mark.parametrize("name", [pytest.param(n, marks=_needs(n)) for n in SCENARIOS])
def test_scene_loads_with_a_valid_start(name):
    text = (EXAMPLES / f"{name}.toml").read_text()
    assert text.startswith("#"), "each scene starts with a comment saying what it reproduces"
    scene, h = _load(name)
    assert scene.task is not None
    r = scene.check(h, scene.start(h))
    assert r.valid, r.reason
    assert r.mode == "ssff"


@pytest.mark.parametrize("name", [pytest.param(n, marks=_needs(n)) for n in SCENARIOS])
def test_scene_is_solved_and_rechecked(name):
    scene, h = _load(name)
    results = [_native._plan(h, scene, seed=seed, time_limit=10.0) for seed in SEEDS]
    solved = [r for r in results if r.status == "solved"]
    assert len(solved) >= MIN_SOLVED, [(r.status, r.stats["expansions"]) for r in results]
    for r in solved:
        _check_solved(r, scene, h)


def _check_solved(r, scene, h):
    assert r.recheck(h, scene) is None
    skills = [k["skill"] for k in r.skills]
    assert skills[-1].startswith("reach_")
    # The trajectory starts at the scene's start and ends with the palm on the target.
    _, Q = r.trajectory(30.0)
    np.testing.assert_allclose(Q[0], scene.start(h), atol=1e-9)
    hand = skills[-1].removeprefix("reach_") + "_hand"
    T = h.fk(Q[-1])[hand]
    assert np.linalg.norm(T[:3, 3] - np.asarray(scene.task.target)) <= scene.task.tolerance + 1e-6
    if scene.task.orientation is not None:
        R = np.asarray(scene.task.orientation) @ T[:3, :3].T
        assert np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))) <= r.task["angular_tolerance_deg"] + 1e-6
    # Consecutive skills chain: each starts in the mode the previous one ended in.
    for a, b in zip(r.skills, r.skills[1:]):
        assert a["mode_after"] == b["mode_before"]
        assert b["start_time"] == pytest.approx(a["start_time"] + a["duration"])


@pytest.mark.parametrize("name", [pytest.param(n, marks=_needs(n)) for n in SCENARIOS])
def test_reach_alone_from_the_start(name):
    """The hard scenes need mobility: the reaching search alone cannot start (the target is
    out of range). The reach-only ones are solved by it."""
    scene, h = _load(name)
    reach_alone = SCENARIOS[name]
    r = _native._plan(h, scene, seed=0, time_limit=5.0, settings={"mobility": False})
    if reach_alone:
        assert r.status == "solved", (r.status, r.stats)
        assert all(k["skill"].startswith("reach_") for k in r.skills)
        assert r.recheck(h, scene) is None
    else:
        assert r.status == "target_never_in_range", (r.status, r.stats)


@pytest.mark.parametrize("name,seed", [("table_reach", 3), ("complex_reach", 5), ("hoap3_box", 2)])
def test_same_seed_same_plan(name, seed):
    scene, h = _load(name)
    a = _native._plan(h, scene, seed=seed)
    b = _native._plan(h, scene, seed=seed)
    assert a.status == b.status == "solved"
    assert len(a.skills) == len(b.skills)
    for x, y in zip(a.skills, b.skills):
        assert x.keys() == y.keys()
        for k in x:
            if k == "param":
                assert np.array_equal(np.asarray(x[k]), np.asarray(y[k]))
            else:
                assert x[k] == y[k], k
    ta, qa = a.trajectory(50.0)
    tb, qb = b.trajectory(50.0)
    assert np.array_equal(ta, tb) and np.array_equal(qa, qb)
    for k in ("expansions", "rrt_nodes", "motions_tried", "motions_valid", "collision_checks"):
        assert a.stats[k] == b.stats[k], k


@pytest.mark.parametrize("mobility", [True, False])
def test_far_target_ends_with_a_status(mobility):
    scene, h = _load("table_reach")
    limit = 0.3
    t = time.perf_counter()
    r = _native._plan(h, scene, target=(30.0, 0.0, 1.0), seed=0, time_limit=limit, settings={"mobility": mobility})
    elapsed = time.perf_counter() - t
    assert r.status in {"timed_out", "target_never_in_range", "exhausted"}
    assert r.skills == []
    assert elapsed <= limit + 0.05
    if mobility:
        # Mobility keeps producing states: the search runs until its time limit.
        assert r.status == "timed_out"
        assert elapsed >= limit
    else:
        assert r.status == "target_never_in_range"
    # An unsolved result still has a trajectory: the start, held.
    _, Q = r.trajectory(10.0)
    np.testing.assert_allclose(Q[0], scene.start(h))


ENCLOSED = """\
# The human inside a solid box: nothing is valid.
[humanoid]
model = "human"

[[obstacle]]
name = "block"
shape = "box"
size = [1.0, 1.0, 2.2]
position = [0.0, 0.0, 1.1]

[task]
hand = "right"
target = [0.5, -0.2, 1.0]
"""

#: The human in a closet: walls 4 cm from the body on every side and a ceiling 4 cm above the
#: head; the target is outside, in front of the door. Almost every motion collides.
CLOSET = """\
[humanoid]
model = "human"

[[obstacle]]
name = "front"
shape = "box"
size = [0.02, 1.0, 2.2]
position = [{front}, 0.0, 1.1]

[[obstacle]]
name = "back"
shape = "box"
size = [0.02, 1.0, 2.2]
position = [{back}, 0.0, 1.1]

[[obstacle]]
name = "left"
shape = "box"
size = [1.0, 0.02, 2.2]
position = [0.0, {left}, 1.1]

[[obstacle]]
name = "right"
shape = "box"
size = [1.0, 0.02, 2.2]
position = [0.0, {right}, 1.1]

[[obstacle]]
name = "ceiling"
shape = "box"
size = [1.0, 1.0, 0.02]
position = [0.0, 0.0, {top}]

[task]
hand = "right"
target = [1.5, -0.2, 1.0]
"""


def _closet(h: ms.Humanoid) -> ms.Scene:
    """The closet sized from the humanoid's collision shapes at the start (4 cm gaps)."""
    q = h.standing()
    fk = h.fk(q)
    pts = []
    for s in h.collision_shapes():
        T = fk[s["body_frame"]] if s["body_frame"] in fk else None
        if T is None:
            continue
        c = (T @ np.r_[s["bound_center"], 1.0])[:3]
        pts.append((c, s["bound_radius"]))
    lo = np.min([c - r for c, r in pts], axis=0)
    hi = np.max([c + r for c, r in pts], axis=0)
    gap, half = 0.04, 0.01
    text = CLOSET.format(
        front=hi[0] + gap + half, back=lo[0] - gap - half, left=hi[1] + gap + half, right=lo[1] - gap - half, top=hi[2] + gap + half
    )
    return ms.Scene.parse(text)


def test_nothing_valid_is_an_infeasible_start(human):
    scene = ms.Scene.parse(ENCLOSED)
    t = time.perf_counter()
    r = _native._plan(human, scene, seed=0, time_limit=1.0)
    elapsed = time.perf_counter() - t
    assert r.status == "infeasible_start"
    assert r.start_reason and "block" in r.start_reason
    assert r.skills == []
    assert elapsed < 0.05


@pytest.mark.parametrize("limit", [0.2, 0.5])
def test_every_motion_colliding_ends_by_the_time_limit(human, limit):
    scene = _closet(human)
    assert scene.check(human, scene.start(human)).valid
    t = time.perf_counter()
    r = _native._plan(human, scene, seed=0, time_limit=limit)
    elapsed = time.perf_counter() - t
    assert r.status in {"timed_out", "target_never_in_range", "exhausted"}, r.status
    assert r.skills == []
    assert elapsed <= limit + 0.05, (elapsed, r.stats)
    st = r.stats
    assert st["motions_tried"] > 0
    # Almost nothing the skills produce is valid in the closet.
    assert st["motions_valid"] <= 0.2 * st["motions_tried"], st


# The table scene with a box around the target: the hand can never get there, and the
# search goes on until it is stopped.
CAGED_TARGET = """
[[obstacle]]
name = "cage"
shape = "box"
size = [0.1, 0.1, 0.1]
position = [0.70, -0.15, 0.90]
"""


def _line_within(proc: subprocess.Popen, seconds: float) -> str:
    """The child's next line of output, or "" if none comes within `seconds`."""
    ready, _, _ = select.select([proc.stdout], [], [], seconds)
    return proc.stdout.readline().strip() if ready else ""


def test_ctrl_c_stops_the_search_cleanly():
    # The child reports once the native search is running (its first progress call, 0.5 s
    # in); SIGINT then; the search must stop within its polling interval (5 ms) plus a
    # sample's work, and ms.plan raise KeyboardInterrupt.
    script = f"""
import signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # also when started with SIGINT ignored
import multiskill as ms
scene = ms.Scene.parse(open({str(EXAMPLES / "table_reach.toml")!r}).read() + {CAGED_TARGET!r})
h = scene.load_humanoid()
def progress(elapsed):
    if elapsed < 1.0:
        print("searching", flush=True)
try:
    ms.plan(h, scene, seed=0, time_limit=60.0, progress=progress)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(0)
print("not interrupted", flush=True)
sys.exit(1)
"""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _line_within(proc, 30.0) == "searching", proc.stderr.read() if proc.poll() is not None else "no progress"
        t = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        line = _line_within(proc, 10.0)
        stopped_after = time.perf_counter() - t
        assert line == "interrupted", (line, proc.stderr.read() if proc.poll() is not None else "")
        assert proc.wait(timeout=10) == 0
    finally:
        proc.kill()
    # Generous for a loaded machine; a search that ignored the flag would run to 60 s.
    assert stopped_after < 2.0, stopped_after


def test_a_failing_progress_callback_stops_the_search():
    scene = ms.Scene.parse((EXAMPLES / "table_reach.toml").read_text() + CAGED_TARGET)
    h = scene.load_humanoid()
    calls = []

    def progress(elapsed):
        calls.append(elapsed)
        if len(calls) == 2:
            raise RuntimeError("enough")

    t = time.perf_counter()
    with pytest.raises(RuntimeError, match="enough"):
        ms.plan(h, scene, seed=0, time_limit=60.0, progress=progress)
    wall = time.perf_counter() - t
    # Called every 0.5 s of the search with the time elapsed; the raise stops the search
    # (it would otherwise run to its 60 s limit).
    assert len(calls) == 2 and calls[0] >= 0.5 and calls[1] - calls[0] >= 0.45, calls
    assert wall < calls[1] + 2.0, (wall, calls)


def test_smaller_k1_recruits_more_mobility():
    """Fig. 10: with a large k1 the reaching search from the standing pose gets to run long
    enough to find the complex reach; with a small k1 it is suspended early and states
    reached by mobility skills (closer, where a simpler reach works) compete."""
    scene, h = _load("complex_reach")
    counts = {}
    for k1 in (5, 200):
        mob = []
        # 30 seeds: the means differ by a fifth of a motion, which 10 seeds do not resolve.
        for seed in range(30):
            r = _native._plan(h, scene, seed=seed, time_limit=10.0, settings={"k1": k1})
            assert r.status == "solved", (k1, seed, r.status)
            mob.append(sum(1 for k in r.skills if not k["skill"].startswith("reach_")))
        counts[k1] = mob
    assert statistics.mean(counts[5]) > statistics.mean(counts[200]), counts
    assert sum(1 for m in counts[5] if m > 0) > sum(1 for m in counts[200] if m > 0), counts


def test_book_shelf_seeds_that_once_ended_at_the_root_are_solved():
    """These seeds of book_shelf once ended after one expansion with target_never_in_range:
    all the root's balance samples were out of the legs' reach, and a state whose samples all
    failed was never expanded again. Balance samples are now fitted to the legs and the
    feet, and such a state is expanded again (crates/multiskill/tests/planner.rs tests that
    mechanism with a skill that refuses its first draws)."""
    scene, h = _load("book_shelf")
    for seed in (29, 30, 44, 52, 99):
        r = _native._plan(h, scene, seed=seed, time_limit=10.0)
        assert r.status == "solved", (seed, r.status, r.stats)
        assert r.stats["expansions"] > 1, (seed, r.stats)
