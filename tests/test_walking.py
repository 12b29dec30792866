"""Walking (issue 16): the walking scenes, and plan.quality() on the shipped human scenes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

REPO = Path(__file__).resolve().parent.parent
WALKING = sorted((REPO / "examples" / "walking").glob("*.toml"))
HUMAN_SCENES = ["human_obstacles", "human_marker", "table_reach", "low_target"]
#: Every check but static balance (a walk's samples are balanced by their zero-moment point,
#: which the plan's own check, ``Plan.recheck``, tests).
NO_BALANCE = {**ms.Scene.default_options(), "balance": False}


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



def test_the_body_brings_its_arms_in_through_a_gap_they_do_not_pass_as_they_hang():
    # human_narrow_gap: a closed room split by two cabinets 0.68 m apart, narrower than the
    # body across its hanging hands (0.71 m). The walk brings the arms in (hands in front of
    # the belly), passes, and lets them out at the far side; every sample of the plan is
    # valid in the scene (the cabinets are checked against the real arms, not a cylinder).
    # Against it: standing in the gap with the arms as they hang, the body meets a cabinet.
    path = REPO / "examples" / "walking" / "human_narrow_gap.toml"
    scene = ms.Scene.load(path)
    h = scene.load_humanoid()
    cabinets = [o for o in scene.obstacles if o.name.startswith("cabinet_")]
    gap_lo = max(o.position[1] + o.params["size"][1] / 2 for o in cabinets if o.position[1] < 0)
    gap_hi = min(o.position[1] - o.params["size"][1] / 2 for o in cabinets if o.position[1] > 0)
    x_lo = min(o.position[0] - o.params["size"][0] / 2 for o in cabinets)
    x_hi = max(o.position[0] + o.params["size"][0] / 2 for o in cabinets)
    stand = h.fk(h.standing())
    # (The hands' frames: the hands' shapes hang 0.71 m apart across their outer sides.)
    hanging = abs(np.asarray(stand["l_hand"])[1, 3] - np.asarray(stand["r_hand"])[1, 3])
    q = np.array(h.standing())
    q[0], q[1] = 0.5 * (x_lo + x_hi), 0.5 * (gap_lo + gap_hi)
    r = scene.check(h, q)
    assert not r.valid and "cabinet" in r.reason, r.reason
    solved = 0
    for seed in range(4):
        p = ms.plan(h, scene, seed=seed, time_limit=10)
        if not p.solved:
            continue
        solved += 1
        assert "walk" in [s["skill"] for s in p.skills]
        # The plan's own check (the walk balanced by its zero-moment point), and every sample
        # against the cabinets as it is.
        assert p.recheck() is None, (seed, p.recheck())
        tr = p.trajectory(fps=20)
        passing = []
        for q in tr.Q:
            r = scene.check(h, q, options=NO_BALANCE)
            assert r.valid, (seed, r.reason)
            poses = h.fk(q)
            hands = [np.asarray(poses[f])[:3, 3] for f in ("l_hand", "r_hand")]
            if any(x_lo <= hand[0] <= x_hi for hand in hands):
                passing.append(hands)
        assert passing, f"seed {seed}: the hands never pass between the cabinets"
        # Between the cabinets the hands are in: closer together than hanging.
        for l, r in passing:
            assert abs(l[1] - r[1]) < hanging
        # At the end they are out again (as they hang, the reaching arm apart).
        end = h.fk(tr.Q[-1])
        q0 = tr.Q[-1]
        assert abs(np.asarray(end["l_hand"])[1, 3] - q0[1]) > 0.9 * hanging / 2
    assert solved >= 3, f"{solved} of 4 seeds solved"


def test_the_body_squeezes_through_a_gap_rather_than_walk_round_the_room(tmp_path):
    # human_squeeze: a partition with a 0.68 m gap in front of the body (narrower than its
    # hanging hands) and a wide opening 3 m to the side. The standing body could walk round
    # through the opening; with the arms in the way through the gap is less than half as long,
    # and the walk takes it. Against it, the same room with the gap closed: the body walks
    # round (through the opening, the arms as they hang) and its motion lasts longer.
    path = REPO / "examples" / "walking" / "human_squeeze.toml"
    text = path.read_text()
    scene = ms.Scene.load(path)
    h = scene.load_humanoid()
    left = next(o for o in scene.obstacles if o.name == "cabinet_left")
    right = next(o for o in scene.obstacles if o.name == "cabinet_right")
    gap_lo, gap_hi = right.position[1] + right.params["size"][1] / 2, left.position[1] - left.params["size"][1] / 2
    opening = left.position[1] + left.params["size"][1] / 2
    x_wall = left.position[0]
    stand = h.fk(h.standing())
    hanging = abs(np.asarray(stand["l_hand"])[1, 3] - np.asarray(stand["r_hand"])[1, 3])
    q = np.array(h.standing())
    q[0], q[1] = x_wall, 0.5 * (gap_lo + gap_hi)
    r = scene.check(h, q)
    assert not r.valid and "cabinet" in r.reason, r.reason
    # The gap closed: cabinet_left reaches down to cabinet_right.
    lo = gap_lo
    hi = opening
    closed_text = text.replace(
        f"size = [0.4, {left.params['size'][1]}, 2.0]\nposition = [{x_wall}, {left.position[1]}, 1.0]",
        f"size = [0.4, {hi - lo:.2f}, 2.0]\nposition = [{x_wall}, {0.5 * (hi + lo):.2f}, 1.0]",
    )
    assert closed_text != text
    closed_path = tmp_path / "closed.toml"
    closed_path.write_text(closed_text)
    closed = ms.Scene.load(closed_path)

    def crossing(p):
        # The root's y where the body crosses the partition, and the motion's duration.
        tr = p.trajectory(fps=20)
        k = int(np.argmin(np.abs(tr.Q[:, 0] - x_wall)))
        return tr.Q[k, 1], tr.times[-1], tr

    squeezed, round_ = 0, 0
    for seed in range(3):
        p = ms.plan(h, scene, seed=seed, time_limit=10)
        c = ms.plan(h, closed, seed=seed, time_limit=10)
        if not (p.solved and c.solved):
            continue
        y, duration, tr = crossing(p)
        y_closed, duration_closed, _ = crossing(c)
        # Open: through the gap, hands in as it passes; closed: round through the opening.
        assert gap_lo < y < gap_hi, (seed, y)
        assert y_closed > opening, (seed, y_closed)
        for q in tr.Q:
            if abs(q[0] - x_wall) < left.params["size"][0] / 2:
                poses = h.fk(q)
                assert abs(np.asarray(poses["l_hand"])[1, 3] - np.asarray(poses["r_hand"])[1, 3]) < hanging
        assert duration < duration_closed, (seed, duration, duration_closed)
        squeezed += 1
        round_ += 1
    assert squeezed >= 2 and round_ >= 2, f"{squeezed} of 3 seeds compared"


@pytest.mark.parametrize("name", ["human_pillar", "human_across_room", "hoap3_pillar", "hoap3_across_room"])
def test_the_walk_carries_the_weight_from_sole_to_sole_at_a_walking_pace(name):
    # The dynamic gait: while a foot swings the centre of mass is outside the support sole
    # (held still there, the body would fall), yet the plan's own check, which balances the
    # walk by its zero-moment point, passes, and so does every sample's check of everything
    # but static balance. The same task walked statically (dynamic_gait=False: a weight shift
    # and a step per footstep) takes over twice as long per step.
    scene = ms.Scene.load(REPO / "examples" / "walking" / f"{name}.toml")
    h = scene.load_humanoid()
    compared = 0
    for seed in range(3):
        p = ms.plan(h, scene, seed=seed, time_limit=10)
        s = ms.plan(h, scene, seed=seed, time_limit=10, dynamic_gait=False)
        if not (p.solved and s.solved):
            continue
        assert p.recheck() is None, (seed, p.recheck())
        walk = next(k for k in p.skills if k["skill"] == "walk")
        tr = p.trajectory(fps=50)
        inside = (tr.times > walk["start_time"]) & (tr.times < walk["start_time"] + walk["duration"])
        unbalanced = 0
        for q in tr.Q[inside]:
            assert scene.check(h, q, options=NO_BALANCE).valid
            r = scene.check(h, q)
            unbalanced += (not r.valid) and r.kind == "unbalanced"
        assert unbalanced >= 0.1 * inside.sum(), (seed, unbalanced, inside.sum())
        dynamic = next(k for k in p.quality()["steps"] if k["skill"] == "walk")
        static = next(k for k in s.quality()["steps"] if k["skill"] == "walk")
        assert dynamic["step_period_s"] < 0.5 * static["step_period_s"], (seed, dynamic, static)
        if name.startswith("human"):
            # A person's slow walk: 0.5-0.8 s per step.
            assert 0.5 <= dynamic["step_period_s"] <= 0.8, (seed, dynamic)
        compared += 1
    assert compared >= 2, f"{compared} of 3 seeds compared"


def test_a_saved_walk_is_rechecked_by_the_zero_moment_points_it_stores(tmp_path):
    # A plan file keeps the dynamic walk's zero-moment points (trajectory.zmp, null where a
    # sample is balanced statically), and a loaded plan's recheck tests them in the support
    # polygon: the file passes as saved, fails with one point moved off the soles, and fails
    # without them (the walk is not statically balanced). A malformed field is refused by name.
    import json

    scene = ms.Scene.load(REPO / "examples" / "walking" / "human_pillar.toml")
    h = scene.load_humanoid()
    p = ms.plan(h, scene, seed=0, time_limit=10)
    assert p.solved
    path = tmp_path / "walk.json"
    p.save(path)
    data = json.loads(path.read_text())
    zmp = data["trajectory"]["zmp"]
    assert len(zmp) == len(data["trajectory"]["times"])
    assert 0.2 * len(zmp) < sum(z is not None for z in zmp) < len(zmp)
    assert ms.Plan.load(path).recheck() is None
    i = next(k for k, z in enumerate(zmp) if z is not None)
    moved = json.loads(path.read_text())
    moved["trajectory"]["zmp"][i] = [zmp[i][0] + 1.0, zmp[i][1]]
    (tmp_path / "moved.json").write_text(json.dumps(moved))
    assert "zero-moment point" in ms.Plan.load(tmp_path / "moved.json").recheck()
    bare = json.loads(path.read_text())
    del bare["trajectory"]["zmp"]
    (tmp_path / "bare.json").write_text(json.dumps(bare))
    assert "unbalanced" in ms.Plan.load(tmp_path / "bare.json").recheck()
    bad = json.loads(path.read_text())
    bad["trajectory"]["zmp"] = bad["trajectory"]["zmp"][:-1]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(ms.ParseError, match=r"bad\.json: trajectory\.zmp: expected one entry per time"):
        ms.Plan.load(tmp_path / "bad.json")
    # A plan without a walk stores none.
    table = ms.Scene.load(REPO / "examples" / "table_reach.toml")
    r = ms.plan(table.load_humanoid(), table, seed=0)
    r.save(tmp_path / "reach.json")
    assert "zmp" not in json.loads((tmp_path / "reach.json").read_text())["trajectory"]


@pytest.mark.parametrize("name, seeds, at_least", [("human_corridor", 3, 2), ("hoap3_corridor", 6, 1)])
def test_a_straight_walk_can_take_the_longer_steps_of_the_dynamic_gait(name, seeds, at_least):
    # Down a corridor the footstep plan is one straight run of the lattice's steps (the ones
    # the static gait can take, the human's 0.2 m); by default (long_steps) the dynamic gait
    # walks it in fewer, longer steps, and the plan still passes its own check and ends on
    # both feet. With long_steps=False the plan's own steps are walked. hoap3's plans mostly
    # turn from side to side (its lattice's turning steps advance as far as its straight ones:
    # docs/walking.md), so fewer of its plans have a run to lengthen (2 of seeds 0-9 measured,
    # the human's 10 of 10).
    scene = ms.Scene.load(REPO / "examples" / "walking" / f"{name}.toml")
    h = scene.load_humanoid()
    shorter = 0
    for seed in range(seeds):
        long = ms.plan(h, scene, seed=seed, time_limit=10)
        short = ms.plan(h, scene, seed=seed, time_limit=10, long_steps=False)
        assert long.solved and short.solved, (seed, long.status, short.status)
        assert long.recheck() is None, (seed, long.recheck())
        assert long.quality()["final_mode"] == "ssff"
        a = next(k for k in long.quality()["steps"] if k["skill"] == "walk")
        b = next(k for k in short.quality()["steps"] if k["skill"] == "walk")
        assert a["step_period_s"] < 1.0, (seed, a)  # the dynamic gait's, not the static fallback's
        assert a["swings"] <= b["swings"], (seed, a, b)
        if a["swings"] < b["swings"]:
            assert a["swing_length_m"] > b["swing_length_m"], (seed, a, b)
            assert a["duration_s"] < b["duration_s"], (seed, a, b)
            shorter += 1
    assert shorter >= at_least, f"{shorter} of {seeds} seeds took fewer steps"
