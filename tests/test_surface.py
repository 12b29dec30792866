"""The Python surface as users of Pinocchio, viser and OMPL expect it (issue 13, item 7):
one set of skill keys, task defaults as in scenes, velocities and accelerations in
Pinocchio's convention, a viewer that does not block, reasons in words."""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest

import multiskill as ms
from multiskill import _native

from conftest import REPO
from test_cli import run

pin = pytest.importorskip("pinocchio", reason="the test extra installs pin")


@pytest.fixture(scope="module")
def table_plan():
    scene = ms.Scene.load(REPO / "examples" / "table_reach.toml")
    p = ms.plan(scene.load_humanoid(), scene, seed=0)
    assert p.solved
    return p


# --- 1. one set of skill keys ------------------------------------------------------------


def test_plan_and_trajectory_skills_have_the_same_keys(table_plan, tmp_path):
    tr = table_plan.trajectory()
    assert tr.skills == table_plan.skills
    assert {"skill", "param", "start_time", "duration", "length", "mode_before", "mode_after"} <= set(tr.skills[0])
    assert tr.skill_at(table_plan.skills[1]["start_time"]) == 1
    # A plan file (the format is unchanged: files written before load) gives the same keys.
    path = tmp_path / "plan.json"
    table_plan.save(path)
    d = json.loads(path.read_text())
    d["multiskill_version"] = "0.0.1"
    path.write_text(json.dumps(d))
    loaded = ms.Plan.load(path)
    assert loaded.skills == table_plan.skills and loaded.trajectory().skills == loaded.skills


def test_trajectory_reads_the_old_skill_keys(human):
    q = human.standing()
    tr = ms.Trajectory(human, [0.0, 1.0], [q, q], skills=[{"name": "reach", "start": 0.25, "duration": 0.5}])
    assert tr.skills == [{"skill": "reach", "start_time": 0.25, "duration": 0.5, "mode_before": None, "mode_after": None}]
    with pytest.raises(ms.InvalidArgumentError, match=r"skills\[0\]: 'name' .* and 'skill' .* disagree"):
        ms.Trajectory(human, [0.0], [q], skills=[{"name": "reach", "skill": "step", "start_time": 0, "duration": 1}])


# --- 2. task defaults --------------------------------------------------------------------


def test_task_tolerance_defaults_as_in_scenes(tmp_path):
    assert ms.DEFAULT_TOLERANCE == _native.DEFAULT_TOLERANCE == 0.005
    scene = ms.Scene.parse('[humanoid]\nmodel = "human"\n[task]\nhand = "right"\ntarget = [0.4, -0.2, 1.1]\n')
    task = ms.Task(hand="right", target=[0.4, -0.2, 1.1])
    assert task.tolerance == scene.task.tolerance
    assert isinstance(task.target, np.ndarray) and task.target.shape == (3,)
    p = ms.plan(scene.load_humanoid(), scene, task=task, seed=0, time_limit=2.0)
    assert p.task["tolerance"] == ms.DEFAULT_TOLERANCE
    p = ms.plan(scene.load_humanoid(), scene, task={"target": [0.4, -0.2, 1.1]}, seed=0, time_limit=2.0)
    assert p.task["tolerance"] == ms.DEFAULT_TOLERANCE


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(hand="up", target=[0, 0, 1]), "hand"),
        (dict(hand="left", target=[0, 1]), "target"),
        (dict(hand="left", target=[0, 0, float("nan")]), "target"),
        (dict(hand="left", target="far"), "target"),
        (dict(hand="left", target=[0, 0, 1], tolerance=0.0), "tolerance"),
        (dict(hand="left", target=[0, 0, 1], orientation=np.ones((3, 3))), "orientation"),
    ],
)
def test_a_bad_task_names_its_argument(kwargs, argument):
    with pytest.raises(ms.InvalidArgumentError, match=rf"^{argument}:"):
        ms.Task(**kwargs)


# --- 3. velocities and accelerations ------------------------------------------------------


def _pin_model(h):
    model = pin.buildModelFromUrdf(str(ms.models.builtin_urdf_path(h.name)), pin.JointModelFreeFlyer())
    names = h.joint_names
    # Pinocchio orders joints its own way: map ours by name (all of the human's are hinges).
    q_index = np.arange(7)
    v_index = np.arange(6)
    qi, vi = [], []
    for jid in range(2, model.njoints):
        j = model.joints[jid]
        assert j.nq == 1
        k = names.index(model.names[jid])
        qi.append((j.idx_q, 7 + k))
        vi.append((j.idx_v, 6 + k))
    qmap = np.concatenate([q_index, [b for a, b in sorted(qi)]])
    vmap = np.concatenate([v_index, [b for a, b in sorted(vi)]])
    return model, qmap, vmap


