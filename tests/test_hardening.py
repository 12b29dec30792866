"""Issue #19 (hardening): each input that hung, crashed the process or escaped as a raw
Python exception, now a :class:`multiskill.MultiskillError` naming the bad field (CLI: exit
2), or handled. Every hang is run in a subprocess with a timeout, so that a regression fails
instead of stalling the suite."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

MODELS = Path(ms.__file__).parent / "models"
REPO = Path(__file__).resolve().parent.parent


def run_isolated(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter: a crash is a return code, a hang a timeout."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def solved(human, reach_scene):
    p = ms.plan(human, reach_scene, seed=0, time_limit=20)
    assert p.solved
    return p


# --- 1. hangs ----------------------------------------------------------------------------


def test_huge_joint_limit_is_refused_instead_of_hanging(tmp_path):
    urdf = (MODELS / "hoap3.urdf").read_text()
    at = urdf.index('upper="') + len('upper="')
    urdf = urdf[:at] + "1e308" + urdf[urdf.index('"', at):]
    (tmp_path / "hoap3.urdf").write_text(urdf)
    with pytest.raises(ms.ParseError, match=r"hoap3\.urdf.*limit\.upper"):
        ms.Humanoid.from_urdf(tmp_path / "hoap3.urdf", limbs=MODELS / "hoap3.limbs.toml")


def test_huge_end_offset_is_refused_instead_of_hanging(tmp_path):
    limbs = (MODELS / "hoap3.limbs.toml").read_text().replace("end_offset_xyz = [0.0, 0.0, -0.035]", "end_offset_xyz = [-1e20, 0, -0.035]", 1)
    (tmp_path / "h.limbs.toml").write_text(limbs)
    with pytest.raises(ms.ParseError, match=r"h\.limbs\.toml.*end_offset_xyz"):
        ms.Humanoid.from_urdf(MODELS / "hoap3.urdf", limbs=tmp_path / "h.limbs.toml")


@pytest.mark.parametrize("res", [0.0, 1e-12, float("nan"), -1.0])
def test_recheck_resolution_out_of_range_is_refused(solved, res):
    with pytest.raises(ms.InvalidArgumentError, match="resolution"):
        solved.recheck(resolution_m=res)


@pytest.mark.parametrize("n", [10**12, -1, 1.5, True, "3"])
def test_skill_sample_count_out_of_range_is_refused(human, reach_scene, n):
    with pytest.raises(ms.InvalidArgumentError, match="^n: "):
        ms.skills.Balance().sample(human, reach_scene, human.standing(), n=n)


# --- 2. process crashes -----------------------------------------------------------------


def test_a_chain_of_twenty_thousand_links_does_not_crash_the_interpreter(tmp_path):
    urdf = (MODELS / "hoap3.urdf").read_text()
    links, parent = [], "pelvis"
    for i in range(20_000):
        links.append(f'<link name="x{i}"/><joint name="xj{i}" type="fixed"><parent link="{parent}"/><child link="x{i}"/></joint>')
        parent = f"x{i}"
    (tmp_path / "long.urdf").write_text(urdf.replace("</robot>", "\n".join(links) + "</robot>"))
    r = run_isolated(
        f"import multiskill as ms; h = ms.Humanoid.from_urdf({str(tmp_path / 'long.urdf')!r}, limbs={str(MODELS / 'hoap3.limbs.toml')!r}); print(h.nq)"
    )
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("fps", [1e12, 0, -1, float("nan"), float("inf"), "60", True])
def test_trajectory_fps_out_of_range_is_refused(solved, fps):
    with pytest.raises(ms.InvalidArgumentError, match="fps"):
        solved.trajectory(fps=fps)


def test_cli_fps_out_of_range_exits_2_before_planning(reach_scene_path, tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "multiskill.cli", "plan", str(reach_scene_path), "--fps", "1e12", "--out", str(tmp_path / "p.json")],
        capture_output=True, text=True, timeout=60,
    )
    assert r.returncode == 2, r.stderr
    assert "fps" in r.stderr and "Traceback" not in r.stderr


# --- 3. panics ----------------------------------------------------------------------------


def test_time_limit_beyond_any_duration_is_no_limit(human, reach_scene):
    p = ms.plan(human, reach_scene, seed=0, time_limit=1e308, settings={"max_expansions": 3})
    assert p.status in ("solved", "expansion_limit")


def test_huge_sole_is_refused(tmp_path):
    limbs = (MODELS / "hoap3.limbs.toml").read_text().replace("sole_size = [0.130, 0.075]", "sole_size = [1e308, 1e308]", 1)
    (tmp_path / "h.limbs.toml").write_text(limbs)
    with pytest.raises(ms.ParseError, match="sole_size"):
        ms.Humanoid.from_urdf(MODELS / "hoap3.urdf", limbs=tmp_path / "h.limbs.toml")


# --- 5. raw exceptions ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "task, field",
    [
        ({"target": ["a", "b", "c"]}, "task.target"),
        ({"tolerance": "x"}, "task.tolerance"),
        ({"tolerance": 0}, "tolerance"),
        ({"tolerance": -1}, "tolerance"),
        ({"tolerance": float("nan")}, "tolerance"),
        ({"tolerance": float("inf")}, "tolerance"),
        ({"hand": 5}, "task.hand"),
    ],
)
def test_bad_task_fields_are_named(human, reach_scene, task, field):
    with pytest.raises(ms.InvalidArgumentError, match=f"^{field}"):
        ms.plan(human, reach_scene, task=task, time_limit=1)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, None, "1"])
def test_bad_seed_is_named(human, reach_scene, seed):
    with pytest.raises(ms.InvalidArgumentError, match="seed"):
        ms.plan(human, reach_scene, seed=seed, time_limit=1)


def test_bad_time_limit_is_named(human, reach_scene):
    with pytest.raises(ms.InvalidArgumentError, match="time_limit"):
        ms.plan(human, reach_scene, time_limit="1")


def test_cli_negative_seed_exits_2(reach_scene_path):
    r = subprocess.run([sys.executable, "-m", "multiskill.cli", "plan", str(reach_scene_path), "--seed", "-1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "seed" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: ms.Scene.parse(None), "text"),
        (lambda: ms.Scene.parse(b"name = 'x'"), "text"),
        (lambda: ms.Scene.parse('name = "\ud800"'), "text"),
        (lambda: ms.Scene.load(5), "path"),
    ],
)
def test_bad_scene_arguments_are_named(call, field):
    with pytest.raises(ms.InvalidArgumentError, match=f"^{field}: "):
        call()


def test_fk_batch_frames_as_a_str_is_refused(human):
    with pytest.raises(ms.InvalidArgumentError, match="frames"):
        human.fk_batch(np.array([human.standing()]), frames="right_hand")


# --- 6./8. validation and consistency ---------------------------------------------------------


@pytest.mark.parametrize("fn", ["fk", "com"])
def test_kinematics_refuse_a_non_unit_quaternion_as_mode_does(human, fn):
    q = human.standing()
    q[3:7] *= 2
    with pytest.raises(ms.InvalidArgumentError, match="norm"):
        getattr(human, fn)(q)
    with pytest.raises(ms.MultiskillError):
        human.mode(q)


@pytest.mark.parametrize("dtype", [complex, bool])
def test_complex_and_bool_configurations_are_refused(human, dtype):
    with pytest.raises(ms.InvalidArgumentError, match="real numbers"):
        human.fk(human.standing().astype(dtype))


@pytest.mark.parametrize("w", [float("nan"), float("inf"), -1.0])
@pytest.mark.parametrize("name", ["w_g", "w_e", "w_skill"])
def test_cost_weights_out_of_range_are_refused(human, reach_scene, name, w):
    with pytest.raises(ms.InvalidArgumentError, match=name):
        ms.plan(human, reach_scene, time_limit=1, settings={name: w})


def test_k1_true_is_refused(human, reach_scene):
    with pytest.raises(ms.InvalidArgumentError, match="k1"):
        ms.plan(human, reach_scene, time_limit=1, settings={"k1": True})


# --- plan files ---------------------------------------------------------------------------


def _mutated(tmp_path: Path, solved, change) -> Path:
    d = copy.deepcopy(solved.to_dict())
    change(d)
    p = tmp_path / "plan.json"
    p.write_text(json.dumps(d))
    return p


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda d: d["trajectory"].update(times=5, q=5), "trajectory.times"),
        (lambda d: d["model"].update(source=5), "model.source"),
        (lambda d: d["model"].update(source=None), "model.source"),
        (lambda d: d.update(status="bogus"), "status"),
        (lambda d: d["model"].update(joint_names=d["model"]["joint_names"][:-1]), "model.joint_names"),
        (lambda d: d["trajectory"].update(fps=0), "trajectory.fps"),
        (lambda d: d["trajectory"].update(fps=-1), "trajectory.fps"),
        (lambda d: d["trajectory"].update(fps="60"), "trajectory.fps"),
        (lambda d: d["trajectory"].update(times=d["trajectory"]["times"][:1], q=d["trajectory"]["q"][:1]), "trajectory.times"),
    ],
)
def test_bad_plan_file_fields_are_named_with_the_path(tmp_path, solved, change, field):
    p = _mutated(tmp_path, solved, change)
    with pytest.raises(ms.ParseError) as e:
        ms.Plan.load(p)
    assert str(p) in str(e.value) and field in str(e.value), e.value


def test_plan_file_nan_fps_is_refused(tmp_path, solved):
    d = solved.to_dict()
    text = json.dumps(d).replace('"fps": 60.0', '"fps": NaN').replace('"fps": 60', '"fps": NaN')
    p = tmp_path / "plan.json"
    p.write_text(text)
    with pytest.raises(ms.ParseError, match="trajectory.fps"):
        ms.Plan.load(p)


def test_plan_file_not_utf8_names_line_and_byte(tmp_path, solved):
    p = tmp_path / "plan.json"
    p.write_bytes(b'{\n"format": "\xff"}')
    with pytest.raises(ms.ParseError, match=r"line 2.*byte 13"):
        ms.Plan.load(p)


def test_a_saved_plan_still_loads(tmp_path, solved):
    p = tmp_path / "plan.json"
    solved.save(p)
    assert ms.Plan.load(p).status == "solved"


def test_cli_show_of_a_non_utf8_plan_exits_2(tmp_path):
    p = tmp_path / "plan.json"
    p.write_bytes(b"\xff\xfe")
    r = subprocess.run([sys.executable, "-m", "multiskill.cli", "info", str(p)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 or "invalid choice" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


# --- the rest of #19: settings, scene fields, names, plan files, Ctrl-C ------------------------


@pytest.mark.parametrize("name", ["k1", "k2", "sample_attempts"])
@pytest.mark.parametrize("value", [0, True, False])
def test_search_counts_below_one_are_refused(human, reach_scene, name, value):
    # k2 = 0 drew no mobility motion and ended "target_never_in_range", blaming the task.
    with pytest.raises(ms.InvalidArgumentError, match=f"^{name}: expected a whole number >= 1"):
        ms.plan(human, reach_scene, time_limit=1, settings={name: value})


def test_scene_with_both_path_and_text_is_refused(reach_scene_path):
    with pytest.raises(ms.InvalidArgumentError, match="^path, text: "):
        ms.Scene(path=reach_scene_path, text='name = "other"')
    # Scene.parse's path still names the text.
    assert ms.Scene.parse('name = "x"', path=reach_scene_path).path == str(reach_scene_path)


def _table_reach(tmp_path: Path, old: str, new: str) -> Path:
    text = (REPO / "examples" / "table_reach.toml").read_text()
    assert old in text
    p = tmp_path / "scene.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("rpy_deg = [0.0, 0.0, 0.0]", "rpy_deg = [1e308, 0, 0]", "obstacle[0].rpy_deg"),
        ("position = [0.85, 0.0, 0.73]", "position = [1e308, 0, 0.73]", "obstacle[0].position"),
        ("yaw_deg = 0.0 ", "yaw_deg = 1e308 ", "humanoid.yaw_deg"),
        ("position = [0.0, 0.0]", "position = [5e3, 0.0]", "humanoid.position"),
        ("target = [", "target = [1e9, 0, 1] # ", "task.target"),
    ],
)
def test_scene_numbers_out_of_range_name_their_field(tmp_path, old, new, field):
    p = _table_reach(tmp_path, old, new)
    with pytest.raises(ms.ParseError) as e:
        ms.Scene.load(p)
    assert e.value.path == str(p) and e.value.field == field, e.value


def test_mesh_scale_out_of_range_names_the_scale(tmp_path):
    cube = ", ".join(f"[{x}, {y}, {z}]" for x in (0, 1) for y in (0, 1) for z in (0, 1))
    p = tmp_path / "m.toml"
    p.write_text(f'[[obstacle]]\nname = "m"\nshape = "mesh"\nvertices = [{cube}]\nscale = 1e300\nposition = [3, 3, 0.5]\n')
    with pytest.raises(ms.ParseError, match=r"obstacle\[0\]\.scale: .*beyond"):
        ms.Scene.load(p)


@pytest.mark.parametrize("how", ["load", "parse"])
def test_an_unknown_model_name_is_the_scene_files_error(tmp_path, how):
    p = _table_reach(tmp_path, 'model = "human"', 'model = "nope"')
    with pytest.raises(ms.ParseError) as e:
        ms.Scene.load(p) if how == "load" else ms.Scene.parse(p.read_text(), path=p)
    assert e.value.path == str(p) and e.value.field == "humanoid.model", e.value
    assert "'nope'" in str(e.value) and "romeo" in str(e.value) and "(line 17)" in str(e.value)


def test_a_known_robot_name_still_loads_as_a_scene(tmp_path):
    p = _table_reach(tmp_path, 'model = "human"', 'model = "romeo"')
    assert ms.Scene.load(p).placement["model"] == {"name": "romeo"}


@pytest.mark.parametrize("which", ["scene", "urdf", "limbs"])
def test_model_and_scene_files_not_utf8_name_line_and_byte(tmp_path, which):
    src = {"scene": REPO / "examples" / "table_reach.toml", "urdf": MODELS / "hoap3.urdf", "limbs": MODELS / "hoap3.limbs.toml"}[which]
    raw = src.read_bytes()
    at = raw.index(b"\n", raw.index(b"\n") + 1) + 1  # the start of line 3
    p = tmp_path / src.name
    p.write_bytes(raw[:at] + b"\xff" + raw[at:])
    load = {
        "scene": lambda: ms.Scene.load(p),
        "urdf": lambda: ms.Humanoid.from_urdf(p, limbs=MODELS / "hoap3.limbs.toml"),
        "limbs": lambda: ms.Humanoid.from_urdf(MODELS / "hoap3.urdf", limbs=p),
    }[which]
    with pytest.raises(ms.ParseError) as e:
        load()
    assert str(e.value) == f"{p}: line 3: not UTF-8 text (byte {at}: 0xff)"


@pytest.mark.parametrize(
    "change, field, use",
    [
        (lambda d: [d["trajectory"]["q"][1].__setitem__(k, 2 * d["trajectory"]["q"][1][k]) for k in range(3, 7)], "trajectory.q[1]", None),
        (lambda d: d["model"].update(source="builtin:nope"), "model.source", "humanoid"),
        (lambda d: d["model"].update(source="builtin:hoap3"), "model.joint_names", "humanoid"),
        (lambda d: d["model"]["joint_names"].__setitem__(0, "zzz"), "model.joint_names", "trajectory"),
        (lambda d: d["scene"].update(path="/nonexistent/scene.toml"), "scene.path", "scene"),
        (lambda d: d["skills"][0].update(skill=5), "skills[0].skill", None),
        (lambda d: d["skills"][0].update(param="x"), "skills[0].param", None),
        (lambda d: d.update(rrt_edges=[[1, 2]]), "rrt_edges", None),
        (lambda d: d.update(duration=1e300), "trajectory.times", None),
    ],
)
def test_plan_file_errors_found_later_name_the_file_too(tmp_path, solved, change, field, use):
    p = _mutated(tmp_path, solved, change)
    with pytest.raises(ms.ParseError) as e:
        plan = ms.Plan.load(p)
        if use == "trajectory":
            plan.trajectory()
        elif use is not None:
            getattr(plan, use)
    assert e.value.path == str(p) and e.value.field == field, e.value


@pytest.mark.parametrize("dtype", [complex, bool])
def test_ik_targets_and_skill_parameters_refuse_complex_and_bool(human, reach_scene, dtype):
    q = human.standing()
    T = human.limb_target("right_arm", q)
    with pytest.raises(ms.InvalidArgumentError, match="^target: .*real numbers"):
        human.ik("right_arm", T.astype(dtype))
    with pytest.raises(ms.InvalidArgumentError, match="^targets: .*real numbers"):
        human.ik_batch("right_arm", np.array([T]).astype(dtype))
    with pytest.raises(ms.InvalidArgumentError, match="^param: .*real numbers"):
        ms.skills.Reach(hand="right").instantiate(human, reach_scene, q, np.array([0.4, -0.2, 1.1]).astype(dtype))


_INTERRUPTED_BATCH = r"""
import signal, threading, time, numpy as np, multiskill as ms
h = ms.Humanoid.builtin("human")
Q = np.repeat(h.standing()[None], {n}, axis=0)
work = {work}
threading.Timer(0.05, signal.raise_signal, (signal.SIGINT,)).start()
t = time.perf_counter()
try:
    work()
    print("finished", time.perf_counter() - t)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t)
