"""Planner benchmark: the paper's scenarios over many seeds, and the reaching search alone
against OMPL's RRTConnect on the same arm problems with the same validity function.

    python bench/planner.py                   # from the repository root: 100 seeds each
    python bench/planner.py --quick           # 10 seeds: a smoke run
    python bench/planner.py --scenarios book_shelf,low_target --seeds 20
    python bench/planner.py --set w_g=10      # every scenario with a setting changed
    python bench/planner.py --no-ompl         # the scenarios only
    python bench/planner.py --baseline 74fbcff --seeds 30 --no-ompl   # and against another build

**Scenarios** (examples/*.toml, each file's header says which figure it reproduces): every
one planned from seed 0 to N-1 with `multiskill._native._plan` (the planner's defaults,
except where a scenario declares its own settings, e.g. complex_reach's large k1, and
`--set`), time limit 10 s. Reported per scenario: success rate, planning time (the planner's
own `stats["time_total"]`) median / min / max over all runs and the median over solved
runs, medians of expansions, RRT nodes and collision checks, whether every solved plan
passed the independent re-check at fine resolution (`PlanResult.recheck`), and how often
each skill sequence came out.

**Reaching search alone against OMPL RRTConnect** (PyPI `ompl`): on each arm problem (the
scene's standing pose as the start, the goal arm posture our planner computes, i.e. the
reach skill's end posture for the scene's target, the rest of the body fixed), ours runs
with `settings={"mobility": False}` and OMPL's RRTConnect plans in the 7 right-arm joints
(bounds: the joint limits) with a validity callback that writes the 7 values into the
standing configuration and returns `scene.check(h, q, mode="ssff").valid` — our own
validity check, called from Python. OMPL's checking resolution is set to 1° of joint-space
distance; ours searches at 2 cm of palm travel / 2° per joint (`reach_resolution`) and
checks every returned motion at 5 mm / 0.5°, which OMPL does not; so OMPL also runs at 0.5°
throughout, the same guarantee for its path. Reported: both median times, both
collision-check counts (ours: `stats["collision_checks"]`, which includes the shortcut and
the final fine re-check; OMPL: callback calls), the ratio, and the callback's own cost
measured separately (µs per call on OMPL's kind of samples × calls), so that the share of
OMPL's time that is Python crossing and our check is visible. And the certification alone:
the time to re-check our returned path at 5 mm / 0.5° (`PlanResult.recheck`, best of 3),
the work our final check does on it with no search at all; OMPL's time over it is the most
our planner could gain on that path if its search cost nothing.

**Against another build** (`--baseline REV`): the commit REV is checked out in a git worktree
(bench/.baseline/), installed from source into a venv of its own, and both builds plan every
scenario seed by seed in two worker processes (bench/_plan_worker.py), alternating which goes
first: the same Python call in both, in the same run. Scenarios that REV cannot plan as this
build does (`Scenario.since`) are left out of that table.

Writes one JSON line per scenario and per arm problem to bench/results/planner.jsonl, each
with the run's properties (date, git commit, CPU, cores, load average, versions), and the
latest tables to bench/results/planner.md; prints the tables.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

import multiskill as ms
from multiskill import _native

from _runinfo import base_properties, version

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "bench" / "results"
EXAMPLES = REPO / "examples"


@dataclass
class Scenario:
    name: str
    figure: str
    settings: Dict[str, object] = field(default_factory=dict)
    # A scenario an older build would plan differently (a task part it ignored): compared
    # with a --baseline only when the baseline has it (a commit that contains `since`).
    since: Optional[str] = None


# The shipped scenarios, in the paper's order. Settings here are the scenario's own (the
# rest are the planner's defaults).
SCENARIOS = [
    Scenario("book_shelf", "Figs. 1-2"),
    Scenario("table_reach", "Fig. 8"),
    Scenario("low_target", "Fig. 9"),
    Scenario("complex_reach", "Fig. 10 (k1 = 500)", {"k1": 500}),
    Scenario("hoap3_obstacles", "Fig. 11"),
    Scenario("hoap3_marker", "Fig. 12"),
    Scenario("human_obstacles", "Fig. 11, human"),
    Scenario("human_marker", "Fig. 12, human"),
    Scenario("romeo_table", "Fig. 8, Romeo"),
    Scenario("hoap3_box", "(hoap3 example)"),
    # The hand's orientation is planned from the narrow-waist change on (earlier builds
    # ignored it and planned the position alone).
    Scenario("palm_down_reach", "Fig. 8, hand turned", since="orientation"),
]


# --- run properties --------------------------------------------------------------------------


def run_properties(args) -> Dict[str, object]:
    return {
        **base_properties(),
        "numpy": np.__version__,
        "multiskill": ms.__version__,
        "ompl": version("ompl"),
        "example_robot_data": version("example-robot-data"),
        "extension_build": _native._build_profile(),
        "seeds": args.seeds,
        "time_limit_s": args.time_limit,
        "settings_override": args.set,
        "workers": args.workers,
    }


# --- scenarios -------------------------------------------------------------------------------


def _median(xs: List[float]) -> Optional[float]:
    return statistics.median(xs) if xs else None


def run_scenario(sc: Scenario, args, overrides: Dict[str, object]) -> Dict[str, object]:
    path = EXAMPLES / f"{sc.name}.toml"
    h = ms.Scene.load(path).load_humanoid()
    settings = {**sc.settings, **overrides}
    # Through ms.plan_many: serial by default, so that each plan has a core to itself (the
    # times are the planner's own); --workers N plans N at once (the same plans, faster).
    jobs = [ms.Job(str(path), seed=seed, time_limit=args.time_limit, settings=settings, recheck=True) for seed in range(args.seeds)]
    backend = "serial" if args.workers == 1 else "process"
    runs = []
    for b in ms.plan_many(jobs, backend=backend, workers=args.workers, ordered=True, keep_plans=False, progress=False):
        if b.summary.get("stats") is None:
            raise SystemExit(f"{sc.name} seed {b.job.seed}: {b.status}: {b.error}")
        st = b.summary["stats"]
        run = {
            "seed": b.job.seed,
            "status": b.status,
            "time_s": st["time_total"],
            "expansions": st["expansions"],
            "rrt_nodes": st["rrt_nodes"],
            "collision_checks": st["collision_checks"],
            "motions_tried": st["motions_tried"],
        }
        if b.status == "solved":
            skills = [k["skill"] for k in b.summary["skills"]]
            run["skills"] = ",".join(skills)
            run["mobility_skills"] = sum(1 for k in skills if not k.startswith("reach"))
            run["plan_duration_s"] = b.summary["duration"]
            run["recheck"] = b.recheck
        runs.append(run)
    solved = [r for r in runs if r["status"] == "solved"]
    times = [r["time_s"] for r in runs]
    seqs = collections.Counter(r["skills"] for r in solved)
    return {
        "kind": "scenario",
        "scenario": sc.name,
        "figure": sc.figure,
        "model": h.name,
        "settings": settings,
        "seeds": args.seeds,
        "time_limit_s": args.time_limit,
        "solved": len(solved),
        "statuses": dict(collections.Counter(r["status"] for r in runs)),
        "time_median_s": _median(times),
        "time_min_s": min(times),
        "time_max_s": max(times),
        "time_median_solved_s": _median([r["time_s"] for r in solved]),
        "expansions_median": _median([r["expansions"] for r in runs]),
        "rrt_nodes_median": _median([r["rrt_nodes"] for r in runs]),
        "collision_checks_median": _median([r["collision_checks"] for r in runs]),
        "mobility_skills_mean": statistics.mean([r["mobility_skills"] for r in solved]) if solved else None,
        "recheck_failures": sum(1 for r in solved if r["recheck"] is not None),
        "skill_sequences": dict(seqs.most_common()),
        "runs": runs,
    }


def _ms(s: Optional[float]) -> str:
    if s is None:
        return "—"
    return f"{s * 1e3:.0f} ms" if s >= 0.1 else f"{s * 1e3:.1f} ms"


def _n(x: Optional[float]) -> str:
    return "—" if x is None else f"{x:,.0f}"


def scenario_table(rows: List[Dict[str, object]]) -> str:
    lines = [
        "| scenario | figure | model | solved | time median (all) | min | max | median (solved) | expansions | RRT nodes | collision checks | mobility skills (mean) | re-check | other statuses |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    for r in rows:
        other = ", ".join(f"{k} {v}" for k, v in r["statuses"].items() if k != "solved") or "—"
        mob = "—" if r["mobility_skills_mean"] is None else f"{r['mobility_skills_mean']:.1f}"
        recheck = "all pass" if r["recheck_failures"] == 0 else f"{r['recheck_failures']} fail"
        lines.append(
            f"| {r['scenario']} | {r['figure']} | {r['model']} | {r['solved']}/{r['seeds']} | {_ms(r['time_median_s'])} "
            f"| {_ms(r['time_min_s'])} | {_ms(r['time_max_s'])} | {_ms(r['time_median_solved_s'])} | {_n(r['expansions_median'])} "
            f"| {_n(r['rrt_nodes_median'])} | {_n(r['collision_checks_median'])} | {mob} | {recheck} | {other} |"
        )
    return "\n".join(lines)


def sequence_lines(rows: List[Dict[str, object]], top: int = 4) -> str:
    out = []
    for r in rows:
        seqs = r["skill_sequences"]
        if not seqs:
            out.append(f"- **{r['scenario']}**: no solved run")
            continue
        shown = "; ".join(f"`{k}`: {v}" for k, v in list(seqs.items())[:top])
        rest = len(seqs) - top
        out.append(f"- **{r['scenario']}** ({len(seqs)} distinct): {shown}" + (f"; {rest} more" if rest > 0 else ""))
    return "\n".join(out)


# --- the reaching search alone against OMPL RRTConnect -----------------------------------------


ARM = "right_arm"


def arm_problems() -> List[Tuple[str, str, ms.Scene]]:
    """(name, description, scene): arm problems the reach alone solves from the standing pose."""
    complex_reach = ms.Scene.load(EXAMPLES / "complex_reach.toml")
    text = (EXAMPLES / "book_shelf.toml").read_text()
    moved = text.replace("position = [0.0, 0.0]\nyaw_deg = 0.0", "position = [0.30, 0.0]\nyaw_deg = 0.0")
    assert moved != text, "book_shelf.toml's [humanoid] placement changed: update bench/planner.py"
    book_close = ms.Scene.parse(moved, path=str(EXAMPLES / "book_shelf.toml"))
    return [
        ("complex_reach", "examples/complex_reach.toml as shipped", complex_reach),
        ("book_shelf_close", "examples/book_shelf.toml, the human 0.30 m closer (the book within reach)", book_close),
    ]


class ArmValidity:
    """OMPL's validity callback: the 7 arm joints written into the standing pose, checked by
    our scene.check. Counts its calls."""

    def __init__(self, h: ms.Humanoid, scene: ms.Scene, q0: np.ndarray, idx: List[int]):
        self.h, self.scene, self.q, self.idx = h, scene, q0.copy(), np.asarray(idx)
        self.calls = 0

    def __call__(self, state) -> bool:
        self.calls += 1
        q = self.q
        for k, i in enumerate(self.idx):
            q[i] = state[k]
        return self.scene.check(self.h, q, mode="ssff").valid


def run_arm_problem(name: str, desc: str, scene: ms.Scene, args) -> Dict[str, object]:
    from ompl import base as ob
    from ompl import geometric as og

    h = scene.load_humanoid()
    q0 = scene.start(h)
    target = np.asarray(scene.task.target, dtype=float)
    reach = ms.skills.Reach("right").instantiate(h, scene, q0, target)
    assert reach.produced, f"{name}: the goal posture cannot be computed: {reach.reason}"
    q_goal = reach.eval(1.0)
    assert scene.check(h, q_goal, mode="ssff").valid, f"{name}: the goal posture is not valid"
    idx = h.limb_info(ARM)["q_indices"]
    lo, hi = h.joint_limits()

    # Ours: the reaching search alone, the same problem.
    ours = []
    for seed in range(args.ompl_runs):
        r = _native._plan(h, scene, seed=seed, time_limit=args.time_limit, settings={"mobility": False})
        st = r.stats
        # The certification alone: the returned path re-checked at 5 mm / 0.5°, the work our
        # final check does on it, without any search (the best of 3, each from Python with a
        # fresh checker: a little more than the planner pays for it). OMPL's time over this
        # is the most our planner could gain on this path if its search cost nothing.
        cert, recheck_failure = None, None
        if r.status == "solved":
            times = []
            for _ in range(3):
                t = time.perf_counter()
                recheck_failure = r.recheck(h, scene)
                times.append(time.perf_counter() - t)
            cert = None if recheck_failure else min(times)
        ours.append({"seed": seed, "status": r.status, "time_s": st["time_total"], "time_search_s": st["time_manipulation"],
                     "time_post_s": st["time_post"], "time_certify_s": cert, "recheck_failure": recheck_failure,
                     "collision_checks": st["collision_checks"], "rrt_nodes": st["rrt_nodes"]})

    # OMPL RRTConnect in the arm's 7 joints.
    n = len(idx)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for k, i in enumerate(idx):
        bounds.setLow(k, float(lo[i]))
        bounds.setHigh(k, float(hi[i]))
    space.setBounds(bounds)

    def run_ompl(resolution_deg: float) -> List[Dict[str, object]]:
        runs = []
        for seed in range(args.ompl_runs):
            ss = og.SimpleSetup(space)
            fn = ArmValidity(h, scene, q0, idx)
            ss.setStateValidityChecker(fn)
            si = ss.getSpaceInformation()
            si.setStateValidityCheckingResolution(np.radians(resolution_deg) / space.getMaximumExtent())
            start, goal = space.allocState(), space.allocState()
            for k, i in enumerate(idx):
                start[k] = float(q0[i])
                goal[k] = float(q_goal[i])
            ss.setStartAndGoalStates(start, goal)
            ss.setPlanner(og.RRTConnect(si))
            ss.setup()
            fn.calls = 0  # setup() may validate the start and goal: count the search only
            t = time.perf_counter()
            ss.solve(ob.timedPlannerTerminationCondition(args.time_limit))
            wall = time.perf_counter() - t
            runs.append({"seed": seed, "solved": bool(ss.haveExactSolutionPath()), "time_s": wall,
                         "time_ompl_s": ss.getLastPlanComputationTime(), "validity_calls": fn.calls})
        return runs

    resolution = np.radians(1.0) / space.getMaximumExtent()
    peer = run_ompl(1.0)
    # Ours certifies every returned motion at 0.5° per joint; OMPL checked at 0.5° throughout
    # gives its path the same guarantee (it has no separate final check).
    peer_fine = run_ompl(0.5)

    # The callback's own cost: per call, on OMPL's kind of samples (uniform in the joint
    # limits, about as many valid as OMPL's; and the straight segment start → goal).
    rng = np.random.default_rng(1)
    samples = [rng.uniform(lo[idx], hi[idx]) for _ in range(1000)]
    samples += [q0[idx] + s * (q_goal[idx] - q0[idx]) for s in np.linspace(0.0, 1.0, 1000)]

    class _S:  # stands in for an OMPL state: indexable
        def __init__(self, v):
            self.v = v

        def __getitem__(self, k):
            return self.v[k]

    fn = ArmValidity(h, scene, q0, idx)
    states = [_S(list(map(float, s))) for s in samples]
    per_call = []
    for _ in range(5):
        t = time.perf_counter()
        for s in states:
            fn(s)
        per_call.append((time.perf_counter() - t) / len(states))
    cb_us = min(per_call) * 1e6
    qs = []
    for s in samples:
        q = q0.copy()
        q[idx] = s
        qs.append(q)
    t = time.perf_counter()
    for q in qs:
        scene.check(h, q, mode="ssff")
    check_us = (time.perf_counter() - t) / len(qs) * 1e6

    ours_solved = [r for r in ours if r["status"] == "solved"]
    peer_solved = [r for r in peer if r["solved"]]
    ours_t = _median([r["time_s"] for r in ours])
    peer_t = _median([r["time_s"] for r in peer])
    peer_calls = _median([r["validity_calls"] for r in peer])
    peer_fine_t = _median([r["time_s"] for r in peer_fine])
    cert_t = _median([r["time_certify_s"] for r in ours if r["time_certify_s"] is not None])
    return {
        "kind": "arm_problem",
        "problem": name,
        "description": desc,
        "runs": args.ompl_runs,
        "ours_solved": len(ours_solved),
        "ours_time_median_s": ours_t,
        "ours_search_time_median_s": _median([r["time_search_s"] for r in ours]),
        # Over the solved runs whose path passed the re-check (the other medians: all runs).
        "ours_certify_time_median_s": cert_t,
        "ours_recheck_failures": sum(r["recheck_failure"] is not None for r in ours),
        "ours_collision_checks_median": _median([r["collision_checks"] for r in ours]),
        "ours_rrt_nodes_median": _median([r["rrt_nodes"] for r in ours]),
        "ompl_solved": len(peer_solved),
        "ompl_time_median_s": peer_t,
        "ompl_validity_calls_median": peer_calls,
        "ompl_resolution": resolution,
        "callback_us": cb_us,
        "check_from_python_us": check_us,
        "ompl_callback_time_median_s": (peer_calls or 0) * cb_us * 1e-6,
        "ratio_time": (peer_t / ours_t) if ours_t else None,
        # None when the callback's cost, measured apart, is not below OMPL's time (noise).
        "ratio_time_without_callback_cost": ((peer_t - (peer_calls or 0) * cb_us * 1e-6) / ours_t)
        if ours_t and peer_t and peer_t > (peer_calls or 0) * cb_us * 1e-6 else None,
        "ompl_fine_resolution": np.radians(0.5) / space.getMaximumExtent(),
        "ompl_fine_solved": sum(r["solved"] for r in peer_fine),
        "ompl_fine_time_median_s": peer_fine_t,
        "ompl_fine_validity_calls_median": _median([r["validity_calls"] for r in peer_fine]),
        "ratio_time_fine": (peer_fine_t / ours_t) if ours_t and peer_fine_t else None,
        # The most our planner could reach on its path if its search cost nothing: OMPL's time
        # (at 1°; at 0.5°, the same guarantee) over the certification alone.
        "ratio_bound": (peer_t / cert_t) if cert_t and peer_t else None,
        "ratio_bound_fine": (peer_fine_t / cert_t) if cert_t and peer_fine_t else None,
        "ompl_fine_runs": peer_fine,
        "ours_runs": ours,
        "ompl_runs": peer,
    }


def ompl_table(rows: List[Dict[str, object]]) -> str:
    lines = [
        "| arm problem | ours solved | ours median time (search only) | ours collision checks | OMPL RRTConnect solved | OMPL median time "
        "| OMPL validity calls | callback µs/call (check alone) | callback share of OMPL time | OMPL ÷ ours (time) "
        "| (OMPL − callbacks) ÷ ours | OMPL at 0.5°: solved, median time, validity calls | OMPL at 0.5° ÷ ours "
        "| ours: the returned path's re-check alone | OMPL ÷ re-check alone: at 1°, at 0.5° |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]

    def x(v: Optional[float]) -> str:
        return "—" if v is None else f"{v:.1f}×"

    for r in rows:
        share = r["ompl_callback_time_median_s"] / r["ompl_time_median_s"] if r["ompl_time_median_s"] else None
        lines.append(
            f"| {r['problem']} | {r['ours_solved']}/{r['runs']}{f' ({fails} fail the re-check)' if (fails := r['ours_recheck_failures']) else ''} | {_ms(r['ours_time_median_s'])} ({_ms(r['ours_search_time_median_s'])}) "
            f"| {_n(r['ours_collision_checks_median'])} "
            f"| {r['ompl_solved']}/{r['runs']} | {_ms(r['ompl_time_median_s'])} | {_n(r['ompl_validity_calls_median'])} "
            f"| {r['callback_us']:.1f} ({r['check_from_python_us']:.1f}) | {'—' if share is None else f'{share:.0%}'} "
            f"| {x(r['ratio_time'])} | {x(r['ratio_time_without_callback_cost'])} "
            f"| {r['ompl_fine_solved']}/{r['runs']}, {_ms(r['ompl_fine_time_median_s'])}, {_n(r['ompl_fine_validity_calls_median'])} "
            f"| {x(r['ratio_time_fine'])} | {_ms(r['ours_certify_time_median_s'])} "
            f"| {x(r['ratio_bound'])}, {x(r['ratio_bound_fine'])} |"
        )
    return "\n".join(lines)


# --- main ------------------------------------------------------------------------------------


def _parse_set(items: List[str]) -> Dict[str, object]:
    out: Dict[str, object] = {}
    for it in items:
        k, _, v = it.partition("=")
        if not _:
            raise SystemExit(f"--set {it!r}: expected key=value")
        out[k] = json.loads(v) if v not in ("true", "false") else v == "true"
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=100, help="seeds per scenario (default 100)")
    ap.add_argument("--quick", action="store_true", help="10 seeds per scenario and arm problem (a smoke run)")
    ap.add_argument("--time-limit", type=float, default=10.0, help="planning time limit per run, s (default 10)")
    ap.add_argument("--scenarios", default=None, help="comma-separated subset (default: all)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a planner setting for every scenario (repeatable)")
    ap.add_argument("--no-ompl", action="store_true", help="skip the comparison with OMPL")
    ap.add_argument("--no-scenarios", action="store_true", help="only the comparison with OMPL")
    ap.add_argument("--ompl-runs", type=int, default=None, help="runs per arm problem (default: --seeds)")
    ap.add_argument("--allow-debug", action="store_true", help="time a debug build anyway (results are marked)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="results folder (default bench/results)")
    ap.add_argument("--workers", type=int, default=1, help="plan the scenarios' seeds on N processes (ms.plan_many; default 1: times on an idle core)")
    ap.add_argument("--baseline", metavar="REV", help="also plan every scenario with the build of commit REV, alternating, in this run")
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds = 10
    if args.ompl_runs is None:
        args.ompl_runs = args.seeds
    overrides = _parse_set(args.set)

    profile = _native._build_profile()
    if profile != "release":
        msg = f"the multiskill extension is a {profile} build; rebuild with `maturin develop --release`"
        if not args.allow_debug:
            print(f"error: {msg} (or pass --allow-debug).", file=sys.stderr)
            return 2
        print(f"warning: {msg}; results are marked extension_build={profile!r}.", file=sys.stderr)
    if not args.no_ompl:
        try:
            from ompl import util as ou
        except ImportError as e:
            print(f"error: OMPL is missing ({e}): pip install ompl, or pass --no-ompl", file=sys.stderr)
            return 2
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        ou.RNG.setSeed(1)  # once, before any planner exists: OMPL's runs are then repeatable

    props = run_properties(args)
    t0 = time.time()
    chosen = SCENARIOS
    if args.scenarios:
        names = [s.strip() for s in args.scenarios.split(",") if s.strip()]
        unknown = set(names) - {s.name for s in SCENARIOS}
        if unknown:
            print(f"error: unknown scenarios {sorted(unknown)}; known: {[s.name for s in SCENARIOS]}", file=sys.stderr)
            return 2
        chosen = [s for s in SCENARIOS if s.name in names]

    rows: List[Dict[str, object]] = []
    if not args.no_scenarios:
        for sc in chosen:
            t = time.time()
            try:
                row = run_scenario(sc, args, overrides)
            except ms.MissingPackageError as e:
                print(f"note: {sc.name} skipped: {e}", file=sys.stderr)
                continue
            row["wall_s"] = round(time.time() - t, 1)
            rows.append(row)
            print(f"{sc.name}: solved {row['solved']}/{row['seeds']}, median {_ms(row['time_median_s'])} ({row['wall_s']} s)", file=sys.stderr)

    base_rows: List[Dict[str, object]] = []
    if args.baseline:
        import _baseline

        comparable = [s for s in chosen if s.since is None]
        base_rows = _baseline.compare(args.baseline, comparable, EXAMPLES, args.seeds, args.time_limit, overrides)

    arm_rows: List[Dict[str, object]] = []
    if not args.no_ompl:
        for name, desc, scene in arm_problems():
            t = time.time()
            row = run_arm_problem(name, desc, scene, args)
            row["wall_s"] = round(time.time() - t, 1)
            arm_rows.append(row)
            print(f"{name}: ours {_ms(row['ours_time_median_s'])}, OMPL {_ms(row['ompl_time_median_s'])} ({row['wall_s']} s)", file=sys.stderr)

    props["load_avg_1min_end"] = os.getloadavg()[0]
    props["wall_s"] = round(time.time() - t0, 1)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "planner.jsonl", "a") as f:
        for r in rows + base_rows + arm_rows:
            f.write(json.dumps({**r, "run": props}) + "\n")

    head = (
        f"{props['date']}, commit {(props['git_commit'] or '?')[:7]}{' (dirty)' if props['git_dirty'] else ''}, "
        f"extension build **{profile}**; {props['cpu']}, {props['cores']} cores (load {props['load_avg_1min_start']:.1f} at start, "
        f"{props['load_avg_1min_end']:.1f} at end); Python {props['python']}, numpy {props['numpy']}, ompl {props['ompl']}; "
        f"time limit {args.time_limit:g} s; whole run {props['wall_s']:.0f} s."
        + (f" Settings changed for every scenario: {overrides}." if overrides else "")
    )
    parts = [f"# Planner benchmark (`bench/planner.py`)\n\n{head}\n"]
    if rows:
        parts.append(
            f"## Scenarios, {args.seeds} seeds each\n\nPlanning time is the planner's own `time_total`; "
            "expansions, RRT nodes and collision checks are medians over all runs; re-check: every solved plan "
            "re-validated at 5 mm / 0.5° by `PlanResult.recheck`.\n\n" + scenario_table(rows)
            + "\n\nMost frequent skill sequences (solved runs):\n\n" + sequence_lines(rows) + "\n"
        )
    if base_rows:
        parts.append(
            f"## Against the build of {args.baseline}, {args.seeds} seeds each\n\nBoth builds plan each seed in their own "
            "worker process through the same Python call, alternating which goes first; time is the planner's own "
            "`time_total` (median over all runs).\n\n" + _baseline.table(base_rows) + "\n"
        )
    if arm_rows:
        parts.append(
            f"## The reaching search alone against OMPL RRTConnect, {args.ompl_runs} runs each\n\n"
            "Same start (standing) and goal arm posture, same validity function: ours calls it in Rust "
            "(`settings={\"mobility\": False}`: the bidirectional RRT in the reach skill's parameter space, plus "
            "its shortcutting and final re-check at 5 mm / 0.5°, all included in its time and checks; in brackets the "
            "search alone, `time_manipulation`); OMPL's RRTConnect in the "
            "7 right-arm joints calls it from Python (`scene.check(h, q, mode=\"ssff\")` through a callback). "
            "OMPL pays a Python crossing per check: the callback's own cost is measured separately "
            "(µs per call, in brackets our check alone from Python) and multiplied by OMPL's call count; "
            "the next column takes it out of OMPL's time. OMPL: no path simplification; ours: shortcut on. "
            "OMPL checks motions at 1° of joint-space distance; ours certifies its returned path at 0.5°, so two "
            "columns run OMPL at 0.5° throughout, which gives its path the same guarantee. The last two: the time to "
            "re-check our returned path at 5 mm / 0.5° (`PlanResult.recheck`, no search; best of 3, over the solved runs), "
            "and OMPL's times over it: the most our planner could gain on that path if its search cost nothing.\n\n"
            + ompl_table(arm_rows) + "\n"
        )
    (args.out / "planner.md").write_text("\n".join(parts))
    print("\n".join(parts))
    sys.stdout.flush()
    sys.stderr.flush()
    # nanobind (OMPL's bindings) prints reference-leak warnings at interpreter exit: skip them.
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