def test_velocities_follow_pinocchio(table_plan):
    tr = table_plan.trajectory(fps=60)
    h = tr.humanoid
    model, qmap, vmap = _pin_model(h)
    Q, V, A, T = tr.Q[:, qmap], tr.v[:, vmap], tr.a[:, vmap], tr.times
    assert tr.v.shape == tr.a.shape == (len(tr), h.dof) and len(tr.velocity_names) == h.dof
    assert not tr.v.flags.writeable and not tr.a.flags.writeable
    # At rest at both ends.
    assert not V[0].any() and not V[-1].any() and not A[0].any() and not A[-1].any()
    # Central differences on the group, as Pinocchio's difference defines the tangent.
    dt = T[1] - T[0]
    for k in range(1, len(T) - 1, 7):
        fwd = pin.difference(model, Q[k], Q[k + 1])
        bwd = pin.difference(model, Q[k], Q[k - 1])
        assert np.allclose(V[k], (fwd - bwd) / (2 * dt), atol=1e-9)
    # v integrates back to the next sample, to first order: within ½·|a|·dt² for the largest
    # |a| of the step (Taylor's remainder), and a little for the difference's own error.
    err = np.array([np.linalg.norm(pin.difference(model, pin.integrate(model, Q[k], V[k] * dt), Q[k + 1])) for k in range(len(T) - 1)])
    a_step = np.maximum(np.linalg.norm(A[:-1], axis=1), np.linalg.norm(A[1:], axis=1))
    assert np.all(err <= 0.5 * a_step * dt * dt * 1.2 + 2e-5), float(np.max(err - 0.5 * a_step * dt * dt))
    # ... and to second order with a.
    err2 = [np.linalg.norm(pin.difference(model, pin.integrate(model, Q[k], V[k] * dt + 0.5 * A[k] * dt * dt), Q[k + 1])) for k in range(len(T) - 1)]
    assert max(err2) < 0.1 * max(err) and max(err2) < 1e-3
    # a is the (central) difference of v.
    assert np.allclose(A[1:-1], np.gradient(V, T, axis=0)[1:-1], atol=1e-9)


def test_velocities_converge_with_the_frame_rate(table_plan):
    """First-order integration errors shrink with dt² (the differences are consistent)."""

    def worst(fps):
        tr = table_plan.trajectory(fps=fps)
        model, qmap, vmap = _pin_model(tr.humanoid)
        Q, V = tr.Q[:, qmap], tr.v[:, vmap]
        dt = 1.0 / fps
        return max(np.linalg.norm(pin.difference(model, pin.integrate(model, Q[k], V[k] * dt), Q[k + 1])) for k in range(len(Q) - 1))

    assert worst(240) < 0.35 * worst(120)


