"""The planner's narrow waist from Python: settings declared once (keywords and settings=
agree, a plan's settings plan it again, --set and the docs read the declaration), user
constraints as callables, oriented tasks, and the task resolved by the core."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import _native
from multiskill.cli import main as cli
from multiskill.errors import InvalidArgumentError

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="module")
def human():
    return ms.Humanoid.builtin("human")


@pytest.fixture(scope="module")
def table():
    return ms.Scene.load(EXAMPLES / "table_reach.toml")


def signature(p):
    return [(s["skill"], [float(np.float64(v)).hex() for v in s["param"]]) for s in p.skills], p.stats["expansions"], p.stats["rrt_nodes"]


def test_settings_as_keywords_and_as_a_dict_agree(human, table):
    for seed in range(3):
        a = ms.plan(human, table, seed=seed, k1=30, w_g=6.0)
        b = ms.plan(human, table, seed=seed, settings={"k1": 30, "w_g": 6.0})
        c = ms.plan(human, table, seed=seed, settings={"k1": 30}, w_g=6.0)
        assert signature(a) == signature(b) == signature(c)
        assert a.settings["k1"] == 30 and a.settings["w_g"] == 6.0
    with pytest.raises(InvalidArgumentError, match="k1: given twice"):
        ms.plan(human, table, settings={"k1": 30}, k1=40)
    with pytest.raises(InvalidArgumentError, match="seed"):
        ms.plan(human, table, settings={"seed": 3})


def test_a_plans_settings_plan_it_again(human, table):
    for seed in range(4):
        p = ms.plan(human, table, seed=seed, concurrent=0.5, k2=5)
        again = ms.plan(human, table, **p.settings)
        assert signature(again) == signature(p), f"seed {seed}"
        assert again.settings == p.settings
        # Every declared setting is in a plan's settings, and nothing else.
        assert set(p.settings) == {d["name"] for d in ms.planning.settings_schema()}


def test_bad_settings_name_the_setting(human, table):
    for kw, word in [({"k1": -1}, "k1"), ({"k1": 1.5}, "k1"), ({"rrt_step": 0}, "rrt_step"), ({"connect_bias": 2}, "connect_bias"),
                     ({"shortcut": 3}, "shortcut"), ({"concurrent": 1.0}, "concurrent"), ({"nope": 1}, "unknown planner setting"),
                     ({"k2": "4"}, "k2")]:
        with pytest.raises(InvalidArgumentError, match=word):
            ms.plan(human, table, **kw)
    with pytest.raises(InvalidArgumentError, match="time_limit"):
        ms.plan(human, table, time_limit=-1)


def test_the_cli_and_the_docs_read_the_declaration(capsys):
    assert cli(["settings", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in listed] == [d["name"] for d in _native.planner_settings()]
    doc = (ROOT / "docs" / "planner-settings.md").read_text()
    table = re.search(r"<!-- settings:begin -->\n(.*)\n<!-- settings:end -->", doc, re.S).group(1)
    assert table == ms.planning.settings_markdown(), "docs/planner-settings.md is out of date: regenerate it with `multiskill settings --markdown`"
    # --set goes through the same declaration: a bad value is a usage error naming it.
    assert cli(["plan", str(EXAMPLES / "table_reach.toml"), "--set", "k1=-3"]) == 2
    assert "k1" in capsys.readouterr().err
    assert cli(["plan", str(EXAMPLES / "table_reach.toml"), "--set", "concurrent=none", "--set", "shortcut=false", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["concurrent"] is None and out["settings"]["shortcut"] is False


def test_a_python_constraint_holds_at_every_sample(human, table):
    frame_z = lambda q: np.asarray(human.frame_pose("right_hand", q))[2, 3]
    ceiling = float(table.task.target[2]) + 0.02
    calls = []

    def below_the_ceiling(q):
        calls.append(1)
        return True if frame_z(q) <= ceiling else f"palm at {frame_z(q):.3f} m"

    solved, higher_without = 0, 0
    for seed in range(6):
        p = ms.plan(human, table, seed=seed, constraints=[below_the_ceiling])
        if p.solved:
            solved += 1
            tr = p.trajectory(fps=200)
            assert max(frame_z(q) for q in tr.Q) <= ceiling + 1e-9, f"seed {seed}"
        free = ms.plan(human, table, seed=seed)
        higher_without += any(frame_z(q) > ceiling for q in free.trajectory(fps=200).Q)
    assert calls and solved >= 5, f"{solved}/6"
    assert higher_without > 0, "no unconstrained plan went above the ceiling: the test shows nothing"
    # A constraint the start breaks: the reason is the constraint's own words.
    p = ms.plan(human, table, constraints=[lambda q: "never"])
    assert p.status == "infeasible_start" and "never" in p._data["start_reason"]


def test_a_constraint_that_raises_stops_the_plan_and_raises(human, table):
    class Boom(Exception):
        pass

    def boom(q):
        raise Boom("from the constraint")

    with pytest.raises(Boom):
        ms.plan(human, table, constraints=[boom])
    with pytest.raises(InvalidArgumentError, match="constraints"):
        ms.plan(human, table, constraints=[3])


def test_an_oriented_task_ends_turned(human):
    scene = ms.Scene.load(EXAMPLES / "palm_down_reach.toml")
    R = np.asarray(scene.task.orientation, dtype=float)
    ok = 0
    for seed in range(5):
        p = ms.plan(human, scene, seed=seed)
        assert p.task["angular_tolerance_deg"] == pytest.approx(1.0)
        if not p.solved:
            continue
        ok += 1
        T = np.asarray(human.frame_pose("right_hand", p.trajectory().Q[-1]))
        angle = np.degrees(np.arccos(np.clip((np.trace(R.T @ T[:3, :3]) - 1) / 2, -1, 1)))
        assert angle <= 1.0, f"seed {seed}: {angle:.2f}°"
        assert np.linalg.norm(T[:3, 3] - scene.task.target) <= scene.task.tolerance
    assert ok >= 4
    # The same orientation as a task dict (a matrix) on the plain table scene: the same plans.
    table = ms.Scene.load(EXAMPLES / "table_reach.toml")
    a = ms.plan(human, table, seed=0, task={"orientation": R})
    assert signature(a) == signature(ms.plan(human, scene, seed=0))
    with pytest.raises(InvalidArgumentError, match="orientation"):
        ms.plan(human, table, task={"orientation": np.eye(3) * 2})
    with pytest.raises(InvalidArgumentError, match="orientation"):
        ms.plan(human, table, task={"orientation": np.eye(3), "orientation_rpy_deg": [0, 0, 0]})


def test_an_arm_that_cannot_turn_the_hand_says_so():
    h = ms.Humanoid.builtin("hoap3")
    scene = ms.Scene.load(EXAMPLES / "hoap3_marker.toml")
    p = ms.plan(h, scene, task={"orientation_rpy_deg": [60, 0, 0]}, max_expansions=300)
    assert p.status == "orientation_out_of_reach"
    assert "orientation_out_of_reach" in _native.STATUS_CODES


def test_the_task_is_resolved_by_the_core(human, table):
    # A target alone keeps the scene's hand and takes the default tolerances.
    p = ms.plan(human, table, task={"target": [0.6, -0.2, 1.0]}, max_expansions=5)
    assert p.task["hand"] == table.task.hand
    assert p.task["tolerance"] == _native.DEFAULT_TOLERANCE
    assert p.task["orientation"] is None
    # The scene's task with a part replaced.
    p = ms.plan(human, table, task={"tolerance": 0.01}, max_expansions=5)
    assert p.task["target"] == pytest.approx(list(table.task.target)) and p.task["tolerance"] == 0.01
    with pytest.raises(InvalidArgumentError, match="tolerance"):
        ms.plan(human, table, task={"tolerance": -1})
    with pytest.raises(InvalidArgumentError, match="target"):
        ms.plan(human, ms.Scene.parse('name = "empty"'), task={"hand": "left"})


def test_the_skill_base_and_the_planner_are_chosen(human, table):
    S = ms.skills
    for seed in range(3):
        default = ms.plan(human, table, seed=seed)
        chosen = ms.plan(human, table, seed=seed, skills=[S.Reach("right"), S.Balance(), S.Step()], planner="multi_skill")
        assert signature(chosen) == signature(default)
    # The table target is beyond the arm from the start: without mobility skills it never comes in range.
    assert ms.plan(human, table, skills=[S.Reach("right")]).status == "target_never_in_range"
    # A right-hand task: a left reach does not serve it.
    assert ms.plan(human, table, skills=[S.Reach("left"), S.Balance(), S.Step()], max_expansions=300).status != "solved"
    with pytest.raises(InvalidArgumentError, match="planner"):
        ms.plan(human, table, planner="nope")
    with pytest.raises(InvalidArgumentError, match="skills"):
        ms.plan(human, table, skills=[])
    assert _native.PLANNERS[0] == "multi_skill"


def test_skills_are_classes_that_take_their_settings(human, table):
    S = ms.skills
    b = S.Balance(max_repeat=1)
    assert isinstance(b, S.Balance) and isinstance(b, ms.skills.Skill)
    assert b.settings["max_repeat"] == 1 and b.name == "balance"
    assert S.Balance().settings["max_repeat"] == 2
    r = S.Reach("left", hand_speed=0.5)
    assert r.name == "reach_left" and r.settings["hand_speed"] == 0.5
    assert set(S.Step().settings) >= {"forward", "backward", "max_width", "gap", "lift", "foot_speed"}
    # A setting changes the plans: balance at most once in a row.
    for seed in range(5):
        p = ms.plan(human, table, seed=seed, skills=[S.Reach("right"), S.Balance(max_repeat=1), S.Step()], merge_mobility=False)
        names = [s["skill"] for s in p.skills]
        assert all(not (a == b == "balance") for a, b in zip(names, names[1:])), names
    # Slower hands: longer reaches.
    slow = ms.plan(human, table, seed=0, skills=[S.Reach("right", hand_speed=0.5 * S.Reach().settings["hand_speed"]), S.Balance(), S.Step()])
    fast = ms.plan(human, table, seed=0)
    assert slow.skills[-1]["duration"] > fast.skills[-1]["duration"]
    for bad, word in [(lambda: S.Balance(nope=1), "nope"), (lambda: S.Balance(max_repeat=1.5), "max_repeat"),
                      (lambda: S.Reach(hand_speed=float("nan")), "hand_speed"), (lambda: S.Reach("middle"), "hand")]:
        with pytest.raises(InvalidArgumentError, match=word):
            bad()
