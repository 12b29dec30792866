"""Plans checked in physics (multiskill.physics, MuJoCo): the generated MJCF against our model
and Pinocchio, standing still, falling when unbalanced, the dynamic residual of a plan played
too fast, the gate, the CLI. MuJoCo and Pinocchio are written by nobody here."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import multiskill as ms
from multiskill.errors import MissingPackageError

mujoco = pytest.importorskip("mujoco", reason="the physics extra installs mujoco (CI installs it)")

from multiskill.physics import Sim, quasi_static, simulate  # noqa: E402
from multiskill.physics._sim import q_to_mujoco  # noqa: E402
from multiskill.physics.quasistatic import RESIDUAL_LIMIT, check  # noqa: E402
from multiskill.physics.replay import replay  # noqa: E402

MODELS = ["human", "hoap3", "romeo", "jvrc1", "gr2t2", "talos", "g1"]
_cache = {}


def _model(name):
    if name not in _cache:
        _cache[name] = ms.Humanoid.builtin(name) if name in ("human", "hoap3") else ms.Humanoid.robot(name)
    return _cache[name]


def _sim(name):
    key = ("sim", name)
    if key not in _cache:
        _cache[key] = Sim(_model(name))
    return _cache[key]


def _random_q(h, rng):
    lo, hi = h.joint_limits()
    q = h.standing().copy()
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(np.maximum(lo[7:], -np.pi), np.minimum(hi[7:], np.pi))
    return q


def test_missing_mujoco_names_the_extra(monkeypatch):
    from multiskill.physics._sim import import_mujoco

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(MissingPackageError, match=r"multiskill\[physics\]") as e:
        import_mujoco()
    assert e.value.package == "mujoco"


@pytest.mark.parametrize("name", MODELS)
def test_mjcf_masses_com_poses_and_limits_agree_with_ours(name):
    h, sim = _model(name), _sim(name)
    m, d = sim.model, mujoco.MjData(sim.model)
    bodies = h.bodies()
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b["name"]) for b in bodies]
    # Masses body by body (a massless body of ours carries 1e-12 kg, MuJoCo needs some).
    for b, i in zip(bodies, ids):
        assert abs(m.body_mass[i] - b["mass"]) <= 1e-9, b["name"]
        if b["mass"] > 0:
            assert np.allclose(m.body_ipos[i], b["com"], atol=1e-9, rtol=0), b["name"]
    assert abs(m.body_subtreemass[ids[0]] - h.total_mass) <= 1e-9
    # Joint limits.
    lo, hi = h.joint_limits()
    for k, jn in enumerate(h.joint_names):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)
        assert np.allclose(m.jnt_range[j], [lo[7 + k], hi[7 + k]], atol=1e-12, rtol=0), jn
    # Whole-body COM and every body's pose on random configurations.
    rng = np.random.default_rng(17)
    for _ in range(20):
        q = _random_q(h, rng)
        d.qpos[:] = q_to_mujoco(q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        assert np.linalg.norm(d.subtree_com[ids[0]] - h.com(q)) <= 1e-9
        poses = h.fk(q)
        for b, i in zip(bodies, ids):
            T = poses[b["name"]]
            assert np.linalg.norm(d.xpos[i] - T[:3, 3]) <= 1e-9
            assert np.linalg.norm(d.xmat[i].reshape(3, 3) - T[:3, :3]) <= 1e-9


@pytest.mark.parametrize("name", ["human", "hoap3", "romeo", "jvrc1"])
def test_merged_inertias_match_pinocchio(name):
    """The core's merged masses, COMs and inertias (fixed links folded into their moving
    body) against Pinocchio's, which merges them the same way on reading the URDF."""
    pin = pytest.importorskip("pinocchio")
    h = _model(name)
    urdf = ms.models.builtin_urdf_path(name) if name in ("human", "hoap3") else ms.robots.urdf_path(name)
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    by_joint = {b["joint"]["name"]: b for b in h.bodies()[1:]}
    for jid in range(1, model.njoints):
        inertia = model.inertias[jid]
        b = h.bodies()[0] if jid == 1 else by_joint[model.names[jid]]
        assert abs(inertia.mass - b["mass"]) <= 1e-9 * max(1.0, b["mass"]), model.names[jid]
        if b["mass"] > 0:
            assert np.allclose(inertia.lever, b["com"], atol=1e-9, rtol=0), model.names[jid]
            assert np.allclose(inertia.inertia, b["inertia"], atol=1e-9, rtol=0), model.names[jid]


