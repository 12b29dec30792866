"""Plan quality (issue 16, docs/walking.md) over many seeds on every shipped human scene: how
many plans end in double support (`ssff`), how far the trunk leans while stepping, how far a
swing foot slides within 5 mm of the floor (`plan.quality()`).

    python bench/quality.py [--seeds 100] [--time-limit 10] [--scenes table_reach,...] [--out DIR]

The scenes: `examples/*.toml` whose model is the human, and `examples/walking/human_*.toml`.
Each is planned from seed 0 to N-1 with the default skill base. Reported per scene: plans
solved, planning time median (wall clock of `ms.plan`), and of the solved plans: how many end
in `ss..`, how many lean more than 15 deg while stepping (and the largest lean), how many slide
more than 1 mm (and the largest slide). Writes DIR/quality.jsonl (one line per scene, with the
run's properties) and DIR/quality.md (default DIR: bench/results); prints the table.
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

#: The issue's bars: the trunk within 15 deg of upright while stepping; a slide of more than
#: a millimetre (the walk's swings slide a tenth of one: sampling) counts as sliding.
LEAN_LIMIT_DEG = 15.0
SLIDE_LIMIT_MM = 1.0


def human_scenes():
    """The shipped scenes whose model is the built-in human."""
    paths = []
    for p in sorted((ROOT / "examples").glob("*.toml")) + sorted((ROOT / "examples" / "walking").glob("human_*.toml")):
        try:
            scene = ms.Scene.load(p)
        except ms.errors.MultiskillError:
            continue
        if scene.load_humanoid().name == "human":
            paths.append(p)
    return paths


def measure(path: Path, seeds: int, time_limit: float, h=None):
    """The quality figures of one scene over seeds 0..seeds-1."""
    scene = ms.Scene.load(path)
    h = h or scene.load_humanoid()
    times, solved, ssff, lean_over, slide_over = [], 0, 0, 0, 0
    leans, slides, expansions, finals = [], [], [], {}
    for seed in range(seeds):
        t0 = time.perf_counter()
        plan = ms.plan(h, scene, seed=seed, time_limit=time_limit)
        times.append(time.perf_counter() - t0)
        expansions.append(plan.stats["expansions"])
        if not plan.solved:
            continue
        solved += 1
        q = plan.quality()
        finals[q["final_mode"]] = finals.get(q["final_mode"], 0) + 1
        ssff += bool(q["ends_in_double_support"])
        leans.append(q["max_lean_stepping_deg"])
        slides.append(q["max_swing_slide_mm"])
        lean_over += q["max_lean_stepping_deg"] > LEAN_LIMIT_DEG
        slide_over += q["max_swing_slide_mm"] > SLIDE_LIMIT_MM
    return {
        "scene": path.stem, "seeds": seeds, "solved": solved, "time_median_s": statistics.median(times),
        "expansions_median": statistics.median(expansions), "ends_ss": ssff, "final_modes": finals,
        "lean_over": lean_over, "max_lean_stepping_deg": max(leans) if leans else None,
        "slide_over": slide_over, "max_slide_mm": max(slides) if slides else None, "time_limit_s": time_limit,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--scenes", default="", help="comma-separated scene names (default: every shipped human scene)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    paths = human_scenes()
    if args.scenes:
        wanted = set(args.scenes.split(","))
        paths = [p for p in paths if p.stem in wanted]
    props = base_properties()
    rows = []
    for path in paths:
        row = {**measure(path, args.seeds, args.time_limit), **props}
        rows.append(row)
        print(f"{row['scene']:22s} solved {row['solved']:3d}/{row['seeds']}  median {row['time_median_s'] * 1e3:6.0f} ms  "
              f"ss {row['ends_ss']}/{row['solved']} {row['final_modes']}  lean>15 {row['lean_over']} (max {row['max_lean_stepping_deg']})  "
              f"slide>1mm {row['slide_over']} (max {row['max_slide_mm']})", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "quality.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    fmt = lambda x, d=1: "-" if x is None else f"{x:,.{d}f}"
    lines = [
        "| scene | solved | time median (ms) | ends in `ss` | lean > 15° stepping (max °) | slide > 1 mm (max mm) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['solved']}/{r['seeds']} | {fmt(r['time_median_s'] * 1e3, 0)} | {r['ends_ss']}/{r['solved']} | "
            f"{r['lean_over']} ({fmt(r['max_lean_stepping_deg'])}) | {r['slide_over']} ({fmt(r['max_slide_mm'])}) |"
        )
    tot = lambda k: sum(r[k] for r in rows)
    lines.append(f"| all | {tot('solved')}/{tot('seeds')} | | {tot('ends_ss')}/{tot('solved')} | {tot('lean_over')} | {tot('slide_over')} |")
    lines.append("")
    lines.append(
        f"Time limit {args.time_limit:g} s, {args.seeds} seeds per scene; commit {(props.get('git_commit') or '')[:7]}, "
        f"{props.get('cpu')}, load {props.get('load_avg_1min_start'):.1f} at the start, {props.get('date')}."
    )
    (args.out / "quality.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
