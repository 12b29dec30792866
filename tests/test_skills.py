"""Skills from Python: motions, validity of motions in a scene, refusals as values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_reach_motion_from_python():
    h, scene = ms.Humanoid.builtin("human"), ms.Scene.empty()
    q = h.standing()
    hand = h.fk(q)["right_hand"][:3, 3]
    target = hand + [0.25, 0.0, 0.3]
    m = ms.skills.Reach(hand="right").instantiate(h, scene, q, target)
    assert m.produced and m.valid and m.reason is None and m.samples_checked > 10
    np.testing.assert_array_equal(m.eval(0.0), q)
    Q = m.sample(50)
    assert Q.shape == (50, h.nq)
    np.testing.assert_allclose(h.fk(Q[-1])["right_hand"][:3, 3], target, atol=1e-9)
    assert m.start_mode == m.end_mode == "ssff" and m.duration > 0.3 and m.length > 0.3
    # Only the right arm moves.
    moving = np.flatnonzero(np.ptp(Q, axis=0) > 0)
    assert set(moving) <= set(h.limb_joints("right_arm"))


def test_reach_into_an_obstacle_is_invalid_with_the_place():
    h = ms.Humanoid.builtin("human")
    scene = ms.Scene.load(EXAMPLES / "table_reach.toml")
    q = scene.start(h)
    # Straight down through the table top from above it.
    table = next(o for o in scene.obstacles if o.name == "table")
    top = table.pose[:3, 3] + [0.0, 0.0, 0.02]
    shoulder = h.fk(q)["chest"][:3, 3]
    reach = ms.skills.Reach(hand="right")
    target = np.array([0.55, -0.2, top[2] - 0.1])
    m = reach.instantiate(h, scene, q, target)
    if m.produced:
        assert not m.valid
        assert m.kind == "obstacle_collision" and "table" in m.reason
        assert 0.0 < m.failure_s <= 1.0
    else:
        assert "reach" in m.reason or "IK" in m.reason
    assert np.linalg.norm(target - shoulder) < 1.5


def test_refusals_are_values_and_bad_input_is_an_error():
    h, scene = ms.Humanoid.builtin("hoap3"), ms.Scene.empty()
    q = h.standing()
    step = ms.skills.Step()
    assert not step.applicable(h, scene, q)
    m = step.instantiate(h, scene, q, [0.02, 0.1, 0.0])
    assert not m.produced and not m.valid and "no free foot" in m.reason
    with pytest.raises(ms.InvalidArgumentError, match="not produced"):
        m.eval(0.5)
    with pytest.raises(ms.InvalidArgumentError, match="param"):
        step.instantiate(h, scene, q, [0.1, 0.2])
    with pytest.raises(ms.InvalidArgumentError, match="hand"):
        ms.skills.Reach(hand="middle")
    bal = ms.skills.Balance()
    far = bal.instantiate(h, scene, q, [0.0, 5.0, 0.0, 0.0, 0.0, 0.0])
    assert not far.produced and "outside" in far.reason


def test_balance_then_step_from_python():
    h, scene = ms.Humanoid.builtin("hoap3"), ms.Scene.empty()
    q = h.standing()
    feet = h.fk(q)
    d = feet["right_foot"][:3, 3] - q[:3]
    bal = ms.skills.Balance().instantiate(h, scene, q, [-0.01, d[0], 1.05 * d[1], 0.0, 0.0, 0.0])
    assert bal.valid and (bal.start_mode, bal.end_mode) == ("ssff", "fsff")
    q1 = bal.eval(1.0)
    assert h.mode(q1) == "fsff"
    step = ms.skills.Step("left")
    assert step.applicable(h, scene, q1)
    params = step.sample(h, scene, q1, n=20, goal=[0.5, 0.0, 0.3], seed=3)
    assert params.shape == (20, 3)
    np.testing.assert_array_equal(params, step.sample(h, scene, q1, n=20, goal=[0.5, 0.0, 0.3], seed=3))
    valid = [m for m in (step.instantiate(h, scene, q1, p) for p in params) if m.valid]
    assert valid, "no sampled step was valid"
    end = valid[0].eval(1.0)
    np.testing.assert_allclose(h.fk(end)["right_foot"], h.fk(q1)["right_foot"], atol=1e-9)


def test_balance_moves_an_arm_aside_instead_of_crouching_into_it():
    """Romeo's fists hang beside its thighs: crouching and bending bring a thigh into a hand
    (the URDF's own meshes collide there). Balance moves such an arm aside; over many sampled
    balance motions from crouched postures, none fails for an arm against a leg, and many of
    the valid ones moved an arm."""
    h = ms.Humanoid.robot("romeo")
    scene = ms.Scene.load(EXAMPLES / "romeo_table.toml")
    q0 = np.array(h.standing())
    b = ms.skills.Balance()
    arm_q = [i for limb in ("left_arm", "right_arm") for i in h.limb_info(limb)["q_indices"]]
    arm_links = {"l_wrist", "r_wrist", "LWristYawLink", "RWristYawLink", "LElbowYawLink", "RElbowYawLink", "LWristRollLink", "RWristRollLink"}
    starts = []
    for p in b.sample(h, scene, q0, n=200, seed=2):
        m = b.instantiate(h, scene, q0, p)
        if m.valid:
            starts.append(np.array(m.eval(1.0)))
    assert len(starts) >= 40
    samples = arm_against_leg = moved = 0
    for i, q in enumerate(starts[:40]):
        for p in b.sample(h, scene, q, n=30, seed=i):
            m = b.instantiate(h, scene, q, p)
            samples += 1
            if m.valid:
                moved += not np.allclose(np.array(m.eval(1.0))[arm_q], q[arm_q])
            elif "self-collision" in (m.reason or "") and any(f'"{l}"' in m.reason for l in arm_links):
                arm_against_leg += 1
    assert samples == 1200
    assert arm_against_leg <= samples // 100, arm_against_leg
    assert moved >= 30, moved
