"""The learning scenarios (ms.scenarios, docs/scenarios.md; issue 14 item 6).

- every family's base scene loads, its start is valid and its task passes the solvability
  checks; the goal posture the checks use is the planner's own (a plan ends in it);
- each variation kind does what it says: moved obstacles within the bound and nothing else
  moved; the added obstacle on the old palm path; the target in the family's box; placed
  keeps every distance relative to the humanoid; the same seed gives the same variations;
  a draw that can never pass the checks ends in a clear error;
- each family needs a real search from scratch (median reach-search collision checks over six
  seeds >= 5,000) and is solved in at least 5 of the 6;
- Fig. 13: moving board A changes the solution's structure; Fig. 14: the path has corners.
"""

from __future__ import annotations

import dataclasses
import statistics
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import scenarios

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FAMILIES = scenarios.families()
SEEDS = range(6)


@pytest.fixture(scope="module")
def reference_plans():
    return {name: scenarios.family(name).reference_plan() for name in FAMILIES}


def _palm_path(h, plan, fps=100.0):
    hand = plan.skills[-1]["skill"].removeprefix("reach_") + "_hand"
    return h.fk_batch(plan.trajectory(fps).Q, frames=[hand])[:, 0, :3, 3]


def test_at_least_three_families():
    assert len(FAMILIES) >= 3
    for name in FAMILIES:
        assert (Path(ms.__file__).parent / "families" / f"{name}.toml").is_file()  # shipped in the package


@pytest.mark.parametrize("name", FAMILIES)
def test_family_scene_loads_with_a_valid_start(name):
    fam = scenarios.family(name)
    scene, h = fam.scene(), fam.humanoid()
    assert fam.path.read_text().startswith("#")
    r = scene.check(h, scene.start(h))
    assert r.valid, r.reason
    assert scenarios._solvable(h, scene, fam.clearance) is None
    names = {o.name for o in scene.obstacles}
    assert set(fam.movable) <= names


def test_an_invalid_goal_posture_is_refused():
    # fig14 with its panel raised above the goal posture's forearm: the target is clear, the
    # start valid, but the arm at the goal goes through the panel.
    text = (EXAMPLES / "fig14.toml").read_text()
    scene = ms.Scene.parse(text)
    h = scene.load_humanoid()
    assert scenarios._solvable(h, scene, 0.03) is None
    raised = ms.Scene.parse(text.replace("size = [0.03, 0.72, 0.52]\nposition = [0.25, -0.26, 0.81]", "size = [0.03, 0.72, 0.80]\nposition = [0.25, -0.26, 0.95]"))
    assert "goal posture" in scenarios._solvable(h, raised, 0.03)


@pytest.mark.parametrize("name", FAMILIES)
def test_moved_stays_within_the_bound(name):
    fam = scenarios.family(name)
    base = {o.name: o.pose for o in fam.scene().obstacles}
    for v in fam.variations(8, seed=1, kind="moved"):
        moved = v.changes["moved"]
        assert set(moved) == set(fam.movable)
        for o in v.scene.obstacles:
            shift = o.pose[:3, 3] - base[o.name][:3, 3]
            np.testing.assert_allclose(o.pose[:3, :3], base[o.name][:3, :3], atol=1e-12)
            if o.name in fam.movable:
                assert np.linalg.norm(shift) <= fam.move + 1e-9
                np.testing.assert_allclose(shift, moved[o.name], atol=1e-9)
            else:
                assert np.linalg.norm(shift) < 1e-12
        np.testing.assert_allclose(v.scene.task.target, fam.scene().task.target)
    # Not all zero: the moves are draws in the ball, not nothing.
    assert max(np.linalg.norm(d) for v in fam.variations(8, seed=1, kind="moved") for d in v.changes["moved"].values()) > fam.move / 3