@pytest.mark.parametrize("name", MODELS)
def test_standing_still_for_10_s_stays_up_with_zero_base_residual(name):
    h, sim = _model(name), _sim(name)
    q0 = h.standing()
    traj = ms.Trajectory(h, [0.0, 10.0], [q0, q0])
    qs = check(sim, traj.sample(2.0))
    assert qs.passes_static and qs.passes_dynamic
    assert np.max(qs.residual_force) <= 1e-5 and np.max(qs.residual_torque) <= 1e-5
    # On two feet too, the centre of pressure of each loaded sole (of the least-force split)
    # is reported, and lies inside its sole.
    assert np.all(np.isfinite(qs.cop_margin)) and np.all((qs.cop_margin >= 0) & (qs.cop_margin <= 1))
    r = replay(sim, traj)
    assert not r.fell
    assert r.max_com_error <= 0.002 * sim.leg_length  # 2 mm for the human
    assert max(r.foot_slip.values()) <= 1e-3


def _lean(h, degrees):
    """Standing, then both ankles' pitch joints turned by `degrees` (the body a rigid lean on
    its flat feet): the root placed so that the left foot stays where it stood."""
    q0 = h.standing()
    q = q0.copy()
    turned = 0
    for leg in ("left_leg", "right_leg"):
        idx = h.limb_joints(leg)
        T0 = h.fk(q0)
        # The leg's last joint whose axis is lateral (world y at the standing pose): the
        # ankle's pitch, whatever the model names it.
        bodies = h.bodies()
        for k in reversed(idx):
            b = bodies[k - 7 + 1]
            axis = T0[b["name"]][:3, :3] @ b["joint"]["axis"]
            if abs(axis[1]) > 0.99:
                q[k] = q0[k] + np.sign(axis[1]) * np.radians(degrees)
                turned += 1
                break
    assert turned == 2
    # Root such that the left foot's pose is that of the standing pose.
    from multiskill.physics._sim import _rotation

    foot0 = h.frame_pose("left_foot", q0)
    q_id = q.copy()
    q_id[:7] = [0, 0, 0, 0, 0, 0, 1]
    T_root_foot = h.frame_pose("left_foot", q_id)
    T_root = foot0 @ np.linalg.inv(T_root_foot)
    q[:3] = T_root[:3, 3]
    R = T_root[:3, :3]
    w = np.sqrt(max(1e-300, 1 + np.trace(R))) / 2
    q[3:7] = [(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w]
    assert np.allclose(_rotation(q[3:7]), R, atol=1e-9)
    return q


@pytest.mark.parametrize("name", ["human", "hoap3", "jvrc1"])
@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["forward", "backward"])
def test_an_unbalanced_sequence_falls_and_is_reported(name, direction):
    h, sim = _model(name), _sim(name)
    # Lean twice the angle that brings the COM over the sole's edge: outside the support.
    half = 0.5 * h.limb_info("left_leg")["sole_size"][0]
    degrees = direction * 2.0 * np.degrees(np.arctan2(half, sim.com_height))
    q1 = _lean(h, degrees)
    _, inside = ms.Scene.empty().support_polygon(h, q1, mode="ssff")
    assert inside < 0, "the test's premise: the COM is outside the support polygon"
    traj = ms.Trajectory(h, [0.0, 1.0], [h.standing(), q1])
    qs = check(sim, traj.sample(20.0))
    assert not qs.passes_static
    assert qs.residual_torque[-1] > RESIDUAL_LIMIT and qs.max_speedup[-1] == 0.0
    r = replay(sim, traj)
    assert r.fell and r.fall_time is not None


@pytest.mark.parametrize("scene,seed", [("hoap3_marker.toml", 0), ("hoap3_marker.toml", 1), ("human_marker.toml", 0), ("hoap3_box.toml", 2)])
def test_a_plan_ten_times_too_fast_is_flagged_by_the_dynamic_residual(scene, seed):
    s = _scene(scene)
    h = _model(s.placement["model"].get("builtin") or s.placement["model"]["name"])
    p = ms.plan(h, s, seed=seed, time_limit=20.0)
    assert p.solved
    sim = Sim(h, s)
    own = quasi_static(p, sim=sim)
    assert own.passes_static
    fast = quasi_static(p, slowdown=0.1, sim=sim)
    assert fast.passes_static  # the same postures
    assert not fast.passes_dynamic
    assert max(fast.dynamic_residual_force.max(), fast.dynamic_residual_torque.max()) > RESIDUAL_LIMIT
    # The speed limit is consistent: the 10x faster plan's limit is a tenth of the plan's.
    assert fast.speed_limit == pytest.approx(own.speed_limit * 0.1, rel=0.05)


def _scene(name):
    from pathlib import Path

    return ms.Scene.load(Path(__file__).resolve().parent.parent / "examples" / name)


