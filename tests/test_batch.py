"""ms.plan_many and `multiskill batch` (issue #18): the same plans from serial, 2 processes
and a local Ray; failures as results; a worker killed while building a memory; Ctrl-C; the
threaded validity and IK batches against their single-thread paths."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill.batch import BATCH_STATUSES

import _batch_jobs

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"

# 40 small jobs: four shipped scenes (two models) × 10 seeds, short time limits.
SCENES = ["table_reach", "low_target", "hoap3_box", "book_shelf"]
JOBS = [ms.Job(str(EXAMPLES / f"{s}.toml"), seed=seed, time_limit=5.0) for s in SCENES for seed in range(10)]


def comparable(plan_data):
    """A plan file's contents without the planner's clock readings (time_* statistics)."""
    d = json.loads(json.dumps(plan_data))
    d["stats"] = {k: v for k, v in d["stats"].items() if not k.startswith("time_")}
    return json.dumps(d, sort_keys=True)


@pytest.fixture(scope="module")
def serial_results():
    rs = list(ms.plan_many(JOBS, backend="serial", progress=False, ordered=True))
    assert [r.index for r in rs] == list(range(len(JOBS)))
    return rs


def test_serial_plans_are_ms_plan_s(serial_results):
    """A batch plan is the plan ms.plan makes for the same job (compared as plan files)."""
    for r in serial_results[::7]:
        scene = ms.Scene.load(r.job.scene)
        p = ms.plan(scene.load_humanoid(), scene, seed=r.job.seed, time_limit=r.job.time_limit)
        assert comparable(p.to_dict()) == comparable(r.plan_data)
    assert sum(r.solved for r in serial_results) >= 36  # the shipped scenes solve (README: 100/100)


def test_two_processes_give_the_serial_plans(serial_results):
    batch = ms.plan_many(JOBS, backend="process", workers=2, progress=False)
    rs = list(batch)
    assert batch.backend == "process" and batch.workers == 2
    assert sorted(r.index for r in rs) == list(range(len(JOBS)))
    assert len({r.worker for r in rs}) == 2  # both workers planned
    by_index = {r.index: r for r in rs}
    for s in serial_results:
        assert by_index[s.index].status == s.status
        assert comparable(by_index[s.index].plan_data) == comparable(s.plan_data), s.job


def test_ordered_streams_in_job_order():
    jobs = JOBS[:12]
    rs = list(ms.plan_many(jobs, backend="process", workers=2, ordered=True, progress=False, keep_plans=False))
    assert [r.index for r in rs] == list(range(12))
    assert all(r.plan_data is None and r.summary["stats"]["expansions"] >= 0 for r in rs)


def _require_ray():
    if os.environ.get("CI"):
        import ray  # CI installs the extra (.ci/run): its absence is a failure, not a skip

        return ray
    return pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    ray = _require_ray()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_local_ray_gives_the_serial_plans(serial_results, local_ray):
    batch = ms.plan_many(JOBS, progress=False)  # auto: Ray, since it is initialised
    rs = list(batch)
    assert batch.backend == "ray"
    by_index = {r.index: r for r in rs}
    assert sorted(by_index) == list(range(len(JOBS)))
    for s in serial_results:
        assert by_index[s.index].status == s.status
        assert comparable(by_index[s.index].plan_data) == comparable(s.plan_data), s.job


def test_ray_job_failures_are_results(local_ray):
    jobs = [ms.Job(str(EXAMPLES / "table_reach.toml"), seed=0, time_limit=5.0),
            ms.Job(str(EXAMPLES / "no_such_scene.toml")),
            ms.Job(str(EXAMPLES / "table_reach.toml"), seed=1, settings={"k1": -3})]
    rs = sorted(ms.plan_many(jobs, backend="ray", progress=False), key=lambda r: r.index)
    assert [r.status for r in rs] == ["solved", "bad_job", "bad_job"]
    assert "no_such_scene" in rs[1].error and "k1" in rs[2].error


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_failing_jobs_are_results_and_the_rest_completes(backend, tmp_path):
    table = str(EXAMPLES / "table_reach.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[obstacle]]\nname = 'x'\nshape = 'box'\nposition = [1, 0, 1]\nsize = [1, -1, 1]\n")
    jobs = [
        ms.Job(table, seed=0, time_limit=5.0),
        ms.Job(table, seed=1, constraints=(_batch_jobs.panic,)),         # a Rust panic in the job
        ms.Job(str(bad), seed=0),                                          # a deliberately invalid scene
        ms.Job(str(EXAMPLES / "hoap3_obstacles.toml"), seed=0, time_limit=0.01),  # hits its time limit
        ms.Job(table, seed=2, constraints=(_batch_jobs.raise_error,)),       # a constraint that raises
        ms.Job(table, seed=3, time_limit=5.0),
    ]
    if backend == "process":
        jobs += [ms.Job(table, seed=4, constraints=(_batch_jobs.kill_worker,)),   # the worker dies
                 ms.Job(table, seed=5, time_limit=0.2, constraints=(_batch_jobs.hang,)),  # never returns
                 ms.Job(table, seed=6, time_limit=5.0)]
    batch = ms.plan_many(jobs, backend=backend, workers=2, progress=False, grace=1.0)
    rs = {r.index: r for r in batch}
    assert sorted(rs) == list(range(len(jobs)))
    assert rs[0].status == "solved" and rs[5].status == "solved"
    assert rs[1].status == "internal_error" and "a job that panics" in rs[1].error
    assert rs[2].status == "bad_job" and "size" in rs[2].error
    assert rs[3].status == "timed_out"
    assert rs[4].status == "error" and "ValueError" in rs[4].error
    if backend == "process":
        assert rs[6].status == "worker_died" and "signal 9" in rs[6].error
        assert rs[7].status == "worker_timeout"
        assert rs[8].status == "solved"
        assert batch.counts["lost"] == 2
    assert batch.counts["failed"] == sum(r.status in BATCH_STATUSES for r in rs.values())


def test_a_killed_worker_loses_only_its_task_when_building_a_memory(serial_results, tmp_path):
    """A worker killed by a signal mid-job (a job that kills its own worker: deterministic)
    and another killed from outside while it plans: the memory has every other solved task."""
    table = str(EXAMPLES / "table_reach.toml")
    slow = lambda seed: ms.Job(table, seed=seed, time_limit=10.0, constraints=(_batch_jobs.slow,))  # noqa: E731
    jobs = [slow(s) for s in range(6)] + [ms.Job(table, seed=6, constraints=(_batch_jobs.kill_worker,))] + JOBS[:10]
    path = tmp_path / "tasks.db"
    batch = ms.plan_many(jobs, backend="process", workers=2, progress=False, learn_into=str(path), keep_plans=False)
    results = []
    killed = None
    for r in batch:
        results.append(r)
        if killed is None:  # from outside: SIGKILL a worker now (it is planning a slow job)
            killed = batch.worker_pids()[0]
            os.kill(killed, signal.SIGKILL)
    assert sorted(r.index for r in results) == list(range(len(jobs)))
    died = [r for r in results if r.status == "worker_died"]
    assert 2 <= len(died) <= 2 and any(r.index == 6 for r in died)
    assert batch.counts["lost"] == len(died)
    solved = [r for r in results if r.solved]
    with ms.Memory(path) as mem:
        assert len(mem) == len({r.memory_id for r in solved}) == batch.counts["learned"]
        assert all(r.memory_id in mem for r in solved)
    assert batch.counts["learned"] + batch.counts["duplicates"] == len(solved)
    assert all(r.status in ms._native.STATUS_CODES for r in results if r not in died)  # every other job planned
    assert len(solved) >= len(jobs) - len(died) - 2


def test_learn_with_workers_makes_the_serial_memory(tmp_path):
    """`multiskill learn --workers 2` writes the memory `learn` writes one plan after another."""
    scenes = [str(EXAMPLES / "table_reach.toml"), str(EXAMPLES / "low_target.toml")]
    dbs = []
    for workers in (1, 2):
        db = tmp_path / f"w{workers}.db"
        r = subprocess.run([sys.executable, "-m", "multiskill", "learn", *scenes, "--memory", str(db), "--seeds", "3", "--workers", str(workers), "--json"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        dbs.append(db)
    with ms.Memory(dbs[0]) as a, ms.Memory(dbs[1]) as b:
        assert len(a) == len(b) >= 5
        for (i, x), (j, y) in zip(a.items(), b.items()):
            assert i == j and x["stats"].pop("time_s") > 0 and y["stats"].pop("time_s") > 0
            assert x == y


def test_cli_batch_writes_lines_and_plan_files(tmp_path):
    out, plans = tmp_path / "r.jsonl", tmp_path / "plans"
    r = subprocess.run([sys.executable, "-m", "multiskill", "batch", str(EXAMPLES / "table_reach.toml"), str(EXAMPLES / "hoap3_box.toml"),
                        "--seeds", "0-2,7", "--workers", "2", "--out", str(out), "--plans", str(plans), "--ordered", "--set", "k1=200"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert [(Path(x["scene"]).stem, x["seed"]) for x in lines] == [(s, k) for s in ("table_reach", "hoap3_box") for k in (0, 1, 2, 7)]
    assert all(x["status"] == "solved" and x["settings"]["k1"] == 200 for x in lines)
    p = ms.Plan.load(lines[3]["plan"])
    assert p.solved and p.task == lines[3]["task"]
    bad = subprocess.run([sys.executable, "-m", "multiskill", "batch", str(EXAMPLES / "table_reach.toml"), "--seeds", "5-2", "--out", str(out)],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--seeds" in bad.stderr


def test_ctrl_c_of_multiskill_batch_leaves_valid_json_lines(tmp_path):
    out = tmp_path / "r.jsonl"
    # Its own process group, signalled as a terminal's Ctrl-C is: the workers get SIGINT too.
    # 5,000 jobs (about half a minute of work): on a loaded machine the test's own polling can
    # be starved for seconds, and 500 jobs once finished before the signal came.
    proc = subprocess.Popen([sys.executable, "-m", "multiskill", "batch", str(EXAMPLES / "human_obstacles.toml"), "--seeds", "0-4999",
                             "--workers", "2", "--out", str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 4):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    text = out.read_text()
    assert text.endswith("\n")
    lines = [json.loads(x) for x in text.splitlines()]
    assert 4 <= len(lines) < 5000
    assert len({x["index"] for x in lines}) == len(lines)
    time.sleep(0.5)
    for pid in {x["worker"] for x in lines}:  # the workers were stopped
        assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split()[2]


def test_a_model_given_as_a_humanoid_travels_as_its_reference():
    h = ms.Humanoid.builtin("hoap3")
    job = ms.Job(str(EXAMPLES / "hoap3_box.toml"), seed=2, model=h, time_limit=5.0)
    assert (job.model, job.limbs) == ("hoap3", None)
    assert len(__import__("pickle").dumps(job)) < 1000
    (r,) = ms.plan_many([job], backend="process", workers=2, progress=False)
    assert r.summary["model"]["name"] == "hoap3" and r.solved


def test_bad_arguments_are_named():
    with pytest.raises(ms.InvalidArgumentError, match="backend"):
        ms.plan_many(JOBS, backend="threads")
    with pytest.raises(ms.InvalidArgumentError, match="workers"):
        ms.plan_many(JOBS, workers=0)
    with pytest.raises(ms.InvalidArgumentError, match="seed"):
        ms.Job("x.toml", seed=-1)
    with pytest.raises(ms.InvalidArgumentError, match="jobs\\[1\\]"):
        ms.plan_many([JOBS[0], {"scene": "x.toml", "sede": 3}])
    with pytest.raises(ms.InvalidArgumentError, match="scene"):
        ms.Job(ms.Scene.empty())


# --- threads where they pay -----------------------------------------------------------------


def _configs(h, scene, n, spread, seed):
    rng = np.random.default_rng(seed)
    q0 = scene.start(h)
    lo, hi = h.joint_limits()
    Q = np.tile(q0, (n, 1))
    legs = set(h.limb_joints("left_leg")) | set(h.limb_joints("right_leg"))  # the feet stay planted
    idx = np.array([i for i in range(7, h.nq) if i not in legs])
    jl, jh = np.maximum(lo[idx], -3.2), np.minimum(hi[idx], 3.2)
    Q[:, idx] = np.clip(Q[:, idx] + rng.uniform(-1, 1, (n, len(idx))) * spread * (jh - jl), jl, jh)
    return Q


@pytest.mark.parametrize("scene_name", ["table_reach", "hoap3_obstacles", "romeo_table"])
def test_threaded_check_batch_is_the_single_thread_batch(scene_name):
    scene = ms.Scene.load(EXAMPLES / f"{scene_name}.toml")
    try:
        h = scene.load_humanoid()
    except ms.MissingPackageError:
        pytest.skip("robot package missing") if not os.environ.get("CI") else pytest.fail("robot package missing under CI")
    Q = _configs(h, scene, 3000, 0.5, 5)
    one = scene.check_batch(h, Q, threads=1)
    assert 0.02 < one.n_valid / len(Q) < 0.98  # both kinds of answer are compared
    for threads in (None, 2, 3):
        many = scene.check_batch(h, Q, threads=threads)
        assert np.array_equal(many.valid, one.valid)
        assert many.reasons == one.reasons and many.modes == one.modes
    loop = [scene.check(h, q) for q in Q[:300]]
    assert [r.reason for r in loop] == one.reasons[:300]
    m = scene.check_batch(h, Q[:500], mode="ssff", options={"balance": False}, threads=2)
    assert m.reasons == scene.check_batch(h, Q[:500], mode="ssff", options={"balance": False}, threads=1).reasons
    with pytest.raises(ms.InvalidArgumentError, match="threads"):
        scene.check_batch(h, Q, threads=0)


def test_threaded_ik_batch_is_the_single_thread_batch():
    h = ms.Humanoid.builtin("human")
    rng = np.random.default_rng(3)
    q0 = h.standing()
    base = h.limb_target("right_arm", q0)[:3, 3]
    pos = base + rng.uniform(-0.35, 0.35, (2000, 3))
    poses = np.tile(h.limb_target("right_arm", q0), (600, 1, 1))
    poses[:, :3, 3] += rng.uniform(-0.2, 0.2, (600, 3))
    for targets in (pos, poses):
        ok1, q1, why1 = h.ik_batch("right_arm", targets, threads=1)
        assert 0 < ok1.sum() < len(targets)
        for threads in (None, 2):
            ok, q, why = h.ik_batch("right_arm", targets, threads=threads)
            assert np.array_equal(ok, ok1) and np.array_equal(q, q1) and why == why1
    ok1, q1, _ = h.ik_batch("right_arm", pos[:100], threads=1)
    single = [h.ik("right_arm", t) for t in pos[:100]]
    assert np.array_equal([r.ok for r in single], ok1)
    assert np.array_equal(np.array([r.q for r in single]), q1)


def test_a_job_that_cannot_reach_a_worker_is_a_result(tmp_path):
    """A script's own constraint reaches the workers (behind the usual __main__ guard); a
    lambda cannot be sent: that job says so, the others plan."""
    script = tmp_path / "script.py"
    table = str(EXAMPLES / "table_reach.toml")
    script.write_text(
        "import multiskill as ms\n"
        "def mine(q):\n    return True\n"
        "if __name__ == '__main__':\n"
        f"    jobs = [ms.Job({table!r}, seed=0), ms.Job({table!r}, seed=1, constraints=(mine,)),\n"
        f"            ms.Job({table!r}, seed=2, constraints=(lambda q: True,)), ms.Job({table!r}, seed=3)]\n"
        "    rs = sorted(ms.plan_many(jobs, backend='process', workers=2, progress=False), key=lambda r: r.index)\n"
        "    print([r.status for r in rs], rs[2].error)\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("['solved', 'solved', 'bad_job', 'solved']") and "module-level" in r.stdout
