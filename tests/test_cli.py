"""The command line, run as a separate process: output, JSON, exit codes, error messages."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

from conftest import REPO, write

EXAMPLES = sorted((REPO / "examples").glob("*.toml"))


def run(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "multiskill", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )


def assert_clean_error(p: subprocess.CompletedProcess, *fragments: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == ""
    assert p.stderr.startswith("error: "), p.stderr
    assert "Traceback" not in p.stderr
    for f in fragments:
        assert f in p.stderr, (f, p.stderr)


def test_check_valid_scene_text(reach_scene_path):
    p = run("check", reach_scene_path)
    assert p.returncode == 0, p.stderr
    out = p.stdout
    h = ms.Humanoid.builtin("human")
    assert h.name in out and "builtin:human" in out
    assert f"dof {h.dof}, nq {h.nq}" in out
    assert "2 obstacles: table, lamp" in out
    assert "standing at (0.200, -0.100), yaw 30.0 deg" in out
    assert "\n        valid\n" in out
    assert "mode    ssff" in out
    assert "right hand to (1.000, 0.200, 0.900), tolerance 10.0 mm" in out
    q = h.standing_at(0.2, -0.1, math.radians(30))
    c = h.com(q)
    assert f"({c[0]:.4f}, {c[1]:.4f}, {c[2]:.4f}) m" in out
    assert p.stderr == ""


def test_check_json(reach_scene_path):
    p = run("check", reach_scene_path, "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    h = ms.Humanoid.builtin("human")
    q = h.standing_at(0.2, -0.1, math.radians(30))
    assert d["model"] == {
        "name": h.name,
        "source": "builtin:human",
        "dof": h.dof,
        "nq": h.nq,
        "joints": len(h.joint_names),
        "total_mass": h.total_mass,
    }
    assert d["scene"]["obstacles"] == ["table", "lamp"] and d["scene"]["name"] == "reach over a table"
    assert d["start"]["valid"] is True and d["start"]["reason"] is None and d["start"]["kind"] is None
    assert np.allclose(d["start"]["q"], q, atol=1e-12)
    assert np.allclose(d["com"], h.com(q), atol=1e-12)
    assert d["mode"] == "ssff"
    t = d["task"]
    assert t["hand"] == "right" and t["target"] == [1.0, 0.2, 0.9] and t["tolerance"] == 0.01
    hand = h.frame_pose("right_hand", q)[:3, 3]
    assert math.isclose(t["hand_distance"], float(np.linalg.norm(hand - [1.0, 0.2, 0.9])), rel_tol=1e-12)
    assert t["closest_hand"] == "right"


def test_check_invalid_start_exits_1(blocked_scene_path):
    p = run("check", blocked_scene_path)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "INVALID (obstacle_collision)" in p.stdout and '"pillar"' in p.stdout
    assert "task    none" in p.stdout
    p = run("check", blocked_scene_path, "--json")
    assert p.returncode == 1
    d = json.loads(p.stdout)
    assert d["start"]["valid"] is False
    assert d["start"]["kind"] == "obstacle_collision"
    assert d["start"]["details"]["obstacle"] == "pillar"
    assert "pillar" in d["start"]["reason"]
    assert d["task"] is None


def test_check_model_override(reach_scene_path):
    p = run("check", reach_scene_path, "--model", "hoap3", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["model"]["source"] == "builtin:hoap3"
    assert d["model"]["nq"] == ms.Humanoid.builtin("hoap3").nq


def test_missing_file_exits_2(tmp_path):
    p = run("check", tmp_path / "nope.toml")
    assert_clean_error(p, str(tmp_path / "nope.toml"), "cannot read")


def test_parse_error_exits_2_and_names_the_field(tmp_path):
    bad = write(tmp_path, "bad.toml", '[[obstacle]]\nshape = "box"\nposition = [0, 0, 0]\nsize = [1, 0, 1]\n')
    p = run("check", bad, "--json")
    assert_clean_error(p, "obstacle[0].size")
    syntax = write(tmp_path, "syntax.toml", "[humanoid\nmodel = 1\n")
    assert_clean_error(run("check", syntax), str(syntax))


def test_unknown_model_exits_2(tmp_path):
    s = write(tmp_path, "asimo.toml", '[humanoid]\nmodel = "asimo"\n')
    assert_clean_error(run("check", s), "asimo")
    assert_clean_error(run("check", write(tmp_path, "none.toml", "")), "names no humanoid")
    assert_clean_error(run("check", write(tmp_path, "x.toml", ""), "--model", "nobody"), "nobody")


def test_usage_errors_exit_2(reach_scene_path):
    p = run()
    assert p.returncode == 2 and "usage:" in p.stderr
    p = run("check")
    assert p.returncode == 2 and "SCENE.toml" in p.stderr
    p = run("frobnicate")
    assert p.returncode == 2 and "invalid choice" in p.stderr
    p = run("check", reach_scene_path, "--limbs", "romeo")
    assert p.returncode == 2 and "error: --limbs needs --model" in p.stderr


def test_version_and_help():
    p = run("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"multiskill {ms.__version__}"
    p = run("--help")
    assert p.returncode == 0 and "check" in p.stdout and "exit codes" in p.stdout


def test_models_listing():
    p = run("models", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["builtin"] == ["human", "hoap3"]
    assert [r["name"] for r in d["robots"]] == ["g1", "gr2t2", "jvrc1", "romeo", "talos"]
    assert all(isinstance(r["installed"], bool) and r["package"] for r in d["robots"])
    p = run("models")
    assert p.returncode == 0 and "built-in models: human, hoap3" in p.stdout


@pytest.mark.parametrize("scene", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_scenes_start_valid(scene):
    p = run("check", scene, "--json")
    assert p.returncode == 0, (p.stdout, p.stderr)
    d = json.loads(p.stdout)
    assert d["start"]["valid"] is True and d["mode"] == "ssff"
    s = ms.Scene.load(scene)
    assert d["scene"]["obstacles"] == [o.name for o in s.obstacles]


def test_examples_exist():
    assert EXAMPLES, "examples/*.toml: the example scenes are part of the repository"


def test_console_script(reach_scene_path):
    exe = shutil.which("multiskill", path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    if exe is None:
        pytest.skip("the multiskill console script is not installed in this environment")
    p = subprocess.run([exe, "check", str(reach_scene_path), "--json"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["start"]["valid"] is True


@pytest.mark.parametrize(
    "extra, status",
    [(["--set", "max_expansions=1"], "expansion_limit"), (["--time-limit", "0.001"], "timed_out")],
    ids=["expansion_limit", "time_limit"],
)
def test_plan_unsolved_writes_status_and_stats(tmp_path, extra, status):
    """issue 13, item 10.1: `plan --out` of an unsolved plan exited 2 (`times: must be
    strictly increasing`); it writes the status and statistics, no trajectory, and exits 1."""
    out = tmp_path / "plan.json"
    p = run("plan", REPO / "examples" / "table_reach.toml", "--out", out, "--json", *extra)
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert p.stderr == ""
    d = json.loads(out.read_text())
    assert d["status"] == status and "trajectory" not in d and d["skills"] == []
    assert json.loads(p.stdout)["stats"] == d["stats"]
    plan = ms.Plan.load(out)
    assert plan.status == status and plan.stats == d["stats"]
    with pytest.raises(ms.InvalidArgumentError, match="not solved"):
        plan.trajectory()


def test_plan_solved_writes_trajectory(tmp_path):
    out = tmp_path / "plan.json"
    p = run("plan", REPO / "examples" / "table_reach.toml", "--out", out, "--fps", "30")
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert f"wrote    {out}" in p.stdout
    plan = ms.Plan.load(out)
    assert plan.solved
    tr = json.loads(out.read_text())["trajectory"]
    assert tr["fps"] == 30 and len(tr["times"]) == len(tr["q"]) >= 2
    assert plan.trajectory(30.0).Q.shape == (len(tr["times"]), plan.humanoid.nq)