@pytest.mark.parametrize("name", FAMILIES)
def test_added_obstacle_is_on_the_old_path(name, reference_plans):
    fam = scenarios.family(name)
    h = fam.humanoid()
    plan = reference_plans[name]
    assert plan.solved
    path = _palm_path(h, plan)
    n_base = len(fam.scene().obstacles)
    for v in fam.variations(4, seed=2, kind="added", plan=plan):
        obs = v.scene.obstacles
        assert len(obs) == n_base + 1
        added = obs[-1]
        assert added.name == v.changes["added"] and added.shape == "sphere"
        # The sphere's centre is on the palm path (between two samples): the old path goes
        # through it.
        d = np.min(np.linalg.norm(path - added.position, axis=1))
        step = np.max(np.linalg.norm(np.diff(path, axis=0), axis=1))
        assert d <= step, (d, step)
        assert 0.3 <= v.changes["path_fraction"] <= 0.7
        r = v.scene.check(h, v.scene.start(h))
        assert r.valid


@pytest.mark.parametrize("name", FAMILIES)
def test_target_moves_within_the_box(name):
    fam = scenarios.family(name)
    lo, hi = (np.asarray(c) for c in fam.target_box)
    targets = []
    for v in fam.variations(6, seed=3, kind="target"):
        t = np.asarray(v.scene.task.target)
        assert np.all(t >= lo) and np.all(t <= hi)
        assert all(scenarios.point_obstacle_distance(t, o) >= fam.clearance for o in v.scene.obstacle_dicts)
        targets.append(t)
    assert len({tuple(t) for t in targets}) == len(targets)


def _body_frame(h, scene):
    """Obstacle poses and the target in the frame of the humanoid's root at its start."""
    q = scene.start(h)
    T = np.linalg.inv(h.fk(q)["pelvis"]) if "pelvis" in h.frame_names else None
    poses = [T @ o.pose for o in scene.obstacles]
    target = (T @ np.r_[scene.task.target, 1.0])[:3]
    return poses, target


@pytest.mark.parametrize("name", FAMILIES)
def test_placed_keeps_every_relative_distance(name):
    fam = scenarios.family(name)
    h, base = fam.humanoid(), fam.scene()
    poses0, target0 = _body_frame(h, base)
    start0 = base.start(h)
    places = set()
    for v in fam.variations(5, seed=4, kind="placed"):
        poses, target = _body_frame(h, v.scene)
        for a, b in zip(poses0, poses):
            np.testing.assert_allclose(a, b, atol=1e-9)
        np.testing.assert_allclose(target0, target, atol=1e-9)
        # The body itself is the same posture, elsewhere: its joints are the same.
        np.testing.assert_allclose(v.scene.start(h)[7:], start0[7:], atol=1e-12)
        places.add(tuple(np.round(v.scene.start(h)[:2], 6)))
        assert np.linalg.norm(v.changes["position"]) <= fam.place_radius + 1e-9
    assert len(places) == 5


def test_same_seed_same_variations():
    fam = scenarios.family(FAMILIES[0])
    a = fam.variations(12, seed=7, kind="mixed")
    b = fam.variations(12, seed=7, kind="mixed")
    assert [v.text for v in a] == [v.text for v in b]
    assert [v.kind for v in a] == [v.kind for v in b]
    c = fam.variations(12, seed=8, kind="mixed")
    assert [v.text for v in a] != [v.text for v in c]
    # The mix holds more than one kind, each kind from MIXED.
    kinds = {v.kind for v in a + c}
    assert len(kinds) >= 3 and kinds <= set(scenarios.MIXED)


def test_variation_text_is_the_scene():
    fam = scenarios.family(FAMILIES[1])
    for v in fam.variations(4, seed=5, kind="mixed"):
        again = ms.Scene.parse(v.text)
        assert [o.name for o in again.obstacles] == [o.name for o in v.scene.obstacles]
        for a, b in zip(again.obstacles, v.scene.obstacles):
            np.testing.assert_array_equal(a.pose, b.pose)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_scene_toml_round_trips(path):
    scene = ms.Scene.load(path)
    again = ms.Scene.parse(scenarios.scene_toml(scene))
    assert again.placement["position"] == pytest.approx(scene.placement["position"])
    assert again.placement["yaw"] == pytest.approx(scene.placement["yaw"])
    for a, b in zip(again.obstacle_dicts, scene.obstacle_dicts, strict=True):
        assert a["name"] == b["name"] and a["shape"] == b["shape"]
        np.testing.assert_allclose(a["pose"], b["pose"], atol=1e-12)
    np.testing.assert_allclose(again.task_dict["target"], scene.task_dict["target"])


