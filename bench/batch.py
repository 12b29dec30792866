"""Batch benchmark (issue #18): planning throughput serial vs 2 processes vs a local Ray, the
per-task overhead of each, the memory writer's cost per record, and validity / IK batches
on threads against the single-thread batch, a loop of single calls and the Rust check.

    python bench/batch.py                 # from the repository root (about 2-4 min)
    python bench/batch.py --quick         # fewer jobs and rows: a smoke run
    python bench/batch.py --no-ray        # without Ray (not installed)

**Planning throughput.** The same jobs (shipped scenes × seeds, `--jobs` in all, plans kept
out: `keep_plans=False`, as memory building runs) planned by `ms.plan_many` with
`backend="serial"`, `"process"` (2 workers) and `"ray"` (`ray.init(num_cpus=2)`), in that
order, each timed from the call to the last result (the pool's start included; the process
pool's and Ray's start are also timed alone). Throughput = jobs / wall time; every backend's
plans are checked to be the serial ones (status and expansions per job).
**Overhead per task**: workers × wall time − the jobs' own time in their workers (Σ wall_s),
over the jobs: what each task costs beyond its planning (dispatch, pickling, the round trip,
idle workers at the end); and on trivial jobs (a scene that does not exist: the job fails at
once), wall time × workers / jobs, the round trip alone. The driver's CPU time per task
(`time.process_time` of this process) bounds how many tasks/s one driver can take in.

**Memory writer.** The solved tasks' records of the run added to a fresh `ms.Memory` one
transaction per record and one per 64 records: seconds per record, the single writer's limit.

**Validity batches.** 10,000 configurations near the standing pose (every non-leg joint
moved by up to 10 % of its range, as bench/kinematics.py draws them) of the human in
examples/table_reach.toml: `scene.check_batch(h, Q)` on all cores, with `threads=1`, a loop
of `scene.check(h, q)`, and the Rust check per configuration (`cargo bench --bench
kinematics`, the same distribution, median of its batches, the smaller of two runs). Per core:
the threaded batch's time per configuration × the threads it used, against the Rust figure.
**IK batches**: `h.ik_batch` of 10,000 right-arm positions, all cores against `threads=1`.

Writes bench/results/batch.jsonl (one line per figure, with the run's properties) and
bench/results/batch.md; prints the tables.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

import multiskill as ms
from multiskill import _native

from _runinfo import base_properties, version

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "bench" / "results"
EXAMPLES = REPO / "examples"
# Scenes whose plans take 5-150 ms (bench/results/planner.md): what memory building plans.
SCENES = ["book_shelf", "table_reach", "low_target", "human_obstacles", "human_marker", "hoap3_marker", "hoap3_box"]
VALIDITY_SCENE = EXAMPLES / "table_reach.toml"
SPREAD = 0.1


def jobs_of(n: int) -> List[ms.Job]:
    per = -(-n // len(SCENES))
    jobs = [ms.Job(str(EXAMPLES / f"{s}.toml"), seed=seed, time_limit=10.0) for seed in range(per) for s in SCENES]
    return jobs[:n]


def run_backend(jobs: List[ms.Job], backend: str, workers: int) -> Dict[str, object]:
    cpu0, t0 = time.process_time(), time.perf_counter()
    batch = ms.plan_many(jobs, backend=backend, workers=workers, keep_plans=False, progress=False, learn_into=None)
    first = None
    results = []
    for r in batch:
        if first is None:
            first = time.perf_counter() - t0
        results.append(r)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    results.sort(key=lambda r: r.index)
    own = sum(r.wall_s or 0.0 for r in results)
    n = len(jobs)
    return {
        "backend": backend,
        "workers": workers,
        "jobs": n,
        "wall_s": wall,
        "first_result_s": first,
        "throughput_per_s": n / wall,
        "jobs_own_s": own,
        "overhead_per_task_ms": (workers * wall - own) / n * 1e3,
        "driver_cpu_per_task_ms": cpu / n * 1e3,
        "statuses": {s: sum(r.status == s for r in results) for s in sorted({r.status for r in results})},
        "fingerprint": [(r.status, (r.summary.get("stats") or {}).get("expansions"), (r.summary.get("stats") or {}).get("collision_checks")) for r in results],
        "results": results,
    }


_IDEAL_WORKER = """
import json, sys, time
import multiskill as ms
jobs = [ms.Job(**j) for j in json.loads(sys.argv[1])]
list(ms.plan_many(jobs[:2], backend="serial", progress=False, keep_plans=False))  # models loaded
print("ready", flush=True)
sys.stdin.readline()
t = time.perf_counter()
list(ms.plan_many(jobs, backend="serial", progress=False, keep_plans=False))
print(time.perf_counter() - t, flush=True)
"""


def ideal_parallel(jobs: List[ms.Job], k: int) -> Dict[str, object]:
    """The best k workers could do on this machine now: the jobs split in k independent
    processes (no pool, nothing shared), started together, each planning its share serially;
    wall time = the slowest share. The pool's throughput over this is its efficiency."""
    shares = [jobs[i::k] for i in range(k)]
    procs = [subprocess.Popen([sys.executable, "-c", _IDEAL_WORKER, json.dumps([{"scene": j.scene, "seed": j.seed, "time_limit": j.time_limit} for j in sh])],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for sh in shares]
    for p in procs:
        assert p.stdout.readline().strip() == "ready"
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    walls = [float(p.stdout.readline()) for p in procs]
    for p in procs:
        p.wait()
    wall = max(walls)
    return {"backend": f"ideal ({k} independent processes)", "workers": k, "jobs": len(jobs), "wall_s": wall, "throughput_per_s": len(jobs) / wall}


def trivial_overhead(backend: str, workers: int, n: int) -> Dict[str, object]:
    jobs = [ms.Job(str(EXAMPLES / "no_such_scene.toml"), seed=i) for i in range(n)]
    list(ms.plan_many(jobs[: 2 * workers], backend=backend, workers=workers, progress=False))  # warm: workers up
    t0 = time.perf_counter()
    rs = list(ms.plan_many(jobs, backend=backend, workers=workers, progress=False))
    wall = time.perf_counter() - t0
    assert all(r.status == "bad_job" for r in rs)
    return {"backend": backend, "workers": workers, "jobs": n, "wall_s": wall, "round_trip_per_task_ms": wall * workers / n * 1e3,
            "per_task_ms": wall / n * 1e3}


def _median_run(runs: List[Dict[str, object]]) -> Dict[str, object]:
    """The run of median throughput, with every run's throughput kept."""
    ordered = sorted(runs, key=lambda r: r["throughput_per_s"])
    out = dict(ordered[len(ordered) // 2])
    out["throughput_runs"] = [r["throughput_per_s"] for r in runs]
    return out


def memory_writer(records: List[str]) -> Dict[str, object]:
    out = {"records": len(records)}
    for group in (1, 64):
        with tempfile.TemporaryDirectory() as d:
            with ms.Memory(Path(d) / "m.db") as mem:
                t0 = time.perf_counter()
                for i in range(0, len(records), group):
                    mem.add_many(records[i:i + group])
                out[f"per_record_ms_group_{group}"] = (time.perf_counter() - t0) / len(records) * 1e3
    return out


# --- validity and IK batches ------------------------------------------------------------------


def sample_configs(h: ms.Humanoid, scene: ms.Scene, n: int, rng: np.random.Generator) -> np.ndarray:
    """As bench/kinematics.py: standing at the scene's placement, every non-leg joint moved by
    up to SPREAD of its range (ranges clamped to ±3.2 rad), clamped to the limits."""
    q0 = scene.start(h)
    lo, hi = h.joint_limits()
    legs = set(h.limb_joints("left_leg")) | set(h.limb_joints("right_leg"))
    idx = np.array([i for i in range(7, h.nq) if i not in legs])
    jl, jh = np.maximum(lo[idx], -3.2), np.minimum(hi[idx], 3.2)
    Q = np.tile(q0, (n, 1))
    Q[:, idx] += rng.uniform(-1.0, 1.0, (n, len(idx))) * SPREAD * (jh - jl)
    Q[:, idx] = np.clip(Q[:, idx], jl, jh)
    return Q


def best_of(f, reps: int) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def rust_validity_ns(runs: int) -> Optional[float]:
    cmd = ["cargo", "bench", "-q", "-p", "multiskill", "--bench", "kinematics", "--", "human", str(VALIDITY_SCENE)]
    best = None
    for _ in range(runs):
        try:
            out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=1200)
        except (OSError, subprocess.TimeoutExpired) as e:
            print(f"note: the Rust bench did not run: {e}", file=sys.stderr)
            return None
        js = [json.loads(x) for x in out.stdout.splitlines() if x.startswith("{")]
        if out.returncode != 0 or not js:
            print(f"note: the Rust bench failed: {out.stderr[-1500:]}", file=sys.stderr)
            return None
        v = js[-1]["validity_ns"]
        best = v if best is None else min(best, v)
    return best


def validity_batches(n: int, reps: int, rust_runs: int) -> Dict[str, object]:
    scene = ms.Scene.load(VALIDITY_SCENE)
    h = scene.load_humanoid()
    Q = sample_configs(h, scene, n, np.random.default_rng(1))
    threaded = scene.check_batch(h, Q)
    single = scene.check_batch(h, Q, threads=1)
    assert threaded.reasons == single.reasons
    cores = len(os.sched_getaffinity(0))
    t_threaded = best_of(lambda: scene.check_batch(h, Q), reps)
    t_single = best_of(lambda: scene.check_batch(h, Q, threads=1), reps)
    def halves_on_threads():  # the machine's parallelism for this work: k single-thread batches at once
        parts = np.array_split(Q, cores)
        ts = [threading.Thread(target=scene.check_batch, args=(h, part), kwargs={"threads": 1}) for part in parts]
        for t in ts:
            t.start()
        for t in ts:
            t.join()

    t_ideal = best_of(halves_on_threads, reps)
    loop_n = min(n, 2000)
    t_loop = best_of(lambda: [scene.check(h, q) for q in Q[:loop_n]], max(1, reps // 2)) * n / loop_n
    rust = rust_validity_ns(rust_runs)
    per = lambda t: t / n * 1e9  # noqa: E731  ns per configuration
    # IK: right-arm positions around the standing palm (some out of reach).
    base = h.limb_target("right_arm", h.standing())[:3, 3]
    T = base + np.random.default_rng(2).uniform(-0.3, 0.3, (n, 3))
    ik_threaded = best_of(lambda: h.ik_batch("right_arm", T), reps)
    ik_single = best_of(lambda: h.ik_batch("right_arm", T, threads=1), reps)
    return {
        "rows": n,
        "cores": cores,
        "valid_fraction": threaded.n_valid / n,
        "threaded_ns": per(t_threaded),
        "single_thread_ns": per(t_single),
        "ideal_threads_ns": per(t_ideal),
        "threaded_vs_ideal": t_ideal / t_threaded,
        "loop_of_single_calls_ns": per(t_loop),
        "rust_check_ns": rust,
        "speedup_threaded_vs_single": t_single / t_threaded,
        "speedup_threaded_vs_loop": t_loop / t_threaded,
        "threaded_per_core_vs_rust": (per(t_threaded) * cores / rust) if rust else None,
        "single_thread_vs_rust": (per(t_single) / rust) if rust else None,
        "ik_threaded_ns": per(ik_threaded),
        "ik_single_thread_ns": per(ik_single),
        "ik_speedup": ik_single / ik_threaded,
    }


# --- the scale-out estimate -------------------------------------------------------------------


def scale_out(serial: Dict, process: Dict, ray_row: Optional[Dict], writer: Dict, n_tasks: int = 100_000) -> List[Dict[str, object]]:
    """Time to plan and learn n_tasks on 1, 8 and 64 cores, from this run's figures: the
    tasks' mean planning time plus the backend's overhead per task, spread over the cores
    (perfect scaling of the planning itself: an upper bound on speed); against the one
    calling process, which takes in every result (its CPU per task) and writes every solved
    record (the writer's time per record, 64 per transaction), on one thread. The slower of
    the two sets the pace; the cores at which they meet is where the batch stops scaling."""
    t_task = serial["jobs_own_s"] / serial["jobs"]
    solved_fraction = serial["statuses"].get("solved", 0) / serial["jobs"]
    w = writer["per_record_ms_group_64"] * 1e-3
    rows = []
    for label, b in (("process", process), ("ray", ray_row)):
        if b is None:
            continue
        over = max(0.0, b["overhead_per_task_ms"]) * 1e-3  # worker-seconds per task beyond planning
        parent_per_task = b["driver_cpu_per_task_ms"] * 1e-3 + solved_fraction * w
        for cores in (1, 8, 64):
            plan = n_tasks * (t_task + over) / cores
            parent = n_tasks * parent_per_task
            rows.append({"cores": cores, "backend": label, "task_s": t_task, "planning_s": plan, "driver_s": n_tasks * b["driver_cpu_per_task_ms"] * 1e-3,
                         "writer_s": n_tasks * solved_fraction * w, "parent_s": parent, "estimate_s": max(plan, parent),
                         "bound_by": "planning" if plan >= parent else "the calling process (results in, memory writes)",
                         "cores_where_parent_binds": (t_task + over) / parent_per_task})
    return rows


# --- main -------------------------------------------------------------------------------------


def _fmt_ms(x: Optional[float]) -> str:
    return "—" if x is None else (f"{x:.2f} ms" if x < 10 else f"{x:.0f} ms")


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=280, help="planning jobs per backend (default 280)")
    ap.add_argument("--rows", type=int, default=10_000, help="configurations per validity batch (default 10,000)")
    ap.add_argument("--quick", action="store_true", help="70 jobs, 2 repetitions: a smoke run")
    ap.add_argument("--no-ray", action="store_true", help="leave Ray out")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    if args.quick:
        args.jobs = 70
    reps = 2 if args.quick else 5
    if _native._build_profile() != "release":
        print("error: the extension is not a release build (maturin develop --release)", file=sys.stderr)
        return 2
    props = {**base_properties(), "multiskill": ms.__version__, "ray": version("ray"), "numpy": np.__version__, "jobs": args.jobs}
    t_run = time.time()
    jobs = jobs_of(args.jobs)

    rows: List[Dict[str, object]] = []
    t0 = time.perf_counter()
    list(ms.plan_many(jobs[:2], backend="process", workers=2, progress=False))
    pool_start = time.perf_counter() - t0
    # Interleaved repetitions (the machine is shared: its load moves); medians of each.
    serial_runs, process_runs, ideal_runs = [], [], []
    for rep in range(reps_planning := (1 if args.quick else 3)):
        serial_runs.append(run_backend(jobs, "serial", 1))
        process_runs.append(run_backend(jobs, "process", 2))
        ideal_runs.append(ideal_parallel(jobs, 2))
        print(f"rep {rep}: serial {serial_runs[-1]['throughput_per_s']:.1f}, 2 processes {process_runs[-1]['throughput_per_s']:.1f}, "
              f"ideal {ideal_runs[-1]['throughput_per_s']:.1f} jobs/s (load {os.getloadavg()[0]:.1f})", file=sys.stderr)
    serial = _median_run(serial_runs)
    process = _median_run(process_runs)
    ideal = _median_run(ideal_runs)
    for b in process_runs:
        assert b["fingerprint"] == serial["fingerprint"], "the process pool's plans differ from the serial ones"
    trivial = [trivial_overhead("process", 2, 400 if not args.quick else 100)]
    ray_row, ray_start = None, None
    if not args.no_ray:
        import ray

        t0 = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        list(ms.plan_many(jobs[:4], backend="ray", progress=False))  # the workers started and warm
        ray_start = time.perf_counter() - t0
        ray_row = run_backend(jobs, "ray", 2)
        print(f"Ray: {ray_row['throughput_per_s']:.1f} jobs/s", file=sys.stderr)
        assert ray_row["fingerprint"] == serial["fingerprint"], "Ray's plans differ from the serial ones"
        trivial.append(trivial_overhead("ray", 2, 400 if not args.quick else 100))
        ray.shutdown()
    # The records: the same jobs planned with learning on, their records kept for the writer.
    learned = [r.record for r in ms.plan_many(jobs, backend="process", workers=2, progress=False, keep_plans=False, learn_into=_Collect())]
    writer = memory_writer([x for x in learned if x is not None])
    validity = validity_batches(args.rows, reps, 1 if args.quick else 2)
    estimate = scale_out(serial, process, ray_row, writer)
    props["load_avg_1min_end"] = os.getloadavg()[0]
    props["wall_s"] = round(time.time() - t_run, 1)

    planning_rows = [b for b in (serial, process, ray_row) if b is not None]
    rows.append({"kind": "planning_ideal", **ideal, "speedup_vs_serial": ideal["throughput_per_s"] / serial["throughput_per_s"]})
    for b in planning_rows:
        rows.append({"kind": "planning", **{k: v for k, v in b.items() if k not in ("results", "fingerprint")},
                     "speedup_vs_serial": b["throughput_per_s"] / serial["throughput_per_s"]})
    rows += [{"kind": "round_trip", **t} for t in trivial]
    rows.append({"kind": "start", "process_pool_start_s": pool_start, "ray_start_s": ray_start})
    rows.append({"kind": "memory_writer", **writer})
    rows.append({"kind": "validity", **validity})
    rows += [{"kind": "scale_out", **e} for e in estimate]
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "batch.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps({**r, "run": props}) + "\n")

    head = (f"{props['date']}, commit {(props['git_commit'] or '?')[:7]}{' (dirty)' if props['git_dirty'] else ''}; {props['cpu']}, "
            f"{props['cores']} cores shared with other work (load {props['load_avg_1min_start']:.1f} at start, {props['load_avg_1min_end']:.1f} at end); "
            f"Python {props['python']}, Ray {props['ray']}; whole run {props['wall_s']:.0f} s.")
    t1 = ["| backend | workers | jobs | wall time | throughput | × serial | overhead per task | driver CPU per task | first result |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for b in planning_rows:
        t1.append(f"| {b['backend']} | {b['workers']} | {b['jobs']} | {b['wall_s']:.2f} s | {b['throughput_per_s']:.1f} jobs/s "
                  f"| {b['throughput_per_s'] / serial['throughput_per_s']:.2f}× | {_fmt_ms(b['overhead_per_task_ms'])} "
                  f"| {_fmt_ms(b['driver_cpu_per_task_ms'])} | {b['first_result_s']:.2f} s |")
    t2 = ["| backend | trivial jobs | wall time | round trip per task (× workers) | per task |", "|---|---:|---:|---:|---:|"]
    for t in trivial:
        t2.append(f"| {t['backend']} | {t['jobs']} | {t['wall_s']:.2f} s | {_fmt_ms(t['round_trip_per_task_ms'])} | {_fmt_ms(t['per_task_ms'])} |")
    v = validity
    rust = "—" if v["rust_check_ns"] is None else f"{v['rust_check_ns'] / 1e3:.2f} µs"
    t3 = ["| validity, per configuration | µs | × threaded |", "|---|---:|---:|",
          f"| check_batch, all cores ({v['cores']} threads) | {v['threaded_ns'] / 1e3:.2f} | 1 |",
          f"| check_batch, threads=1 | {v['single_thread_ns'] / 1e3:.2f} | {v['speedup_threaded_vs_single']:.2f} |",
          f"| ideal: {v['cores']} threads/{v['cores']} single-thread batches at once (each a share) | {v['ideal_threads_ns'] / 1e3:.2f} | {v['threaded_vs_ideal']:.2f} |",
          f"| loop of scene.check | {v['loop_of_single_calls_ns'] / 1e3:.2f} | {v['speedup_threaded_vs_loop']:.2f} |",
          f"| Rust check (cargo bench) | {rust} | — |",
          f"| ik_batch, all cores / threads=1 | {v['ik_threaded_ns'] / 1e3:.2f} / {v['ik_single_thread_ns'] / 1e3:.2f} | {v['ik_speedup']:.2f} |"]
    per_core = "—" if v["threaded_per_core_vs_rust"] is None else f"{v['threaded_per_core_vs_rust']:.2f}×"
    single_rust = "—" if v["single_thread_vs_rust"] is None else f"{v['single_thread_vs_rust']:.2f}×"
    t4 = ["| cores | backend | planning (spread over the cores) | calling process: results in + memory writes | estimate | bound by | stops scaling at |",
          "|---:|---|---:|---:|---:|---|---:|"]
    for e in estimate:
        t4.append(f"| {e['cores']} | {e['backend']} | {e['planning_s']:.0f} s | {e['driver_s']:.0f} s + {e['writer_s']:.0f} s | {e['estimate_s']:.0f} s "
                  f"| {e['bound_by']} | ~{e['cores_where_parent_binds']:.0f} cores |")
    t1.append(f"| {ideal['backend']} | 2 | {ideal['jobs']} | {ideal['wall_s']:.2f} s | {ideal['throughput_per_s']:.1f} jobs/s "
              f"| {ideal['throughput_per_s'] / serial['throughput_per_s']:.2f}× | — | — | — |")
    eff = process["throughput_per_s"] / ideal["throughput_per_s"]
    md = "\n".join([
        "# Batch benchmark (`bench/batch.py`)", "", head, "",
        f"## Planning throughput ({args.jobs} jobs: {', '.join(SCENES)} × seeds; plans kept out)", "",
        "Every backend's plans equal the serial ones (status, expansions and collision checks per job). "
        f"Start-up alone: the process pool {pool_start:.2f} s" + (f", Ray {ray_start:.1f} s (init and warm workers)" if ray_start else "") + ".", "",
        *t1, "", f"Throughputs are the median of {reps_planning} interleaved runs (all: "
        + "; ".join(f"{b['backend']} " + ", ".join(f"{x:.1f}" for x in b.get("throughput_runs", [b["throughput_per_s"]])) for b in planning_rows + [ideal])
        + f"). The 2-process pool reaches {eff:.0%} of the ideal's throughput (the machine's own parallelism at that moment).", "",
        "Round trip alone (jobs that fail at once):", "", *t2, "",
        f"## Memory writer ({writer['records']} records)", "",
        f"One transaction per record: {writer['per_record_ms_group_1']:.2f} ms per record; 64 per transaction: "
        f"{writer['per_record_ms_group_64']:.3f} ms per record.", "",
        f"## Validity and IK batches ({v['rows']:,} rows, table_reach, {v['valid_fraction']:.0%} valid)", "", *t3, "",
        f"Threaded per configuration × {v['cores']} cores over the Rust check: {per_core}; the single-thread batch over it: {single_rust}.", "",
        "## Scale-out estimate: a 100,000-task memory", "",
        f"From this run: {estimate[0]['task_s'] * 1e3:.1f} ms of planning per task (the serial run's mean, these scenes), each backend's overhead "
        "per task, the calling process's CPU per result and the writer's time per record (64 per transaction). Planning is taken to scale "
        "perfectly over the cores, so the figures are a bound; the calling process is one thread whatever the cores.", "", *t4, "",
    ])
    (args.out / "batch.md").write_text(md)
    print(md)
    return 0


class _Collect:
    """A stand-in memory for the writer benchmark: keeps the records, writes nothing."""

    def __init__(self) -> None:
        self.n = 0

    def __len__(self) -> int:
        return self.n

    def add_many(self, records):
        self.n += len(records)
        return list(range(self.n - len(records), self.n))


if __name__ == "__main__":
    sys.exit(main())