"""


@pytest.mark.parametrize(
    "work",
    [
        "lambda: ms.Scene.empty().check_batch(h, Q)",
        "lambda: h.ik_batch('right_arm', np.repeat(h.limb_target('right_arm', h.standing())[None], len(Q), axis=0))",
    ],
)
def test_ctrl_c_stops_a_long_batch(work):
    # A batch of a million rows (the most a batch takes) runs for 0.5 s or more even on two
    # idle cores at ~1 µs a row; Ctrl-C 0.05 s in ends it at once (it waited for the end).
    # The check is which way it ended, not how fast.
    r = run_isolated(_INTERRUPTED_BATCH.format(n=1_000_000, work=work), timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("interrupted"), r.stdout


def test_limb_jacobian_and_fk_batch_refuse_a_non_unit_quaternion_too(human):
    q = human.standing()
    q[3:7] *= 2
    with pytest.raises(ms.InvalidArgumentError, match="^q: the root quaternion .* norm 2"):
        human.limb_jacobian("right_arm", q)
    with pytest.raises(ms.InvalidArgumentError, match=r"^Q\[0\]: the root quaternion .* norm 2"):
        human.fk_batch(np.array([q]))


@pytest.mark.parametrize("name", ["human_obstacles", "book_shelf", "fig17_cup"])
def test_a_far_goal_past_an_obstacle_keeps_the_time_limit(human, name):
    # The floor field of a goal 1.4 km away (millions of cells) was built before the search
    # without looking at the clock: 1.4-2.2 s for a 0.05 s limit. Now it gives up with the
    # limit; the bound here is ten times the limit and more, far from the old figures.
    scene = ms.Scene.load(REPO / "examples" / f"{name}.toml")
    p = ms.plan(human, scene, task={"target": [1000.0, 1000.0, 1.0]}, seed=0, time_limit=0.05)
    assert p.status == "timed_out"
    assert p.stats["time_total"] < 0.6, p.stats["time_total"]