def test_a_task_never_solvable_is_a_clear_error():
    fam = scenarios.family("bars")
    # A target box inside the compartment's back wall: every draw fails the clearance check.
    back = next(o for o in fam.scene().obstacles if o.name == "back")
    c = back.position
    bad = dataclasses.replace(fam, target_box=(tuple(c - 0.005), tuple(c + 0.005)))
    with pytest.raises(ms.InvalidArgumentError, match=r"no valid 'target' variation in 20 draws .*'back'"):
        bad.variations(1, seed=0, kind="target", max_attempts=20)


def test_bad_arguments_name_the_field():
    fam = scenarios.family(FAMILIES[0])
    with pytest.raises(ms.InvalidArgumentError, match="kind"):
        fam.variations(1, kind="shuffled")
    with pytest.raises(ms.InvalidArgumentError, match="n:"):
        fam.variations(-1)
    with pytest.raises(ms.InvalidArgumentError, match="seed"):
        fam.variations(1, seed=-3)
    with pytest.raises(ms.InvalidArgumentError, match="family"):
        scenarios.family("nope")
    with pytest.raises(ms.InvalidArgumentError, match="plan"):
        fam.variations(1, kind="added", base=fam.scene())


@pytest.mark.parametrize("name", FAMILIES)
def test_family_needs_search_from_scratch(name):
    fam = scenarios.family(name)
    h, scene = fam.humanoid(), fam.scene()
    plans = [ms.plan(h, scene, seed=s, mobility=False) for s in SEEDS]
    checks = [p.stats["collision_checks"] for p in plans]
    assert statistics.median(checks) >= 5000, checks
    assert sum(p.solved for p in plans) >= 5, [p.status for p in plans]


def test_fig13_moving_a_changes_the_structure():
    """(a): the palm passes over board A (never below its top where A is); (b): with A moved
    away, the palm goes through where A was (below its old top)."""
    a = ms.Scene.load(EXAMPLES / "fig13_a.toml")
    b = ms.Scene.load(EXAMPLES / "fig13_b.toml")
    h = a.load_humanoid()
    A = next(o for o in a.obstacles if o.name == "A")
    half = A.params["size"] / 2
    lo, hi = A.position - half, A.position + half
    over = through = 0
    for s in SEEDS:
        pa, pb = ms.plan(h, a, seed=s, mobility=False), ms.plan(h, b, seed=s, mobility=False)
        if pa.solved:
            P = _palm_path(h, pa)
            above = (P[:, 0] > lo[0]) & (P[:, 0] < hi[0]) & (P[:, 1] > lo[1]) & (P[:, 1] < hi[1])
            over += bool(above.any() and np.all(P[above, 2] > hi[2]))
        if pb.solved:
            P = _palm_path(h, pb)
            inside = np.all((P > lo) & (P < hi + [0, 0, 0.2]), axis=1)
            through += bool(inside.any())
    assert over >= 5 and through >= 5, (over, through)


def test_fig14_path_has_corners():
    """The reach goes over the panel: its palm path is well longer than the straight line
    (which the panel blocks) and rises above the panel's top."""
    scene = ms.Scene.load(EXAMPLES / "fig14.toml")
    h = scene.load_humanoid()
    panel = scene.obstacles[0]
    top = panel.position[2] + panel.params["size"][2] / 2
    bent = 0
    for s in SEEDS:
        p = ms.plan(h, scene, seed=s, mobility=False)
        if not p.solved:
            continue
        P = _palm_path(h, p)
        length = np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1))
        bent += bool(length >= 1.3 * np.linalg.norm(P[-1] - P[0]) and P[:, 2].max() > top)
    assert bent >= 5


# --- a family made for another model (derive_family) --------------------------------------------


def _gap(obstacles, names, centre):
    """The opening's gap along y and z around ``centre``: between the near faces of its boxes."""
    out = []
    for a in (1, 2):
        lo = max(o.position[a] + o.params["size"][a] / 2 for o in obstacles if o.name in names and o.position[a] + o.params["size"][a] / 2 < centre[a])
        hi = min(o.position[a] - o.params["size"][a] / 2 for o in obstacles if o.name in names and o.position[a] - o.params["size"][a] / 2 > centre[a])
        out.append((lo, hi))
    return out