def test_root_twist_is_in_the_root_frame(human):
    """A root moving along its own x while yawed 90°: the twist's linear part is along x."""
    q0, q1 = human.standing(), human.standing()
    yaw = np.array([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    q0[3:7] = q1[3:7] = yaw
    q1[1] += 0.2  # world +y is the root's +x
    tr = ms.Trajectory(human, [0.0, 1.0, 2.0], [q0, 0.5 * (q0 + q1), q1])
    assert np.allclose(tr.v[1, :6], [0.1, 0, 0, 0, 0, 0], atol=1e-12)


def test_csv_carries_velocities_on_request(table_plan, tmp_path):
    tr = table_plan.trajectory(fps=30)
    tr.to_csv(tmp_path / "plain.csv")
    assert (tmp_path / "plain.csv").read_text().splitlines()[0].split(",") == tr.column_names
    tr.to_csv(tmp_path / "v.csv", velocities=True)
    header = (tmp_path / "v.csv").read_text().splitlines()[0].split(",")
    n = len(tr.column_names)
    assert header[:n] == tr.column_names
    assert header[n : n + 6] == ["v_x", "v_y", "v_z", "v_rx", "v_ry", "v_rz"] and header[n + tr.humanoid.dof] == "a_x"
    data = np.loadtxt(tmp_path / "v.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, n : n + tr.humanoid.dof], tr.v) and np.array_equal(data[:, n + tr.humanoid.dof :], tr.a)
    back = ms.Trajectory.from_csv(tr.humanoid, tmp_path / "v.csv")
    assert np.array_equal(back.times, tr.times)
    # a group of columns comes whole
    lines = (tmp_path / "v.csv").read_text().splitlines()
    cut = [",".join(line.split(",")[:-1]) for line in lines]
    (tmp_path / "cut.csv").write_text("\n".join(cut) + "\n")
    with pytest.raises(ms.ParseError, match="a_ columns come all or none"):
        ms.Trajectory.from_csv(tr.humanoid, tmp_path / "cut.csv")


def test_cli_exports_velocities(table_plan, tmp_path):
    table_plan.save(tmp_path / "plan.json")
    p = run("export", str(tmp_path / "plan.json"), "--csv", str(tmp_path / "out.csv"), "--velocities")
    assert p.returncode == 0, p.stderr
    assert "v_rz" in (tmp_path / "out.csv").read_text().splitlines()[0]
    p = run("export", str(tmp_path / "plan.json"), "--bvh", str(tmp_path / "out.bvh"), "--velocities")
    assert p.returncode == 2 and "--velocities is for --csv" in p.stderr


# --- 4. the viewer does not block ---------------------------------------------------------


def test_show_returns_a_running_viewer_on_a_free_port(table_plan):
    pytest.importorskip("viser")
    t0 = time.monotonic()
    a = table_plan.show()
    b = table_plan.show()
    try:
        assert time.monotonic() - t0 < 60  # returned: not blocking
        assert a.port > 0 and b.port > 0 and a.port != b.port
        assert a.url.endswith(f":{a.port}") and not a.closed
        assert ("rrt" in a._trees) == bool(len(table_plan.rrt_edges))
    finally:
        a.close()
        b.stop()  # viser's name
    assert a.closed and b.closed


@pytest.mark.parametrize("port", [-1, 70000, 1.5, "8080", True])
def test_show_names_a_bad_port(table_plan, port):
    pytest.importorskip("viser")
    with pytest.raises(ms.InvalidArgumentError, match=r"^port:"):
        table_plan.show(port=port)


# --- 5. reasons are sentences, not Rust ---------------------------------------------------

#: Variant names of the core's failure enums, and what Rust's Debug output looks like.
_RUST = re.compile(
    r"[{}]|\.\.|\bSome\(|\b[A-Z][a-z]+[A-Z]\w*|\b(Hinge|Swing|Twist|Limit|Ik|Invalid|Discontinuous|Unsupported|Skill)\b\s*[({]"
)


def _assert_human(texts, what):
    texts = [t for t in texts if t]
    assert texts, f"no {what} reasons were produced"
    for t in texts:
        assert not _RUST.search(t), f"{what}: {t!r}"


def _wild(h, rng, q0, spread=1.0):
    lo, hi = h.joint_limits()
    q = q0.copy()
    q[7:] = rng.uniform(lo[7:] - spread, hi[7:] + spread)
    return q


@pytest.mark.parametrize("model", ["human", "hoap3"])
def test_validity_reasons_read_as_sentences(model):
    h = ms.Humanoid.builtin(model)
    scene = ms.Scene.load(REPO / "examples" / ("table_reach.toml" if model == "human" else "hoap3_box.toml"))
    rng = np.random.default_rng(13)
    q0 = scene.start(h)
    Q = []
    for i in range(400):
        q = _wild(h, rng, q0, spread=rng.choice([0.0, 0.3, 1.0]))
        if i % 5 == 0:
            q[:3] += rng.normal(scale=0.3, size=3)
        if i % 17 == 0:
            q[3:7] *= 1.5  # not unit
        if i % 19 == 0:
            q[7 + i % (h.nq - 7)] = np.nan
        Q.append(q)
    b = scene.check_batch(h, np.array(Q))
    _assert_human(b.reasons, "check_batch")
    kinds = {k for k in b.kinds if k}
    assert {"joint_limit", "not_finite", "root_not_unit"} <= kinds
    _assert_human([scene.check(h, q).reason for q in Q[:60]], "check")
    _assert_human([str(scene.check(h, q).to_dict()["reason"]) for q in Q[:20]], "to_dict")


@pytest.mark.parametrize("model", ["human", "hoap3"])
def test_ik_reasons_read_as_sentences(model):
    h = ms.Humanoid.builtin(model)
    rng = np.random.default_rng(7)
    q0 = h.standing()
    reasons, kinds = [], set()
    for limb in ("right_arm", "left_arm", "right_leg", "left_leg"):
        for _ in range(60):
            q = _wild(h, rng, q0)
            target = h.limb_target(limb, q)
            far = target.copy()
            far[:3, 3] *= 5.0
            for r in (h.ik(limb, target, psi=float(rng.uniform(-3, 3))) if model == "human" else h.ik(limb, target), h.ik(limb, target, strategy="search"), h.ik(limb, far)):
                if not r.ok:
                    reasons.append(r.reason)
                    kinds.add(r.kind)
                    assert repr(r).startswith("IkResult(ok=False, reason=")
    # The limit path is the one that printed Debug text before.
    assert "joint_limit" in kinds and "out_of_reach" in kinds
    _assert_human(reasons, f"{model} IK")
    ok, _, batch = h.ik_batch("right_arm", np.array([h.limb_target("right_arm", _wild(h, rng, q0)) for _ in range(50)]))
    _assert_human(batch, "ik_batch")


@pytest.mark.parametrize("scene_file", ["table_reach.toml", "hoap3_box.toml"])
def test_motion_reasons_read_as_sentences(scene_file):
    scene = ms.Scene.load(REPO / "examples" / scene_file)
    h = scene.load_humanoid()
    size = h.fk(h.standing())["right_hand"][2, 3]  # the hand's height: the body's scale
    rng = np.random.default_rng(3)
    q0 = scene.start(h)
    d = h.fk(q0)["right_foot"][:3, 3] - q0[:3]  # over the right foot: the left one is free to step
    bal = ms.skills.Balance().instantiate(h, scene, q0, [-0.01, d[0], 1.05 * d[1], 0.0, 0.0, 0.0])
    assert bal.valid and bal.end_mode == "fsff"
    one_foot = bal.eval(1.0)
    reasons, kinds = [], set()

    def look(m):
        if not m.valid:
            reasons.append(m.reason)
            kinds.add(m.kind)
            if not m.produced:
                with pytest.raises(ms.InvalidArgumentError) as e:
                    m.eval(0.5)
                reasons.append(str(e.value))

    for _ in range(150):
        pose = np.eye(4)
        pose[:3, :3] = h.fk(_wild(h, rng, q0))["right_hand"][:3, :3]
        pose[:3, 3] = q0[:3] + size * rng.uniform([-0.2, -0.8, 0.3], [0.8, 0.2, 1.4])
        look(ms.skills.Reach(hand="right").instantiate(h, scene, q0, pose))
        look(ms.skills.Reach(hand="left").instantiate(h, scene, q0, pose[:3, 3] + size * rng.normal(scale=0.5, size=3)))
        look(ms.skills.Balance().instantiate(h, scene, q0, rng.uniform(-0.6, 0.6, 6) * [0.5 * size, size, size, 1, 1, 1]))
        look(ms.skills.Step().instantiate(h, scene, q0, [0.2, 0.2, 0.0]))  # no free foot
        look(ms.skills.Step().instantiate(h, scene, one_foot, size * rng.uniform([-0.5, 0.0, -1.0], [0.6, 0.5, 1.0])))
    assert {"not_produced", "ik"} & kinds and len(kinds) >= 3, kinds
    if h.name == "hoap3":  # its closed-form limbs report the limit broken: once Debug text
        assert any("breaks a limit" in r for r in reasons)
    _assert_human(reasons, "motion")


def test_plan_reasons_read_as_sentences(table_plan):
    blocked = ms.Scene.parse(
        '[humanoid]\nmodel = "human"\n[[obstacle]]\nname = "block"\nshape = "box"\nposition = [0.0, 0.0, 1.0]\nsize = [0.5, 0.5, 0.5]\n'
        '[task]\nhand = "right"\ntarget = [0.5, 0.0, 1.0]\n'
    )
    p = ms.plan(blocked.load_humanoid(), blocked, seed=0, time_limit=1.0)
    assert p.status == "infeasible_start"
    _assert_human([p._data["start_reason"]], "start_reason")
    # a loaded plan re-checked in a scene it collides with says where, in words
    shelf = ms.Scene.parse(
        '[humanoid]\nmodel = "human"\n[[obstacle]]\nname = "wall"\nshape = "box"\nposition = [0.6, 0.0, 1.0]\nsize = [0.1, 2.0, 2.0]\n'
    )
    loaded = ms.Plan(table_plan.to_dict(), table_plan.humanoid, shelf)
    _assert_human([loaded.recheck()], "recheck")