def test_auto_slowdown_and_the_gate_make_a_fast_plan_pass():
    s = _scene("human_marker.toml")
    h = _model("human")
    p = ms.plan(h, s, seed=0)
    fast = p.slowed(0.25)  # four times faster than planned
    assert fast.duration == pytest.approx(0.25 * p.duration)
    rep = simulate(fast, auto_slowdown=True, replay_plan=False)
    assert rep.quasi_static.passes_dynamic and rep.slowdown > 1.0 and rep.tried[0] == 1.0
    gated = ms.plan(h, s, seed=0, physics="slow")
    assert gated.physics["passes"] is True
    assert gated.time_scale == pytest.approx(gated.physics["slowdown"])
    # A slowed plan's trajectory is the same motion on a stretched clock.
    k = 1.7
    a, b = p.trajectory(30.0 * k), p.slowed(k).trajectory(30.0)
    assert np.allclose(b.times, k * a.times, atol=1e-12) and np.array_equal(b.Q, a.Q)
    assert np.allclose(b.v, a.v / k, atol=1e-9) and np.allclose(b.a, a.a / k**2, atol=1e-9)


def test_simulate_report_numbers_and_json():
    s = _scene("hoap3_marker.toml")
    h = _model("hoap3")
    p = ms.plan(h, s, seed=0)
    rep = simulate(p)
    d = json.loads(rep.to_json())
    summ = d["summary"]
    for k in ("worst_residual_force", "friction_margin", "speed_limit", "fell", "foot_slip", "hand_error_end", "max_com_error", "realtime_factor"):
        assert k in summ
    assert len(d["quasi_static"]["times"]) == len(d["quasi_static"]["residual_force"]) > 10
    assert len(d["replay"]["q"][0]) == h.nq
    with pytest.raises(ms.InvalidArgumentError, match="slowdown"):
        simulate(p, slowdown=0.0)


def test_the_viewer_plays_the_simulated_motion_beside_the_planned_one():
    pytest.importorskip("viser")
    s = _scene("hoap3_marker.toml")
    h = _model("hoap3")
    p = ms.plan(h, s, seed=0)
    rep = simulate(p, slowdown=2.0)
    v = rep.show(p)
    try:
        times, Q, nodes = v._ghosts["simulated"]
        # On the plan's clock: the replay ran 2x slower, so its times are halved.
        np.testing.assert_allclose(times, np.asarray(rep.replay.times) / 2.0)
        for t in (0.3 * p.duration, 0.8 * p.duration):
            v.set_time(t)
            k = int(np.searchsorted(times, t, side="right") - 1)
            want = h.fk_batch(Q[k][None], frames=v._m.bodies)[0]
            got = np.array([node.position for node in nodes])
            np.testing.assert_allclose(got, want[:, :3, 3], atol=1e-9)
            # The main body shows the plan at t, not the replay.
            main = np.array([node.position for node in v._body_nodes])
            np.testing.assert_allclose(main, h.fk_batch(p.trajectory(fps=60).at(t)[None], frames=v._m.bodies)[0][:, :3, 3], atol=1e-9)
        with pytest.raises(ms.InvalidArgumentError, match="ghost"):
            v.add_ghost("bad", [0.0, 1.0], Q[:1])
    finally:
        v.close()
    with pytest.raises(ms.InvalidArgumentError, match="no replay"):
        simulate(p, replay_plan=False).show(p)


def test_cli_simulate(tmp_path):
    s = _scene("hoap3_marker.toml")
    p = ms.plan(_model("hoap3"), s, seed=0)
    path = tmp_path / "plan.json"
    p.save(path)
    run = lambda *a: subprocess.run([sys.executable, "-m", "multiskill", "simulate", str(path), *a], capture_output=True, text=True)  # noqa: E731
    r = run("--json", "--no-replay")
    assert r.returncode in (0, 1), r.stderr
    d = json.loads(r.stdout)
    assert (r.returncode == 0) == d["summary"]["passes"]
    r = run("--slowdown", "0.05", "--no-replay")
    assert r.returncode == 1 and "passes_dynamic" in r.stdout
    r = run("--slowdown", "-1")
    assert r.returncode == 2 and "--slowdown" in r.stderr
    r = run("--view", "--no-replay")
    assert r.returncode == 2 and "--view" in r.stderr


