"""Walking (issue 16): the walking scenes, and plan.quality() on the shipped human scenes."""

from __future__ import annotations

from pathlib import Path

import pytest

import multiskill as ms

REPO = Path(__file__).resolve().parent.parent
WALKING = sorted((REPO / "examples" / "walking").glob("*.toml"))
HUMAN_SCENES = ["human_obstacles", "human_marker", "table_reach", "low_target"]


def test_there_are_eight_walking_scenes_for_each_model():
    names = {p.stem for p in WALKING}
    for model in ("human", "hoap3"):
        assert len([n for n in names if n.startswith(model + "_")]) >= 8
    # Each hoap3 scene is its human scene at the robot's size.
    assert {n.replace("hoap3_", "human_") for n in names if n.startswith("hoap3_")} <= names


@pytest.mark.parametrize("path", WALKING, ids=[p.stem for p in WALKING])
def test_walking_scene_start_is_valid(path):
    s = ms.Scene.load(path)
    assert path.read_text().startswith("#")
    h = s.load_humanoid()
    r = s.check(h, s.start(h))
    assert r.valid, r.reason
    assert r.mode == "ssff"
    assert s.task is not None


@pytest.mark.parametrize("name", HUMAN_SCENES)
def test_quality_numbers_agree_with_the_plan(name):
    scene = ms.Scene.load(REPO / "examples" / f"{name}.toml")
    h = scene.load_humanoid()
    solved = 0
    for seed in range(4):
        p = ms.plan(h, scene, seed=seed)
        q = p.quality()
        if not p.solved:
            assert q["final_mode"] is None and q["steps"] == []
            continue
        solved += 1
        assert q["final_mode"] == p.trajectory(100).modes()[-1]
        assert q["ends_in_double_support"] == (q["final_mode"][:2] == "ss")
        assert len(q["steps"]) == sum(s["skill"].startswith("step") for s in p.skills)
        assert 0.0 <= q["max_lean_stepping_deg"] <= q["max_lean_deg"] <= 180.0
        assert q["max_swing_slide_mm"] >= 0.0
        for st in q["steps"]:
            assert st["travel_m"] >= 0.0 and st["duration_s"] > 0.0
    assert solved >= 3


def test_a_plan_without_steps_has_no_lean_while_stepping_and_no_slide():
    # complex_reach is reached from where the human stands (Fig. 10).
    scene = ms.Scene.load(REPO / "examples" / "complex_reach.toml")
    h = scene.load_humanoid()
    p = ms.plan(h, scene, seed=0, settings={"mobility": False, "k1": 500})
    assert p.solved
    q = p.quality()
    assert q["steps"] == [] and q["max_lean_stepping_deg"] == 0.0 and q["max_swing_slide_mm"] == 0.0
    assert q["ends_in_double_support"]


HUMAN_WALKING = [p for p in WALKING if p.stem.startswith("human_")]


def test_the_human_walks_to_targets_beyond_a_few_steps():
    # Every shipped human walking scene, 4 seeds each: solved in all 4, by a plan
    # that walks. Before the walk none of them was solved (docs/walking.md). And the plans are
    # ones a person would accept (issue 16), counted over all scenes: they end with the
    # weight on both feet, the trunk upright while stepping (the walk's weight shifts and
    # the step skill's own repositioning after a walk), and no swing foot sliding along the
    # floor (every swing rises in place before it moves: a lower lift where the leg cannot
    # raise its foot so high in place; before, such a footstep moved as it rose).
    plans = both_feet = upright = no_slide = 0
    for path in HUMAN_WALKING:
        scene = ms.Scene.load(path)
        h = scene.load_humanoid()
        solved = 0
        for seed in range(4):
            p = ms.plan(h, scene, seed=seed, time_limit=10)
            if not p.solved:
                continue
            solved += 1
            names = [s["skill"] for s in p.skills]
            assert "walk" in names, (path.stem, names)
            q = p.quality()
            plans += 1
            both_feet += q["ends_in_double_support"]
            upright += q["max_lean_stepping_deg"] <= 15.0
            no_slide += q["max_swing_slide_mm"] <= 1.0
        assert solved == 4, f"{path.stem}: {solved} of 4 seeds solved"
    # >= 95 % of the plans in the words.
    assert 20 * both_feet >= 19 * plans, f"{both_feet} of {plans} plans end in ss"
    assert upright == plans, f"{plans - upright} of {plans} plans lean over 15 deg while stepping"
    assert no_slide == plans, f"{plans - no_slide} of {plans} plans slide a foot"


@pytest.mark.parametrize("name", ["human_clutter", "human_across_room"])
def test_the_hardest_walks_are_solved_in_nearly_every_seed(name):
    # The cluttered floor's goal stances in the pocket by the shelf (the footstep search ran
    # out of its budget: 22 of 100 plans failed) and across the room's plans with a footstep
    # the legs could not make (2 of 100): the walk now goes as far as its search found the
    # way, and re-plans round a footstep it cannot make (docs/walking.md). 12 seeds: at
    # least 11 (the build before solved 10 of these 12 on the cluttered floor).
    scene = ms.Scene.load(REPO / "examples" / "walking" / f"{name}.toml")
    h = scene.load_humanoid()
    solved = sum(ms.plan(h, scene, seed=seed, time_limit=10).solved for seed in range(12))
    assert solved >= 11, f"{name}: {solved} of 12 seeds solved"


@pytest.mark.parametrize("name", ["table_reach", "hoap3_obstacles"])
def test_a_walk_is_not_tried_where_a_step_will_do(name):
    # table_reach's target is within the arm's reach plus two steps. hoap3_obstacles' is not,
    # but no stance the floor lets hoap3's body stand in has the target within its arm's
    # length (the post and the box beside the table's near side), and the nearest such stance
    # is round the table, no two steps nearer the target than the start. Either way the walk
    # is not tried: the plans are those of the skill base without it, seed for seed (same
    # skills, same collision checks).
    scene = ms.Scene.load(REPO / "examples" / f"{name}.toml")
    h = scene.load_humanoid()
    base = [ms.skills.Reach("right"), ms.skills.Reach("left"), ms.skills.Balance(), ms.skills.Step()]
    for seed in range(3):
        a = ms.plan(h, scene, seed=seed)
        b = ms.plan(h, scene, seed=seed, skills=base)
        assert a.status == b.status == "solved"
        assert [s["skill"] for s in a.skills] == [s["skill"] for s in b.skills]
        assert a.stats["collision_checks"] == b.stats["collision_checks"]


HOAP3_WALKING = [p for p in WALKING if p.stem.startswith("hoap3_")]


def test_the_robot_walks_too():
    # Every shipped hoap3 walking scene (the human's at the robot's size), 3 seeds each: all
    # solved, and by plans that walk in all but hoap3_behind (its target is within the arm's
    # reach plus two of hoap3's steps: turned round by the step skill). Before session 16
    # hoap3 did not walk (its lattice kept one step width, its walks cost several times the
    # way they went): 3 of 24 (docs/walking.md).
    # (A generous time limit: the slowest scene's p95 is 4.3 s, and the test is of success.)
    walked = set()
    for path in HOAP3_WALKING:
        scene = ms.Scene.load(path)
        h = scene.load_humanoid()
        for seed in range(3):
            p = ms.plan(h, scene, seed=seed, time_limit=30)
            assert p.solved, f"{path.stem} seed {seed}: {p.status}"
            if "walk" in [s["skill"] for s in p.skills]:
                walked.add(path.stem)
    assert walked >= {p.stem for p in HOAP3_WALKING} - {"hoap3_behind"}, sorted(walked)

