"""Relocation tasks (paper §4.3.4, Fig. 17) from Python and the command line: the cup carried
upright around the cube, the unconstrained baseline tilting it, and clear errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import multiskill as ms
from multiskill.errors import InvalidArgumentError, ParseError

from conftest import REPO, write

FIG17 = REPO / "examples" / "fig17_cup.toml"
#: The scene with its demonstration replaced by the constraint it comes to, for copies
#: written elsewhere (the segments file is named relative to the scene).
HELD = FIG17.read_text().replace('constraint = { demonstration = "fig17_cup.segments.json" }', 'constraint = "orientation"')


@pytest.fixture(scope="module")
def human():
    return ms.Humanoid.builtin("human")


@pytest.fixture(scope="module")
def fig17():
    return ms.Scene.load(FIG17)


def test_the_shipped_demonstration_is_segmented_from_its_recording(tmp_path):
    # examples/fig17_cup.segments.json is what the segmentation makes of the shipped
    # recording today (examples/demos/make_cup_carry.py writes both).
    demo = ms.Demonstration.load(REPO / "examples" / "demos" / "cup_carry.csv", quaternion="wxyz")
    seg = ms.imitation.segment(demo)
    shipped = json.loads((REPO / "examples" / "fig17_cup.segments.json").read_text())
    assert [s.type for s in seg.segments] == [s["type"] for s in shipped["segments"]]
    assert {s["type"] for s in shipped["segments"][1:-1]} <= {"translation", "translation_line", "translation_plane"}
    assert shipped["segments"][0]["type"] == shipped["segments"][-1]["type"] == "stationary"


def test_the_scene_says_what_it_relocates(fig17):
    r = fig17.relocation
    assert r["hand"] == "right" and r["constraint"] == "demonstration"
    assert r["demonstration"].endswith("examples/fig17_cup.segments.json")
    assert r["object"]["name"] == "cup" and r["object"]["shape"] == "cylinder"
    np.testing.assert_allclose(r["from"][:3, 3], [0.35, -0.35, 1.02])
    np.testing.assert_allclose(r["to"], [0.35, 0.0, 1.02])
    # Its reaching task is the reach to the target, for everything that reads tasks.
    np.testing.assert_allclose(fig17.task.target, r["to"])
    assert ms.Scene.load(REPO / "examples" / "table_reach.toml").relocation is None


def test_the_cup_stays_upright_and_the_free_carry_tilts_it(human, fig17):
    turns, free_turns = [], []
    for seed in range(12):
        p = ms.plan(human, fig17, seed=seed)
        assert p.status == "solved", (seed, p.status)
        assert {s["skill"] for s in p.skills} == {"carry_right"}
        turns.append(p.relocation["max_turn_deg"])
        f = ms.plan(human, fig17, seed=seed, carry="none")
        if f.solved:
            free_turns.append(f.relocation["max_turn_deg"])
    assert max(turns) <= 1.0, turns
    assert len(free_turns) >= 10 and np.median(free_turns) > 10.0, free_turns
    # The palm ends on the target, and the plan starts holding the cup at `from`.
    traj = p.trajectory(fps=60)
    np.testing.assert_allclose(human.fk(traj.Q[-1])["right_hand"][:3, 3], fig17.relocation["to"], atol=0.005)
    np.testing.assert_allclose(human.fk(traj.Q[0])["right_hand"], fig17.relocation["from"], atol=1e-6)


def test_same_seed_same_carry(human, fig17):
    a = ms.plan(human, fig17, seed=4)
    b = ms.plan(human, fig17, seed=4)
    np.testing.assert_array_equal(a.trajectory(fps=30).Q, b.trajectory(fps=30).Q)


def test_a_relocation_plan_file_keeps_its_summary(human, fig17, tmp_path):
    p = ms.plan(human, fig17, seed=1)
    p.save(tmp_path / "p.json")
    q = ms.Plan.load(tmp_path / "p.json")
    assert q.relocation == p.relocation and q.status == "solved"


def test_bad_relocation_calls_are_clear(human, fig17, tmp_path):
    with pytest.raises(InvalidArgumentError, match="carry"):
        ms.plan(human, ms.Scene.load(REPO / "examples" / "table_reach.toml"), carry="none")
    with pytest.raises(InvalidArgumentError, match="carry"):
        ms.plan(human, fig17, carry="sideways")
    with pytest.raises(InvalidArgumentError, match="memory"):
        ms.plan(human, fig17, memory=ms.Memory(tmp_path / "m.db"))
    with pytest.raises(InvalidArgumentError, match="relocation"):
        ms.plan(human, fig17, q=fig17.start(human))
    # A target off the constraint: a status with the reason, not an exception.
    text = FIG17.read_text().replace('constraint = { demonstration = "fig17_cup.segments.json" }', 'constraint = { type = "plane", normal = [0, 0, 1] }')
    text = text.replace("to = { position = [0.35, 0.0, 1.02] }", "to = { position = [0.35, 0.0, 1.10] }")
    p = ms.plan(human, ms.Scene.load(write(tmp_path, "off.toml", text)))
    assert p.status == "target_breaks_constraint" and "plane" in p._data["start_reason"]
    # A hold the arm cannot reach.
    far = HELD.replace("from = { position = [0.35, -0.35, 1.02]", "from = { position = [1.5, -0.35, 1.02]")
    p = ms.plan(human, ms.Scene.load(write(tmp_path, "far.toml", far)))
    assert p.status == "hold_out_of_reach" and p._data["start_reason"]
    # A demonstration file that is missing or not a segments file: a file error naming it
    # (and the scene's field that named it).
    demo = FIG17.read_text().replace("fig17_cup.segments.json", "nope.json")
    with pytest.raises(ms.FileError, match="nope.json: .*task.constraint.demonstration"):
        ms.plan(human, ms.Scene.load(write(tmp_path, "demo.toml", demo)))
    (tmp_path / "bad.json").write_text('{"format": "multiskill.segments", "version": 1, "segments": [{"t0": 0}]}')
    with pytest.raises(ParseError, match="bad.json: line 1: .*task.constraint.demonstration"):
        ms.plan(human, ms.Scene.load(write(tmp_path, "demo2.toml", demo.replace("nope.json", "bad.json"))))
    with pytest.raises(ParseError, match="task.kind"):
        ms.Scene.load(write(tmp_path, "k.toml", HELD.replace('kind = "relocate"', 'kind = "juggle"')))


def test_the_command_line_plans_and_compares(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, "-m", "multiskill", *map(str, args)], capture_output=True, text=True, cwd=REPO, timeout=300)

    p = run("plan", FIG17, "--json", "--out", tmp_path / "p.json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["status"] == "solved" and out["relocation"]["max_turn_deg"] <= 1.0
    p = run("plan", FIG17, "--carry", "none")
    assert p.returncode == 0 and "constraint none" in p.stdout, p.stdout
    p = run("plan", REPO / "examples" / "table_reach.toml", "--carry", "none")
    assert p.returncode == 2 and p.stderr.startswith("error: ") and "carry" in p.stderr


def _segments(kinds_and_poses):
    """A segments file's dict (docs/imitation.md) from (type, start (p, wxyz), end (p, wxyz), geometry)."""
    segs = []
    for i, (kind, a, b, geometry) in enumerate(kinds_and_poses):
        segs.append({
            "t0": float(i), "t1": float(i + 1), "type": kind,
            "start": {"position": list(a[0]), "quaternion_wxyz": list(a[1])},
            "end": {"position": list(b[0]), "quaternion_wxyz": list(b[1])},
            "geometry": geometry,
        })
    return {"format": "multiskill.segments", "version": 1, "source": "synthetic carry", "rate_hz": 60.0, "segments": segs}


