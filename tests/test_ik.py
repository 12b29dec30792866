"""IK from Python: answers checked with Pinocchio's forward kinematics (written by nobody
here) on the same URDF, typed failures, batch = per-call, and the numerical fallback on
robots whose arms have no closed form (Talos, Unitree G1)."""

from __future__ import annotations

import numpy as np
import pytest

import multiskill as ms

pin = pytest.importorskip("pinocchio", reason="the test extra installs pin")

LIMBS = ("left_arm", "right_arm", "left_leg", "right_leg")
END = {"left_arm": "left_hand", "right_arm": "right_hand", "left_leg": "left_foot", "right_leg": "right_foot"}


def _random_limb_q(h, limb, rng, seed_q=None):
    """A configuration with the limb's joints uniform in their hinge ranges, accepted by
    validity's limit check (ball limits included); the rest at `seed_q` (standing)."""
    lo, hi = h.joint_limits()
    idx = h.limb_joints(limb)
    scene = ms.Scene.empty()
    opts = {k: False for k in ms.Scene.default_options() if isinstance(ms.Scene.default_options()[k], bool)}
    opts["joint_limits"] = True
    base = h.standing() if seed_q is None else seed_q
    for _ in range(1000):
        q = base.copy()
        q[idx] = rng.uniform(np.maximum(lo[idx], -np.pi), np.minimum(hi[idx], np.pi))
        if scene.check(h, q, options=opts).valid:
            return q
    raise AssertionError("no valid random configuration")


def _pin_model(h):
    urdf = ms.models.builtin_urdf_path(h.name) if h.source.startswith("builtin:") else h.urdf_path
    return pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())


def _to_pin(h, model, q):
    qp = pin.neutral(model)
    qp[:7] = q[:7]
    names = h.joint_names
    for jid in range(2, model.njoints):
        qp[model.joints[jid].idx_q] = q[7 + names.index(model.names[jid])]
    return qp


@pytest.mark.parametrize("name", ["human", "hoap3"])
def test_ik_answers_agree_with_pinocchio_fk(name):
    h = ms.Humanoid.builtin(name)
    model = _pin_model(h)
    data = model.createData()
    rng = np.random.default_rng(3)
    for limb in LIMBS:
        info = h.limb_info(limb)
        for _ in range(50):
            q_true = _random_limb_q(h, limb, rng)
            T = h.limb_target(limb, q_true)
            r = h.ik(limb, T, seed_q=_random_limb_q(h, limb, rng))
            assert r.ok, r.reason
            # The end frame as Pinocchio computes it, in the limb's base link frame.
            qp = _to_pin(h, model, r.q_full)
            pin.framesForwardKinematics(model, data, qp)
            base = data.oMf[model.getFrameId(info["base_frame"])]
            ours_world_end = h.fk(r.q_full)[END[limb]]
            ours_world_base = h.fk(r.q_full)[info["base_frame"]]
            np.testing.assert_allclose(ours_world_base[:3, :3], base.rotation, atol=1e-9)
            np.testing.assert_allclose(ours_world_base[:3, 3], base.translation, atol=1e-9)
            reached = np.linalg.inv(ours_world_base) @ ours_world_end
            np.testing.assert_allclose(reached, T, atol=1e-9)
            assert h.mode(r.q_full) is not None
            assert np.allclose(r.q, r.q_full[h.limb_joints(limb)])


def test_results_and_failures_are_typed():
    h = ms.Humanoid.builtin("human")
    q = h.standing()
    T = h.limb_target("right_arm", q)
    far = T.copy()
    far[:3, 3] *= 5.0
    r = h.ik("right_arm", far)
    assert not r and r.kind == "out_of_reach" and r.details["by"] > 0.5 and "out of reach" in r.reason
    np.testing.assert_array_equal(r.q_full, q)  # a failure leaves the seed as it was
    aimed = h.ik("right_arm", far[:3, 3], aim=True)
    assert aimed.ok and aimed.shortfall > 0.5
    # A pose no orbit angle can reach within the limits: the hand turned palm-up behind the back.
    behind = T.copy()
    behind[:3, 3] += [-0.35, 0.0, 0.1]
    behind[:3, :3] = np.diag([1.0, -1.0, -1.0])
    r = h.ik("right_arm", behind)
    assert not r.ok and r.kind in ("no_feasible_orbit", "out_of_reach", "joint_limit")
    if r.kind == "no_feasible_orbit":
        assert h.orbit_intervals("right_arm", behind) == []


