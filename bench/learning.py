"""Attractor-guided planning from a task memory (paper §4.1-4.2, issue 14) against planning
from scratch, on the learning families (ms.scenarios, docs/scenarios.md), in one run.

    python bench/learning.py                       # 100 queries per family
    python bench/learning.py --queries 40 --train 20   # a shorter run

Per family: a memory is filled by planning the base scene (seeds 0..S-1) and `--train` mixed
variations (generator seed 1) from scratch with `learn=True`, `--train-time-limit` (10 s,
`multiskill learn`'s default) each. Then `--queries` further mixed
variations (generator seed 2: obstacles moved, an obstacle added on the old path, the target
moved, the scene placed elsewhere) are each planned, with the same seed, three ways:

- `scratch`: Algorithm 1 alone (the baseline, in the same run);
- `start_goal`: guided by the remembered task nearest by start and goal alone (OMPL
  Lightning's retrieval rule: no obstacle term, no re-scoring), the ablation;
- `similarity`: guided by the paper's local-obstacle similarity, re-scored by blocked
  attractor segments;

and once more `similarity` with a memory of *another* family (nothing similar stored: its
tasks are beyond `learning.SIMILAR_WITHIN`, so the plan is made from scratch after the query),
the cost of a miss: another family of the same model where there is one (its tasks pass the
pre-filter and are scored, then refused), else of another model (hoap3_window: the human's
window, whose tasks the pre-filter's model key already leaves out). The memory is not changed by the queries. Reach only (`mobility=False`):
the families are reach tasks.

Whole-body tasks (on by default; `--no-whole-body`, `--whole-body-only`): each shipped human
scene whose plan steps or balances, and each human walking scene (examples/walking/), is
learned once (seed 0), then planned from `--placements` placements elsewhere in the room (the
whole scene moved and turned rigidly, 1-3 m away), seed 1000+i, from scratch and with the
memory (its attractors and its stance: the remembered mobility motions replayed,
`stats["hint_motions"]`; a remembered walk made again from its footsteps, no footstep
search, `stats["hint_memos"]`). Every solved plan is re-checked (`plan.recheck()`, untimed).

Reported per family and way: success, median and p95 planning time (wall clock, the memory
query included), median reach-search collision checks (`stats["reach_checks"]`), median RRT
nodes, median memory query time, and the ratios to scratch. Results: bench/results/learning.md,
and one JSON line per query in bench/results/learning.jsonl.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import multiskill as ms
from multiskill import learning

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runinfo  # noqa: E402

WAYS = ("scratch", "start_goal", "similarity", "miss")


def _plan(h, scene, seed, time_limit, memory=None, retrieval="similarity"):
    t0 = time.perf_counter()
    qt = 0.0
    if memory is not None:
        t1 = time.perf_counter()
        learning.query(memory, h, scene, retrieval=retrieval)
        qt = time.perf_counter() - t1
    p = ms.plan(h, scene, seed=seed, time_limit=time_limit, memory=memory, retrieval=retrieval, mobility=False)
    wall = time.perf_counter() - t0 - qt  # the query above was a measurement, not part of the plan
    return p, wall, qt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--train", type=int, default=20)
    ap.add_argument("--base-seeds", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=5.0)
    # Filling the memory is offline work (`multiskill learn`); a training plan that runs out
    # of time leaves no record, so its limit bounds what can be learnt. hoap3_window's base
    # scene takes 3-4 s from scratch on an idle machine: under a 5 s limit, how many of its
    # base plans were remembered (often none) depended on the machine's load. The default is
    # `multiskill learn`'s own (10 s per plan).
    ap.add_argument("--train-time-limit", type=float, default=10.0)
    ap.add_argument("--families", nargs="*", default=None)
    ap.add_argument("--placements", type=int, default=10)
    ap.add_argument("--no-whole-body", action="store_true")
    ap.add_argument("--whole-body-only", action="store_true", help="the whole-body part alone (results not written)")
    args = ap.parse_args()
    if args.whole_body_only:
        # The whole-body part alone, its records appended to results/learning.jsonl.
        for r in whole_body(args, _runinfo.base_properties(), Path(__file__).resolve().parent / "results"):
            print(r)
        return
    info = _runinfo.base_properties()
    fams = args.families or ms.scenarios.families()
    tmp = tempfile.mkdtemp()
    memories = {}
    remembered = {}
    for name in ms.scenarios.families():
        fam = ms.scenarios.family(name)
        h = fam.humanoid()
        mem = ms.Memory(os.path.join(tmp, f"{name}.db"))
        base_solved = 0
        for s in range(args.base_seeds):
            base_solved += ms.plan(h, fam.scene(), seed=s, time_limit=args.train_time_limit, memory=mem, learn=True, mobility=False).solved
        for v in fam.variations(args.train, seed=1, kind="mixed"):
            ms.plan(h, v.scene, seed=0, time_limit=args.train_time_limit, memory=mem, learn=True, mobility=False)
        memories[name] = mem
        remembered[name] = (len(mem), base_solved)
        print(f"{name}: {len(mem)} tasks remembered ({base_solved} of {args.base_seeds} base plans)", flush=True)
    rows = []
    all_runs: list = []
    miss_memory: dict = {}
    out = Path(__file__).resolve().parent / "results"
    with open(out / "learning.jsonl", "a") as log:
        for name in fams:
            fam = ms.scenarios.family(name)
            h = fam.humanoid()
            others = [f for f in memories if f != name]
            same_model = [f for f in others if ms.scenarios.family(f).humanoid().name == h.name]
            other_name = (same_model or others)[0]
            other = memories[other_name]
            miss_memory[name] = other_name
            per = {w: [] for w in WAYS}
            for i, v in enumerate(fam.variations(args.queries, seed=2, kind="mixed")):
                seed = 1000 + i
                runs = {
                    "scratch": _plan(h, v.scene, seed, args.time_limit),
                    "start_goal": _plan(h, v.scene, seed, args.time_limit, memories[name], "start_goal"),
                    "similarity": _plan(h, v.scene, seed, args.time_limit, memories[name], "similarity"),
                    "miss": _plan(h, v.scene, seed, args.time_limit, other, "similarity"),
                }
                for w, (p, wall, qt) in runs.items():
                    r = {"family": name, "kind": v.kind, "query": i, "way": w, "solved": p.solved, "time_s": wall, "query_s": qt,
                         "reach_checks": p.stats["reach_checks"], "rrt_nodes": p.stats["rrt_nodes"],
                         "guided": p.guided_by is not None, **info}
                    per[w].append(r)
                    log.write(json.dumps(r) + "\n")
                print(f"{name} {i:3d} {v.kind:7s} " + " ".join(f"{w}={runs[w][1]*1e3:7.1f}ms/{runs[w][0].stats['reach_checks']:6d}" for w in WAYS), flush=True)
            all_runs.append([r for w in WAYS for r in per[w]])
            base = per["scratch"]
            for w in WAYS:
                rs = per[w]
                med = lambda k: statistics.median(r[k] for r in rs)  # noqa: E731
                rows.append({
                    "family": name, "way": w, "runs": len(rs), "solved": sum(r["solved"] for r in rs),
                    "time_median_s": med("time_s"), "time_p95_s": float(np.percentile([r["time_s"] for r in rs], 95)),
                    "checks_median": med("reach_checks"), "nodes_median": med("rrt_nodes"), "query_median_ms": 1e3 * med("query_s"),
                    "time_ratio": statistics.median(r["time_s"] for r in base) / med("time_s"),
                    "checks_ratio": statistics.median(r["reach_checks"] for r in base) / max(1, med("reach_checks")),
                    "p95_ratio": float(np.percentile([r["time_s"] for r in rs], 95)) / float(np.percentile([r["time_s"] for r in base], 95)),
                })
    whole = [] if args.no_whole_body else whole_body(args, info, out)
    kinds = by_kind([r for w in all_runs for r in w])
    lines = [
        "# bench/learning.py", "",
        ", ".join(f"{k}: {v}" for k, v in info.items()), "",
        f"{args.queries} mixed variations per family (generator seed 2), memory of {args.base_seeds} base plans + {args.train} variations (seed 1), "
        f"planned with learn=True under {args.train_time_limit} s each (solved ones are remembered: "
        + ", ".join(f"{n} {k} tasks, {b} of {args.base_seeds} base plans" for n, (k, b) in remembered.items()) + "); "
        f"queries' time limit {args.time_limit} s; reach only. Ratios: scratch's median / this way's (higher is better); p95 ratio: this way's / scratch's. "
        f"The miss way's memory (nothing similar): " + ", ".join(f"{a}: {b}'s" for a, b in miss_memory.items()) + ".", "",
        "| family | way | solved | time median / p95 (s) | reach checks median | RRT nodes median | query median (ms) | time × | checks × | p95 / scratch |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['family']} | {r['way']} | {r['solved']}/{r['runs']} | {r['time_median_s']:.3f} / {r['time_p95_s']:.2f} | {r['checks_median']:.0f} | "
                     f"{r['nodes_median']:.0f} | {r['query_median_ms']:.2f} | {r['time_ratio']:.1f} | {r['checks_ratio']:.1f} | {r['p95_ratio']:.2f} |")
    lines += ["", "Targets (issue 14), per family, against scratch in this run:", ""] + targets(rows)
    lines += ["", "By variation kind (all families):", ""] + kinds
    if whole:
        lines += ["", f"Whole-body tasks: each scene learned once (seed 0, {args.train_time_limit} s), then planned from {args.placements} placements elsewhere in the room "
                  f"(the whole scene, body, target and obstacles, moved 1-3 m and turned; seeds 1000+), from scratch and with the memory, time limit {args.time_limit} s. "
                  "Time: the whole `ms.plan` call (the memory's query included); an unsolved plan counts its time (up to the limit). "
                  "Re-checked: solved plans that pass `plan.recheck()` at the final resolution (not timed). "
                  "Walks: plans with a walk; from memo: plans whose remembered walk was made again from its footsteps (no footstep search). "
                  "time ×: scratch's median / this way's.", "",
                  "| scene | way | solved | re-checked | walks / from memo | time median / p95 (s) | expansions median | reach checks median | hint motions median | time × |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in whole:
            lines.append(f"| {r['scene']} | {r['way']} | {r['solved']}/{r['runs']} | {r['rechecked']} | {r['walks']} / {r['memo_walks']} | {r['time_median_s']:.3f} / {r['time_p95_s']:.3f} | "
                         f"{r['expansions_median']:.0f} | {r['checks_median']:.0f} | {r['hints_median']:.0f} | {r['time_ratio']:.1f} |")
        walking = [r for r in whole if r["way"] == "memory" and r["scene"].startswith("walking/")]
        if walking:
            ratios = [r["time_ratio"] for r in walking]
            per_scene = ", ".join(f"{r['scene'].split('/')[-1]} {r['time_ratio']:.1f}" for r in walking)
            met = sum(x >= 10 for x in ratios)
            lines += ["", f"Walking scenes, memory against scratch, time × per scene: {per_scene}; median {statistics.median(ratios):.1f}, "
                      f"least {min(ratios):.1f} (≥ 10 on {met} of {len(ratios)} scenes)."]
    text = "\n".join(lines) + "\n"
    (out / "learning.md").write_text(text)
    print(text)


def targets(rows) -> list:
    """Issue 14's targets: the similarity way >= 10x fewer median reach checks and >= 5x less
    median time than scratch, success no lower; the miss way's median time within 1.1x of
    scratch's and its p95 within 1.2x."""
    out = ["| family | similarity: checks × (≥ 10) | time × (≥ 5) | solved (≥ scratch's) | miss: median / scratch (≤ 1.1) | p95 / scratch (≤ 1.2) | all met |",
           "|---|---|---|---|---|---|---|"]
    for fam in dict.fromkeys(r["family"] for r in rows):
        by = {r["way"]: r for r in rows if r["family"] == fam}
        sim, miss, base = by["similarity"], by["miss"], by["scratch"]
        miss_median = 1.0 / miss["time_ratio"]
        checks = [sim["checks_ratio"] >= 10, sim["time_ratio"] >= 5, sim["solved"] >= base["solved"], miss_median <= 1.1, miss["p95_ratio"] <= 1.2]
        mark = lambda ok: "" if ok else " (NOT met)"  # noqa: E731
        out.append(f"| {fam} | {sim['checks_ratio']:.1f}{mark(checks[0])} | {sim['time_ratio']:.1f}{mark(checks[1])} | {sim['solved']} vs {base['solved']}{mark(checks[2])} | "
                   f"{miss_median:.2f}{mark(checks[3])} | {miss['p95_ratio']:.2f}{mark(checks[4])} | {'yes' if all(checks) else 'no'} |")
    return out


