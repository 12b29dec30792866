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


@pytest.fixture(scope="module")
def human():
    return ms.Humanoid.builtin("human")


@pytest.fixture(scope="module")
def fig17():
    return ms.Scene.load(FIG17)


def test_the_scene_says_what_it_relocates(fig17):
    r = fig17.relocation
    assert r["hand"] == "right" and r["constraint"] == "orientation"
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
    text = FIG17.read_text().replace('constraint = "orientation"', 'constraint = { type = "plane", normal = [0, 0, 1] }')
    text = text.replace("to = { position = [0.35, 0.0, 1.02] }", "to = { position = [0.35, 0.0, 1.10] }")
    p = ms.plan(human, ms.Scene.load(write(tmp_path, "off.toml", text)))
    assert p.status == "target_breaks_constraint" and "plane" in p._data["start_reason"]
    # A hold the arm cannot reach.
    far = FIG17.read_text().replace("from = { position = [0.35, -0.35, 1.02]", "from = { position = [1.5, -0.35, 1.02]")
    p = ms.plan(human, ms.Scene.load(write(tmp_path, "far.toml", far)))
    assert p.status == "hold_out_of_reach" and p._data["start_reason"]
    # A demonstration file that is missing or not a segments file.
    demo = FIG17.read_text().replace('constraint = "orientation"', 'constraint = { demonstration = "nope.json" }')
    with pytest.raises(InvalidArgumentError, match="task.constraint.demonstration"):
        ms.plan(human, ms.Scene.load(write(tmp_path, "demo.toml", demo)))
    (tmp_path / "bad.json").write_text('{"format": "multiskill.segments", "version": 1, "segments": [{"t0": 0}]}')
    with pytest.raises(InvalidArgumentError, match="bad.json"):
        ms.plan(human, ms.Scene.load(write(tmp_path, "demo2.toml", demo.replace("nope.json", "bad.json"))))
    with pytest.raises(ParseError, match="task.kind"):
        ms.Scene.load(write(tmp_path, "k.toml", FIG17.read_text().replace('kind = "relocate"', 'kind = "juggle"')))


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