def test_arm_measures_read_the_models():
    human, hoap3 = ms.Humanoid.builtin("human"), ms.Humanoid.builtin("hoap3")
    a, b = scenarios.arm_measures(human), scenarios.arm_measures(hoap3)
    # The sizes docs/scenarios.md quotes: the human's 0.60 m reach, 3.8 cm forearm, 3 cm palm.
    assert a.reach == pytest.approx(0.6035) and a.forearm_radius == 0.038 and a.palm_radius == 0.03
    assert b.reach == pytest.approx(0.256) and b.forearm_radius == 0.022 and b.palm_radius == 0.02
    # The shoulder is where the arm's first joint turns: on the right of the chest, at its top.
    assert a.shoulder[1] < -0.1 and 1.3 < a.shoulder[2] < 1.5 and b.shoulder[1] < -0.05 and 0.3 < b.shoulder[2] < 0.5
    with pytest.raises(ms.InvalidArgumentError, match="no opening"):
        scenarios.derive_family(scenarios.family("bars"), "hoap3", "x", "x")


def test_hoap3_window_is_what_derive_family_gives():
    """The shipped family and its scene are derive_family's output (not tuned by hand), and the
    derivation does what it says: the opening centred on hoap3's goal-posture forearm, its gap
    hoap3's forearm diameter plus the human's free play scaled by the reach ratio."""
    window, shipped = scenarios.family("window"), scenarios.family("hoap3_window")
    fam, text = scenarios.derive_family(window, "hoap3", "hoap3_window", scenarios.HOAP3_WINDOW_DESCRIPTION)
    for f in dataclasses.fields(scenarios.Family):
        a, b = getattr(fam, f.name), getattr(shipped, f.name)
        if f.name in ("move", "target_box", "added_radius", "clearance", "place_radius"):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=f.name)
        elif f.compare:
            assert a == b, f.name
    derived, scene = ms.Scene.parse(text), shipped.scene()
    assert [o.name for o in derived.obstacles] == [o.name for o in scene.obstacles]
    for a, b in zip(derived.obstacle_dicts, scene.obstacle_dicts):
        np.testing.assert_allclose(a["pose"], b["pose"], atol=1e-9)
    np.testing.assert_allclose(derived.task.target, scene.task.target, atol=1e-9)
    human, hoap3 = window.humanoid(), shipped.humanoid()
    ah, ar = scenarios.arm_measures(human), scenarios.arm_measures(hoap3)
    k = ar.reach / ah.reach
    # The target (and every position) mapped about the shoulder by k.
    np.testing.assert_allclose(scene.task.target, ar.shoulder + k * (window.scene().task.target - ah.shoulder), atol=1e-9)
    assert shipped.move == pytest.approx(window.move * k)
    x = next(o for o in scene.obstacles if o.name == "wall_low").position[0]
    centre = scenarios._crossing(hoap3, scenarios._SceneDoc.of(scene), x)
    x_h = next(o for o in window.scene().obstacles if o.name == "wall_low").position[0]
    centre_h = scenarios._crossing(human, scenarios._SceneDoc.of(window.scene()), x_h)
    for (lo, hi), (lo_h, hi_h) in zip(_gap(scene.obstacles, shipped.opening, centre), _gap(window.scene().obstacles, window.opening, centre_h)):
        assert hi - lo == pytest.approx(2 * ar.forearm_radius + k * (hi_h - lo_h - 2 * ah.forearm_radius), abs=1e-9)
    (ylo, yhi), (zlo, zhi) = _gap(scene.obstacles, shipped.opening, centre)
    (ylo_h, yhi_h), (zlo_h, zhi_h) = _gap(window.scene().obstacles, window.opening, centre_h)
    # Centred on the forearm as the human's window is on the human's (the same offset, scaled).
    assert ((ylo + yhi) / 2 - centre[1]) == pytest.approx(k * ((ylo_h + yhi_h) / 2 - centre_h[1]), abs=1e-9)
    assert ((zlo + zhi) / 2 - centre[2]) == pytest.approx(k * ((zlo_h + zhi_h) / 2 - centre_h[2]), abs=1e-9)
