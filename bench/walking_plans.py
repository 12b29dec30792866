"""Whole plans on the walking scenes (issue 16, docs/walking.md): the planner with its default
skill base (the walk included, in its dynamic gait, its straight runs in that gait's longer
steps) against the same planner with the walk in the static gait (`dynamic_gait=False`: a
weight shift and a step per footstep), with the footstep plan's own steps throughout
(`long_steps=False`, the default until session 21), and without the walk (reach, balance and step only: the skill base before the walk), in the
same run, seed by seed.

    python bench/walking_plans.py [--seeds 10] [--time-limit 5] [--scenes human_pillar,...] [--ways with,static]

Every scene of examples/walking/ (human and hoap3) is planned from seed 0 to N-1 both ways
with `ms.plan(..., time_limit=T)`. Reported per scene and way: plans solved, planning time
median and 95th percentile (wall clock of `ms.plan`, the search's own time included), and the quality of the solved plans (`plan.quality()`): how many
end in double support, the largest trunk lean while stepping, the largest swing-foot slide
within 5 mm of the floor, the motion's median duration and the walk's median step period
(one swing's start to the next's). Writes bench/results/walking_plans.jsonl (one line per scene and
way, with the run's properties) and bench/results/walking_plans.md; prints the table.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import multiskill as ms
from _runinfo import base_properties

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results"


def without_walk(task_hand: str):
    """The skill base before the walk: a reach per allowed hand, balance, step."""
    hands = ["right", "left"] if task_hand == "either" else [task_hand]
    return [ms.skills.Reach(hand) for hand in hands] + [ms.skills.Balance(), ms.skills.Step()]


# Each way's planner settings.
WAYS = {"with": {}, "static": {"dynamic_gait": False}, "short": {"long_steps": False}, "without": {}}


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))] if xs else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--time-limit", type=float, default=5.0)
    ap.add_argument("--scenes", default="", help="comma-separated scene names (default: all of examples/walking/)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--ways", default="with,static,without", help="with: the default skill base; static: its walk in the static gait; short: its walk in the footstep plan's own steps (long_steps=False); without: no walk (default with,static,without)")
    args = ap.parse_args()
    ways = [w.strip() for w in args.ways.split(",")]
    if not ways or any(w not in WAYS for w in ways):
        ap.error(f"--ways: {', '.join(repr(w) for w in WAYS)}, comma-separated; got {args.ways!r}")
    paths = sorted((ROOT / "examples" / "walking").glob("*.toml"))
    if args.scenes:
        wanted = set(args.scenes.split(","))
        paths = [p for p in paths if p.stem in wanted]
    props = base_properties()
    rows = []
    models = {}
    for path in paths:
        scene = ms.Scene.load(path)
        h = scene.load_humanoid()
        model = h.name
        h = models.setdefault(model, h)
        hand = scene.task.hand
        names = {"with": "with walk", "static": "static walk", "short": "short steps", "without": "without walk"}
        for way, w in [(names[w], w) for w in ways]:
            skills = without_walk(hand) if w == "without" else None
            settings = WAYS[w]
            # Once, so that the walking lattices (made once per model, settings and process)
            # are not timed.
            ms.plan(h, scene, seed=0, time_limit=args.time_limit, skills=skills, **settings)
            times, solved, ssff, lean, slide, motion, period = [], 0, 0, [], [], [], []
            for seed in range(args.seeds):
                t0 = time.perf_counter()
                plan = ms.plan(h, scene, seed=seed, time_limit=args.time_limit, skills=skills, **settings)
                times.append(time.perf_counter() - t0)
                if not plan.solved:
                    continue
                solved += 1
                q = plan.quality()
                ssff += bool(q["ends_in_double_support"])
                lean.append(q["max_lean_stepping_deg"] or 0.0)
                slide.append(q["max_swing_slide_mm"] or 0.0)
                motion.append(plan.duration)
                period += [k["step_period_s"] for k in q["steps"] if k["skill"] == "walk" and k["step_period_s"] is not None]
            row = {
                "scene": path.stem, "model": model, "way": way, "seeds": args.seeds, "solved": solved,
                "time_median_s": statistics.median(times), "time_p95_s": pct(times, 0.95),
                "ends_ssff": ssff, "max_lean_stepping_deg": max(lean) if lean else None,
                "max_slide_mm": max(slide) if slide else None, "time_limit_s": args.time_limit,
                "motion_median_s": statistics.median(motion) if motion else None,
                "step_period_median_s": statistics.median(period) if period else None,
                **props,
            }
            rows.append(row)
            print(f"{path.stem:22s} {way:13s} solved {solved:2d}/{args.seeds}  median {row['time_median_s'] * 1e3:7.0f} ms  "
                  f"p95 {row['time_p95_s'] * 1e3:7.0f} ms  ssff {ssff}/{solved}  lean {row['max_lean_stepping_deg']}  slide {row['max_slide_mm']}  "
                  f"motion {row['motion_median_s']} s  step period {row['step_period_median_s']} s",
                  flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "walking_plans.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    fmt = lambda x, d=0: "-" if x is None else f"{x:,.{d}f}"
    lines = [
        "| scene | way | solved | time median / p95 (ms) | ends in ssff | max lean stepping (°) | max slide (mm) | motion median (s) | step period median (s) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['way']} | {r['solved']}/{r['seeds']} | {fmt(r['time_median_s'] * 1e3)} / {fmt(r['time_p95_s'] * 1e3)} | "
            f"{r['ends_ssff']}/{r['solved']} | {fmt(r['max_lean_stepping_deg'], 1)} | {fmt(r['max_slide_mm'], 1)} | "
            f"{fmt(r['motion_median_s'], 1)} | {fmt(r['step_period_median_s'], 2)} |"
        )
    lines.append("")
    lines.append(
        f"Time limit {args.time_limit:g} s, {args.seeds} seeds per scene and way, in one run; commit {(props.get('git_commit') or '')[:7]}, "
        f"{props.get('cpu')}, load {props.get('load_avg_1min_start'):.1f} at the start, {props.get('date')}."
    )
    (args.out / "walking_plans.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
