"""Walking benchmark (issue 16, docs/walking.md): the walk's footstep planning (ARA* under its
budget) against a reference A* with ε = 1 on the same lattice, on the walking scenes
(examples/walking/, human and hoap3) over seeds (each seed draws the walk's goal stance) and
on random pillar layouts.

    python bench/walking.py [--seeds 20] [--layouts 100] [--plan-layouts 10]     # from the repository root

Runs the Rust half (`cargo bench -p multiskill --bench walking`), prints a table and writes
bench/results/walking.jsonl (with machine details) and bench/results/walking.md. Reported:
the median planning time of the walks up to 6 m / 30 steps (the target: ≤ 100 ms), the step
count over the reference's (target: ≤ 1.15×), whether the same seed gave the same
footsteps, and the random layouts solved (where the reference finds a plan: a path exists) or the
status when none is found: by the walk's footstep search alone, and (`--plan-layouts`) as
whole tasks by the planner, where a walk that went only part of the way is finished by
another walk or by the step skill.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

from _runinfo import cpu_model, git

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds per walking scene (default 20)")
    ap.add_argument("--layouts", type=int, default=100, help="random pillar layouts (default 100)")
    ap.add_argument("--plan-layouts", type=float, default=10.0, metavar="SECONDS",
                    help="also plan each layout's whole task (multi-skill planner, default skills) under this time limit; 0: footsteps only (default 10)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="results folder (default bench/results)")
    args = ap.parse_args()
    scenes = sorted(str(p) for p in (ROOT / "examples" / "walking").glob("*.toml"))
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "multiskill", "--bench", "walking", "--", "--seeds", str(args.seeds), "--layouts", str(args.layouts), "--plan-layouts", str(args.plan_layouts), *scenes],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout
    rows = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    solved = [r for r in rows if r["status"] == "solved"]
    walks = [r for r in solved if r["distance_m"] <= 6.0 and r["steps"] <= 30]
    compared = [r for r in solved if r["reference_steps"] > 0]
    ratios = [r["steps"] / r["reference_steps"] for r in compared]
    layouts = [r for r in rows if r["layout"] is not None]
    # A path exists where the reference found a plan, proven optimal or not (its budget can
    # run out between the first plan and the proof: its steps are then not compared).
    exists = [r for r in layouts if r["reference_status"] == "solved"]
    summary = {
        "machine": {"cpu": cpu_model(), "commit": git("rev-parse", "--short", "HEAD")},
        "walks": len(rows),
        "solved": len(solved),
        "median_plan_ms_upto_6m_30_steps": statistics.median(r["plan_ms"] for r in walks) if walks else None,
        "median_reference_ms_same_walks": statistics.median(r["reference_ms"] for r in walks) if walks else None,
        "walks_upto_6m_30_steps": len(walks),
        "median_step_ratio": statistics.median(ratios) if ratios else None,
        "max_step_ratio": max(ratios) if ratios else None,
        "within_1_15": sum(x <= 1.15 for x in ratios),
        "compared": len(ratios),
        "deterministic": all(r["deterministic"] for r in rows),
        "layouts": len(layouts),
        "layouts_with_a_path": len(exists),
        "layouts_with_a_path_solved": sum(r["status"] == "solved" for r in exists),
        "layout_statuses": {s: sum(r["status"] == s for r in layouts) for s in sorted({r["status"] for r in layouts})},
    }
    planned = [r for r in layouts if "whole_status" in r]
    if planned:
        # The whole task, as a user plans it: a walk whose search went only part of the way is
        # finished by another walk or by the step skill.
        with_path = [r for r in planned if r in exists]
        summary["whole_plan_time_limit_s"] = args.plan_layouts
        summary["layouts_with_a_path_whole_plan_solved"] = sum(r["whole_status"] == "solved" for r in with_path)
        summary["whole_plan_statuses"] = {s: sum(r["whole_status"] == s for r in planned) for s in sorted({r["whole_status"] for r in planned})}
        summary["whole_plan_statuses_no_path_found"] = {s: sum(r["whole_status"] == s for r in planned if r not in exists) for s in sorted({r["whole_status"] for r in planned if r not in exists})}
        solved_whole = [r["whole_ms"] for r in planned if r["whole_status"] == "solved"]
        summary["whole_plan_median_ms"] = statistics.median(solved_whole) if solved_whole else None
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "walking.jsonl", "w") as f:
        f.write(json.dumps({"summary": summary}) + "\n")
        for r in rows:
            f.write(json.dumps(r) + "\n")
    lines = ["# Walking: footstep planning (bench/walking.py)", "", f"Commit {summary['machine']['commit']}, {summary['machine']['cpu']}.", ""]
    lines += ["| scene | solved | median plan ms | median steps | median steps / A* | statuses |", "|---|---|---|---|---|---|"]
    for scene in sorted({r["scene"] for r in rows}):
        rs = [r for r in rows if r["scene"] == scene]
        ok = [r for r in rs if r["status"] == "solved"]
        rat = [r["steps"] / r["reference_steps"] for r in ok if r["reference_steps"] > 0]
        statuses = {s: sum(r["status"] == s for r in rs) for s in sorted({r["status"] for r in rs}) if s != "solved"}
        lines.append(
            f"| {scene} | {len(ok)}/{len(rs)} | {statistics.median(r['plan_ms'] for r in ok) if ok else float('nan'):.1f} | "
            f"{statistics.median(r['steps'] for r in ok) if ok else float('nan'):.0f} | {statistics.median(rat) if rat else float('nan'):.3f} | {statuses or ''} |"
        )
    lines += ["", "```", json.dumps(summary, indent=1), "```", ""]
    (args.out / "walking.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