def _zmp_outside(h, sim, plan, skill="walk", fps=100):
    """Per sample of the plan's first `skill` motion: how far (m) the zero-moment point of
    MuJoCo's inverse dynamics at the plan's own timing (the free joint's wrench, which the
    floor must supply) lies outside the convex hull of the soles on the floor (negative
    inside); and the same for the centre of mass's projection (static balance)."""
    tr = plan.trajectory(fps)
    Q, V, A = tr.Q, tr.v, tr.a
    m = next(k for k in plan.skills if k["skill"] == skill)
    legs = [h.limb_info(l) for l in ("left_leg", "right_leg")]

    def outside(poly, p):
        n = len(poly)
        return max(np.dot(p - poly[i], np.array([poly[(i + 1) % n][1] - poly[i][1], poly[i][0] - poly[(i + 1) % n][0]]) / np.linalg.norm(poly[(i + 1) % n] - poly[i])) for i in range(n))

    def hull(pts):
        pts = sorted(map(tuple, pts))
        cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])  # noqa: E731
        lo, up = [], []
        for p in pts:
            while len(lo) >= 2 and cross(lo[-2], lo[-1], p) <= 0:
                lo.pop()
            lo.append(p)
        for p in reversed(pts):
            while len(up) >= 2 and cross(up[-2], up[-1], p) <= 0:
                up.pop()
            up.append(p)
        return np.array(lo[:-1] + up[:-1])

    zmp_out, com_out = [], []
    for i in range(int(m["start_time"] * fps) + 1, int((m["start_time"] + m["duration"]) * fps) - 1):
        q = Q[i]
        w = sim.base_wrench(q, V[i], A[i])
        force = w[:3]
        x, y, z, s = q[3:7]
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * s), 2 * (x * z + y * s)], [2 * (x * y + z * s), 1 - 2 * (x * x + z * z), 2 * (y * z - x * s)], [2 * (x * z - y * s), 2 * (y * z + x * s), 1 - 2 * (x * x + y * y)]])
        torque = rot @ w[3:]  # the free joint's torque is in the root's frame, about its origin
        r = q[:3]
        zmp = np.array([r[0] - (torque[1] + r[2] * force[0]) / force[2], r[1] + (torque[0] - r[2] * force[1]) / force[2]])
        corners = []
        for leg in legs:
            T = h.frame_pose(leg["end_frame"], q)
            if T[2, 3] > 0.001:
                continue
            hx, hy = np.asarray(leg["sole_size"][:2]) / 2
            corners += [(T @ np.array([sx * hx, sy * hy, 0.0, 1.0]))[:2] for sx in (1, -1) for sy in (1, -1)]
        poly = hull(corners)
        zmp_out.append(outside(poly, zmp))
        com_out.append(outside(poly, np.asarray(h.com(q))[:2]))
    return np.array(zmp_out), np.array(com_out)


@pytest.mark.parametrize(
    "name, long_steps, static_too_fast",
    [("human_pillar", False, True), ("human_behind", False, True), ("human_corridor", True, True), ("hoap3_pillar", False, False)],
)
def test_the_dynamic_walk_is_balanced_in_mujocos_dynamics_where_the_static_one_is_not(name, long_steps, static_too_fast):
    # MuJoCo's inverse dynamics of the walk at its own timing: the zero-moment point of the
    # wrench the floor must supply. In the dynamic gait it stays inside the soles' hull
    # throughout, at least 5 mm from its edge (1 cm measured on every shipped human walk:
    # docs/walking.md), in a turn on the spot (human_behind) and in the longer steps
    # (long_steps) too, while the centre of mass leaves it (the body is balanced by its
    # acceleration). The static gait at its own timing (each weight shift and step at its own
    # speed) has it outside for the human: statically balanced, it is dynamically too fast
    # (hoap3's is not: slower for its size, it stays inside).
    from pathlib import Path

    scene = ms.Scene.load(Path(__file__).resolve().parent.parent / "examples" / "walking" / f"{name}.toml")
    h = scene.load_humanoid()
    sim = Sim(h)
    for seed in (0, 1):
        dynamic = ms.plan(h, scene, seed=seed, time_limit=10, long_steps=long_steps)
        static = ms.plan(h, scene, seed=seed, time_limit=10, dynamic_gait=False)
        assert dynamic.solved and static.solved
        walk = next(k for k in dynamic.quality()["steps"] if k["skill"] == "walk")
        assert walk["step_period_s"] < 1.0, (seed, walk)  # the dynamic gait's, not the static fallback's
        zd, cd = _zmp_outside(h, sim, dynamic)
        zs, _ = _zmp_outside(h, sim, static)
        assert (cd > 0).mean() > 0.05, (seed, (cd > 0).mean())
        assert zd.max() < -0.005, (seed, (zd > 0).mean(), zd.max())
        if static_too_fast:
            assert (zs > 0).mean() > 0.01 and zs.max() > 0.02, (seed, (zs > 0).mean(), zs.max())
        else:
            assert zs.max() < 0.0, (seed, zs.max())