def _carry(kind, geometry):
    """A demonstrated carry elsewhere in a room: hold, a translation of `kind`, hold."""
    a, b = ((2.0, 1.0, 0.9), (1, 0, 0, 0)), ((2.0, 1.5, 0.9), (1, 0, 0, 0))
    return _segments([("stationary", a, a, {}), (kind, a, b, geometry), ("stationary", b, b, {})])


# Fig. 17's demonstration: a translation only (no line, no plane: the cup may go around).
CARRY = _carry("translation", {})
# A carry along a straight line (painting a line): the palm must stay on it.
LINE = _carry("translation_line", {"line": {"point": [2, 1, 0.9], "direction": [0, 1, 0]}})


def test_a_demonstrated_task_in_the_memory_guides_a_relocation(human, fig17, tmp_path):
    with ms.Memory(tmp_path / "m.db") as mem:
        assert mem.demonstrations() == []
        i = mem.add_demonstration(CARRY, "cup carry")
        assert [d["name"] for d in mem.demonstrations()] == ["cup carry"] and mem.demonstrations()[0]["id"] == i
        assert mem.demonstrations()[0]["segments"] == ["stationary", "translation", "stationary"]
        with pytest.raises(InvalidArgumentError, match="already has"):
            mem.add_demonstration(CARRY, "cup carry")
        mem.add_demonstration(json.dumps(CARRY), "cup carry", replace=True)
        bad = json.loads(json.dumps(CARRY))
        bad["segments"][1]["type"] = "wiggle"
        with pytest.raises(InvalidArgumentError, match=r"segments\[1\].type"):
            mem.add_demonstration(bad, "bad")
        with pytest.raises(InvalidArgumentError, match="no demonstration 'pour'"):
            mem.demonstration("pour")
        for seed in range(5):
            p = ms.plan(human, fig17, seed=seed, memory=mem, demonstration="cup carry")
            assert p.solved and p.relocation["max_turn_deg"] <= 1.0, (seed, p.status)
            assert p.relocation["constraint"] == "demonstration" and p.relocation["demonstration"].endswith(":cup carry")
        assert mem.remove_demonstration("cup carry") and not mem.remove_demonstration("cup carry")
    # A file's path works as well, without a memory.
    path = tmp_path / "carry.segments.json"
    path.write_text(json.dumps(CARRY))
    assert ms.plan(human, fig17, seed=0, demonstration=path).solved
    with pytest.raises(InvalidArgumentError, match="demonstration"):
        ms.plan(human, ms.Scene.load(REPO / "examples" / "table_reach.toml"), demonstration=path)