def test_fixed_psi_search_and_intervals_agree():
    h = ms.Humanoid.builtin("human")
    rng = np.random.default_rng(8)
    for _ in range(40):
        T = h.limb_target("left_arm", _random_limb_q(h, "left_arm", rng))
        iv = h.orbit_intervals("left_arm", T)
        best = h.ik("left_arm", T, strategy="intervals", preferred_psi=0.3)
        assert best.ok == bool(iv)
        if best.ok:
            assert any(lo - 1e-9 <= best.psi <= hi + 1e-9 for lo, hi in iv)
            inside = [lo <= 0.3 <= hi for lo, hi in iv]
            if any(inside):
                assert best.psi == pytest.approx(0.3)
            fixed = h.ik("left_arm", T, psi=best.psi)
            assert fixed.ok
            np.testing.assert_allclose(h.limb_target("left_arm", fixed.q_full), T, atol=1e-9)
        search = h.ik("left_arm", T, strategy="search", step=0.05)
        if search.ok:
            assert any(lo - 1e-9 <= search.psi <= hi + 1e-9 for lo, hi in iv)


def test_batch_equals_per_call():
    h = ms.Humanoid.builtin("hoap3")
    rng = np.random.default_rng(2)
    targets = np.array([h.limb_target("right_leg", _random_limb_q(h, "right_leg", rng)) for _ in range(30)])
    targets[5, :3, 3] += 1.0  # one out of reach
    ok, Q, reasons = h.ik_batch("right_leg", targets)
    assert ok.shape == (30,) and Q.shape == (30, 6) and len(reasons) == 30
    assert not ok[5] and "out of reach" in reasons[5]
    for i in range(30):
        r = h.ik("right_leg", targets[i])
        assert r.ok == ok[i]
        if r.ok:
            np.testing.assert_array_equal(r.q, Q[i])


def test_bad_arguments_name_themselves():
    h = ms.Humanoid.builtin("human")
    with pytest.raises(ms.InvalidArgumentError, match="limb"):
        h.ik("tail", [0.1, 0.0, 0.0])
    with pytest.raises(ms.InvalidArgumentError, match="target"):
        h.ik("right_arm", np.eye(3))
    with pytest.raises(ms.InvalidArgumentError, match="rigid"):
        h.ik("right_arm", np.full((4, 4), 0.5))
    with pytest.raises(ms.InvalidArgumentError, match="strategy"):
        h.ik("right_arm", [0.1, 0.0, -0.3], strategy="guess")
    with pytest.raises(ms.InvalidArgumentError, match="seed_q"):
        h.ik("right_arm", [0.1, 0.0, -0.3], seed_q=np.zeros(3))
    with pytest.raises(ms.InvalidArgumentError, match="targets"):
        h.ik_batch("right_arm", np.zeros((2, 5)))


@pytest.mark.parametrize("name", ["talos", "g1"])
def test_numeric_fallback_on_non_anthropomorphic_arms(name):
    """Talos's shoulder axes miss by 136 mm and G1's by 7.5 mm: no closed form; the
    damped-least-squares fallback solves FK-made targets, within limits."""
    h = ms.Humanoid.robot(name)
    rng = np.random.default_rng(4)
    for limb in ("left_arm", "right_arm"):
        assert h.limb_info(limb)["ik"] == "numeric"
        n, solved, iterations = 200, 0, []
        for _ in range(n):
            q_true = _random_limb_q(h, limb, rng)
            T = h.limb_target(limb, q_true)
            r = h.ik(limb, T)
            if r.ok:
                solved += 1
                iterations.append(r.iterations)
                np.testing.assert_allclose(h.limb_target(limb, r.q_full), T, atol=1e-8)
            else:
                assert r.kind in ("did_not_converge", "joint_limit")
        print(f"{name} {limb}: solved {solved}/{n}, iterations median {np.median(iterations):.0f}")
        assert solved >= 0.95 * n, f"{name} {limb}: solved only {solved}/{n}"
