"""Plans a person would accept (issue 16, docs/walking.md), on counts over many seeds: every
shipped human reaching scene (the walking scenes: tests/test_walking.py) planned from seeds 0
to N-1 with the default skill base.

- The plan ends with the weight on both feet (``ss..``): the reach starts in double support
  and its goal posture keeps it.
- The trunk leans at most 15 deg while stepping: a step starts only upright, and holds the
  trunk.
- No swing foot slides within 5 mm of the floor: the step's foot rises before it moves.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import multiskill as ms

REPO = Path(__file__).resolve().parent.parent
SEEDS = 10


def human_reaching_scenes():
    out = []
    for p in sorted((REPO / "examples").glob("*.toml")):
        scene = ms.Scene.load(p)
        if scene.load_humanoid().name == "human":
            out.append(p)
    return out


SCENES = human_reaching_scenes()


def test_there_are_human_reaching_scenes():
    # The scenes the figures were measured on (a scene renamed must not silently drop out).
    names = {p.stem for p in SCENES}
    assert {"table_reach", "low_target", "book_shelf", "human_obstacles", "human_marker", "palm_down_reach"} <= names


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_reaching_plans_end_on_both_feet_upright_and_without_sliding(path):
    scene = ms.Scene.load(path)
    h = scene.load_humanoid()
    solved = both_feet = upright = no_slide = stepped = 0
    for seed in range(SEEDS):
        plan = ms.plan(h, scene, seed=seed, time_limit=10)
        if not plan.solved:
            continue
        solved += 1
        q = plan.quality()
        both_feet += q["ends_in_double_support"]
        upright += q["max_lean_stepping_deg"] <= 15.0
        no_slide += q["max_swing_slide_mm"] <= 1.0
        stepped += bool(q["steps"])
    assert solved >= SEEDS - 1, f"{path.stem}: {solved} of {SEEDS} solved"
    # >= 95 % in the words: here at most one plan of ten may end on one foot.
    assert both_feet >= solved - 1, f"{path.stem}: {both_feet} of {solved} plans end in ss"
    # By construction (a step starts upright and holds the trunk; its foot rises before it
    # moves): every plan.
    assert upright == solved, f"{path.stem}: {solved - upright} plans lean over 15 deg while stepping"
    assert no_slide == solved, f"{path.stem}: {solved - no_slide} plans slide a foot"


def test_the_scenes_that_step_are_counted():
    # The statements above are not empty: some of these scenes are solved by stepping.
    stepped = 0
    for name in ("human_obstacles", "human_marker"):
        scene = ms.Scene.load(REPO / "examples" / f"{name}.toml")
        h = scene.load_humanoid()
        for seed in range(4):
            plan = ms.plan(h, scene, seed=seed, time_limit=10)
            stepped += plan.solved and any(s["skill"].startswith("step") for s in plan.skills)
    assert stepped >= 6


def test_a_bent_trunk_does_not_step():
    # The step skill's applicability: a free foot and the trunk within max_lean of upright.
    h = ms.Humanoid.builtin("human")
    scene = ms.Scene.empty()
    q = h.standing()
    step = ms.skills.Step()
    assert step.settings["max_lean"] == pytest.approx(math.radians(15))
    assert step.applicable(h, scene, q, mode="fsff")
    assert not step.applicable(h, scene, q, mode="ssff")
    bent = q.copy()
    for deg, ok in ((10.0, True), (20.0, False)):
        # The root pitched forward about its y axis (quaternion x, y, z, w after the position).
        a = math.radians(deg) / 2
        bent[3:7] = [0.0, math.sin(a), 0.0, math.cos(a)]
        assert step.applicable(h, scene, bent, mode="fsff") == ok, deg
    assert ms.skills.Step(max_lean=0.5).applicable(h, scene, bent, mode="fsff")


def test_a_reach_needs_the_weight_on_both_feet():
    h = ms.Humanoid.builtin("human")
    scene = ms.Scene.empty()
    q = h.standing()
    reach = ms.skills.Reach("right")
    assert reach.applicable(h, scene, q, mode="ssff")
    assert not reach.applicable(h, scene, q, mode="fsff")
    assert not reach.applicable(h, scene, q, mode="sfff")
