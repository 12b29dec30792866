"""Learning from a task memory (paper §4.1–4.2): ms.plan(memory=, learn=), queries,
similarity, attractor guidance, the CLI. The Rust side (records, attractors, similarity
terms, guided sampling) is tested in crates/multiskill/tests/learning.rs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import multiskill as ms
from multiskill import _native, learning
from multiskill.errors import InvalidArgumentError

REACH = dict(mobility=False)


@pytest.fixture(scope="module")
def human():
    return ms.Humanoid.builtin("human")


@pytest.fixture(scope="module")
def complex_reach():
    return ms.Scene.load("examples/complex_reach.toml")


def test_a_solved_plan_is_learned_as_a_valid_record(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    p = ms.plan(human, complex_reach, seed=0, memory=mem, learn=True, **REACH)
    assert p.solved and p.memory_id is not None and len(mem) == 1
    assert p.guided_by is None  # nothing was remembered before
    r = mem.get(p.memory_id)
    ms.memory.validate_record(r)
    assert r["model"]["name"] == "human" and r["hand"] == "right" and len(r["attractors"]) >= 2
    # The core reads back what the memory stored, exactly.
    assert json.loads(_native._check_record(json.dumps(r))) == r


def test_an_unsolved_plan_is_not_learned(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    p = ms.plan(human, complex_reach, seed=0, memory=mem, learn=True, max_expansions=1, **REACH)
    assert not p.solved and p.memory_id is None and len(mem) == 0


def test_a_remembered_task_guides_the_same_task_with_no_uniform_draw(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    for seed in range(3):
        ms.plan(human, complex_reach, seed=seed, memory=mem, learn=True, **REACH)
    guided = 0
    for seed in range(10, 16):
        p = ms.plan(human, complex_reach, seed=seed, memory=mem, **REACH)
        assert p.solved, seed
        g = p.guided_by
        assert g is not None and g["distance"] == pytest.approx(0.0, abs=1e-9)
        guided += p.stats["landmarks_uniform"] == 0
    assert guided >= 5, f"{guided} of 6 guided plans drew no uniform landmark"


def test_nothing_similar_remembered_plans_from_scratch(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    assert learning.query(mem, human, complex_reach) == []
    a = ms.plan(human, complex_reach, seed=3, memory=mem, **REACH)
    b = ms.plan(human, complex_reach, seed=3, **REACH)
    assert a.guided_by is None
    assert a.skills == b.skills  # the same plan as without a memory


def test_the_paper_similarity_sees_obstacles_and_start_goal_retrieval_does_not(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    ms.plan(human, complex_reach, seed=0, memory=mem, learn=True, **REACH)
    target = np.asarray(complex_reach.task.target)
    # An obstacle added right beside the target: the paper's distance rises, start/goal's not.
    text = open("examples/complex_reach.toml").read() + (
        "\n[[obstacle]]\nname = \"added\"\nshape = \"sphere\"\nradius = 0.03\n"
        f"position = [{target[0]}, {target[1] + 0.09}, {target[2]}]\n"
    )
    scene = ms.Scene.parse(text)
    sim = learning.query(mem, human, scene)
    sg = learning.query(mem, human, scene, retrieval="start_goal")
    assert len(sim) == len(sg) == 1
    assert sim[0].obstacles > 0 and sim[0].distance > sg[0].distance
    assert sg[0].distance == pytest.approx(0.0, abs=1e-9) and sg[0].blocked is None
    assert sim[0].blocked is not None and sim[0].segments >= 1
    assert "distance" in sim[0].why()


def test_records_are_relative_to_the_body(tmp_path, human):
    # The same scene placed elsewhere in the room: the remembered task matches it exactly.
    fam = ms.scenarios.family("window")
    mem = ms.Memory(tmp_path / "t.db")
    ms.plan(human, fam.scene(), seed=0, memory=mem, learn=True, **REACH)
    placed = fam.variations(1, seed=4, kind="placed")[0].scene
    m = learning.query(mem, human, placed)
    assert len(m) == 1 and m[0].distance == pytest.approx(0.0, abs=1e-6)


def test_bad_learning_arguments_are_clear_errors(tmp_path, human, complex_reach):
    with pytest.raises(InvalidArgumentError, match="learn"):
        ms.plan(human, complex_reach, learn=True)
    mem = ms.Memory(tmp_path / "t.db")
    with pytest.raises(InvalidArgumentError, match="retrieval"):
        ms.plan(human, complex_reach, memory=mem, retrieval="nearest")
    with pytest.raises(InvalidArgumentError, match="retrieval"):
        ms.plan(human, complex_reach, retrieval="nearest")  # without a memory too
    with pytest.raises(InvalidArgumentError, match="k"):
        learning.query(mem, human, complex_reach, k=-1)
    with pytest.raises(InvalidArgumentError, match="record"):
        _native._check_record('{"format": "multiskill-task", "version": 9}')


def test_line_tracking_segmentation_from_python():
    corner = np.array([0.5, 0.0, 1.0])
    a = np.linspace([0.1, 0.0, 1.0], corner, 30)
    b = np.linspace(corner, [0.5, 0.4, 1.0], 30)[1:]
    idx = _native._segment_by_lines(np.vstack([a, b]), 0.01)
    assert idx[0] == 0 and idx[-1] == 58 and len(idx) == 3
    with pytest.raises(InvalidArgumentError, match="tolerance"):
        _native._segment_by_lines(np.vstack([a, b]), 0.0)


def test_cli_learn_then_plan_with_the_memory(tmp_path):
    db = str(tmp_path / "t.db")
    run = lambda *a: subprocess.run([sys.executable, "-m", "multiskill", *a], capture_output=True, text=True)  # noqa: E731
    r = run("learn", "examples/complex_reach.toml", "--memory", db, "--seeds", "2", "--set", "mobility=false")
    assert r.returncode == 0, r.stderr
    assert "learned 2 of 2" in r.stdout
    r = run("plan", "examples/complex_reach.toml", "--memory", db, "--seed", "7", "--set", "mobility=false", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["guided_by"] is not None and out["memory_id"] is None
    r = run("plan", "examples/complex_reach.toml", "--learn")
    assert r.returncode == 2 and "--memory" in r.stderr


def test_a_guided_plan_file_says_what_guided_it(tmp_path, human, complex_reach):
    mem = ms.Memory(tmp_path / "t.db")
    ms.plan(human, complex_reach, seed=0, memory=mem, learn=True, **REACH)
    p = ms.plan(human, complex_reach, seed=3, memory=mem, learn=True, **REACH)
    g = p.guided_by
    assert g["id"] == 1 and p.memory_id == 2
    # The remembered path is placed where the hand is: it starts at the palm's start.
    palm = human.frame_pose("right_hand", p.trajectory().Q[0])[:3, 3]
    path = np.asarray(g["path"])
    assert path.shape[1] == 3 and len(g["attractors"]) >= 2
    assert np.linalg.norm(path[0] - palm) < 1e-6
    p.save(tmp_path / "p.json")
    q = ms.Plan.load(tmp_path / "p.json")
    assert q.guided_by["id"] == 1 and q.memory_id == 2


def _placed(scene, x, y, yaw_deg):
    """The whole scene (body, target, obstacles) moved and turned rigidly on the floor."""
    from multiskill.scenarios import _SceneDoc

    d = _SceneDoc.of(scene)
    a = np.radians(yaw_deg)
    M = np.eye(4)
    M[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    M[:2, 3] = [x, y]
    d.transform(M)
    return ms.Scene.parse(d.toml())


@pytest.mark.parametrize("name", ["human_pillar", "human_behind"])
def test_a_remembered_walk_replays_elsewhere_without_a_footstep_search(tmp_path, human, name):
    # A walking scene learned once; the record keeps the walk's footsteps. Planned again with
    # the scene moved and turned elsewhere: the walk is made from those footsteps (no
    # footstep search: hint_memos), the search takes one expansion (from scratch it samples
    # walks, a footstep search each), and the plan is certified and re-checks.
    scene = ms.Scene.load(f"examples/walking/{name}.toml")
    mem = ms.Memory(tmp_path / "t.db")
    first = ms.plan(human, scene, seed=0, memory=mem, learn=True, time_limit=20)
    assert first.solved and "walk" in [s["skill"] for s in first.skills]
    steps = mem.get(first.memory_id)["mobility"]["steps"]
    walk = [s for s in steps if s["skill"] == "walk"]
    assert walk and len(walk[0]["memo"]) % 4 == 0 and len(walk[0]["memo"]) >= 8
    replayed = 0
    placements = [(1.5, -2.0, 40.0), (-2.5, 0.5, -110.0), (0.8, 2.2, 175.0)]
    for i, (x, y, yaw) in enumerate(placements):
        placed = _placed(scene, x, y, yaw)
        p = ms.plan(human, placed, seed=100 + i, memory=mem, time_limit=20)
        assert p.solved and p.recheck() is None, (name, i)
        s = p.stats
        replayed += s["hint_memos"] == 1 and s["hint_motions"] == len(steps) and s["expansions"] == 1
        scratch = ms.plan(human, placed, seed=100 + i, time_limit=20)
        assert scratch.stats["hint_memos"] == 0 and scratch.stats["hint_motions"] == 0
        if scratch.solved:
            assert scratch.stats["motions_tried"] > s["motions_tried"], (name, i)
    assert replayed >= 2, f"{replayed} of {len(placements)} replayed the remembered walk in one expansion"


def test_a_walk_memo_is_checked_when_a_record_is_read(tmp_path):
    from _memory_records import make_record
    from multiskill.errors import TaskRecordError

    r = make_record(0)
    r["mobility"]["steps"] = [{"skill": "walk", "param": [1.0, 2.0, 0.5], "memo": [0.0, 1.0, 2.0, 0.5]}]
    assert ms.memory.validate_record(r)["mobility"]["steps"][0]["memo"] == [0.0, 1.0, 2.0, 0.5]
    r["mobility"]["steps"][0]["memo"] = [0.0, "x"]
    with pytest.raises(TaskRecordError) as e:
        ms.memory.validate_record(r)
    assert e.value.field == "mobility.steps[0].memo[1]"
    r["mobility"]["steps"][0] = {"skill": "walk", "param": [1.0], "memox": [1.0]}
    with pytest.raises(TaskRecordError) as e:
        ms.memory.validate_record(r)
    assert e.value.field == "mobility.steps[0].memox"