def by_kind(records) -> list:
    """The per-query records summed up by variation kind and way (all families together):
    where the paper's similarity and start/goal retrieval part (an obstacle added on the old
    path)."""
    groups: dict = {}
    for r in records:
        groups.setdefault((r["kind"], r["way"]), []).append(r)
    lines = ["| kind | way | runs | solved | time median (s) | reach checks median |", "|---|---|---|---|---|---|"]
    for kind in ("moved", "added", "target", "placed"):
        for way in WAYS:
            rs = groups.get((kind, way), [])
            if rs:
                lines.append(f"| {kind} | {way} | {len(rs)} | {sum(r['solved'] for r in rs)} | {statistics.median(r['time_s'] for r in rs):.3f} | "
                             f"{statistics.median(r['reach_checks'] for r in rs):.0f} |")
    return lines


WHOLE_BODY_SCENES = ("table_reach", "book_shelf", "low_target", "human_obstacles", "human_marker")
#: The human walking scenes (examples/walking/): targets across the room, a walk (a footstep
#: search and its steps) from scratch; the memory replays the remembered walk's footsteps.
WALKING_SCENES = tuple(f"walking/{p.stem}" for p in sorted((Path(__file__).resolve().parents[1] / "examples" / "walking").glob("human_*.toml")))