def test_a_demonstrated_line_keeps_the_palm_on_its_line(human, tmp_path):
    # Without the cube (the straight line from the hold to the target is free): the mapped
    # line runs from the hold to the target, and every sample's palm stays on it.
    text = HELD
    cut = text.index("[[obstacle]]\nname = \"cube\"")
    scene = ms.Scene.load(write(tmp_path, "line.toml", text[:cut] + text[text.index("[task]"):]))
    a, b = scene.relocation["from"][:3, 3], np.asarray(scene.relocation["to"])
    d = (b - a) / np.linalg.norm(b - a)
    for seed in range(3):
        p = ms.plan(human, scene, seed=seed, demonstration=LINE)
        assert p.solved and p.relocation["max_turn_deg"] <= 1.0, (seed, p.status)
        P = np.array([human.fk(q)["right_hand"][:3, 3] for q in p.trajectory(fps=100).Q])
        off = np.linalg.norm((P - a) - np.outer((P - a) @ d, d), axis=1)
        assert off.max() < 0.005, off.max()
    # With the cube on the line, no carry along it exists: the search ends at its limit.
    p = ms.plan(human, ms.Scene.load(FIG17), seed=0, demonstration=LINE, time_limit=0.5)
    assert not p.solved


def test_memory_demos_on_the_command_line(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, "-m", "multiskill", *map(str, args)], capture_output=True, text=True, cwd=REPO, timeout=300)

    seg = tmp_path / "carry.segments.json"
    seg.write_text(json.dumps(CARRY))
    db = tmp_path / "m.db"
    p = run("memory", "add-demo", db, seg, "--name", "carry")
    assert p.returncode == 0 and "stationary, translation, stationary" in p.stdout, p.stderr
    p = run("memory", "demos", db, "--json")
    assert p.returncode == 0 and json.loads(p.stdout)[0]["name"] == "carry"
    p = run("plan", FIG17, "--memory", db, "--demonstration", "carry", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["relocation"]["constraint"] == "demonstration"
    p = run("plan", REPO / "examples" / "table_reach.toml", "--demonstration", seg)
    assert p.returncode == 2 and "--demonstration" in p.stderr