def _placed(scene, rng):
    """The scene moved and turned rigidly on the floor, 1-3 m from where it was."""
    from multiskill.scenarios import _SceneDoc

    d = _SceneDoc.of(scene)
    r, a, yaw = rng.uniform(1.0, 3.0), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)
    M = np.eye(4)
    M[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    M[:2, 3] = [r * np.cos(a), r * np.sin(a)]
    d.transform(M)
    return ms.Scene.parse(d.toml())


def whole_body(args, info, out):
    h = ms.Humanoid.builtin("human")
    rows = []
    tmp = tempfile.mkdtemp()
    with open(out / "learning.jsonl", "a") as log:
        for name in WHOLE_BODY_SCENES + WALKING_SCENES:
            scene = ms.Scene.load(Path(__file__).resolve().parents[1] / "examples" / f"{name}.toml")
            mem = ms.Memory(os.path.join(tmp, f"{name.replace('/', '_')}.db"))
            first = ms.plan(h, scene, seed=0, time_limit=args.train_time_limit, memory=mem, learn=True)
            rng = np.random.default_rng(5)
            per = {"scratch": [], "memory": []}
            for i in range(args.placements):
                placed = _placed(scene, rng)
                for way, memory in (("scratch", None), ("memory", mem)):
                    t0 = time.perf_counter()
                    p = ms.plan(h, placed, seed=1000 + i, time_limit=args.time_limit, memory=memory)
                    wall = time.perf_counter() - t0
                    # Certified in the plan already; re-checked here too (not timed), at the
                    # final resolution, so that a replayed plan is seen to hold.
                    recheck_ok = p.solved and p.recheck() is None
                    r = {"scene": name, "way": way, "placement": i, "solved": p.solved, "recheck_ok": recheck_ok, "time_s": wall,
                         "expansions": p.stats["expansions"], "reach_checks": p.stats["reach_checks"], "hints": p.stats["hint_motions"],
                         "hint_memos": p.stats["hint_memos"], "skills": [s["skill"] for s in p.skills],
                         "learned_skills": [s["skill"] for s in first.skills], **info}
                    per[way].append(r)
                    log.write(json.dumps(r) + "\n")
            base = statistics.median(r["time_s"] for r in per["scratch"])
            for way, rs in per.items():
                med = lambda k: statistics.median(r[k] for r in rs)  # noqa: E731
                rows.append({"scene": name, "way": way, "runs": len(rs), "solved": sum(r["solved"] for r in rs), "rechecked": sum(r["recheck_ok"] for r in rs),
                             "walks": sum("walk" in r["skills"] for r in rs), "memo_walks": sum(r["hint_memos"] > 0 for r in rs), "time_median_s": med("time_s"),
                             "time_p95_s": float(np.percentile([r["time_s"] for r in rs], 95)), "expansions_median": med("expansions"),
                             "checks_median": med("reach_checks"), "hints_median": med("hints"), "time_ratio": base / med("time_s")})
            print(f"{name}: scratch {base*1e3:.1f} ms, memory {rows[-1]['time_median_s']*1e3:.1f} ms", flush=True)
    return rows


if __name__ == "__main__":
    main()
