"""The paper's Fig. 17: a cup carried without tilting it, around a cube it never saw, against
the same task planned without the constraint, in the same run.

    python bench/relocation.py              # 100 seeds each
    python bench/relocation.py --seeds 30 --scene examples/fig17_cup.toml

Each seed plans the scene's relocation twice: with its constraint (the hand's orientation held,
by the carry skill: every landmark and motion sample on the constraint's manifold) and with
`carry="none"` (the reach skill, the unconstrained RRT the paper's top row shows). Reported per
variant: solved, planning time (`stats["time_total"]`) median and p95, collision checks median,
and the palm's largest turn from its start orientation over the motion (`max_turn_deg`: the
cup's tilt), median and worst. Results: bench/results/relocation.md and one JSON line per
variant in bench/results/relocation.jsonl, with the machine and commit.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

import multiskill as ms

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runinfo  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


def _row(name: str, plans) -> dict:
    solved = [p for p in plans if p.solved]
    times = [p.stats["time_total"] for p in plans]
    turns = [p.relocation["max_turn_deg"] for p in solved]
    return {
        "variant": name,
        "runs": len(plans),
        "solved": len(solved),
        "time_median_s": statistics.median(times),
        "time_p95_s": float(np.percentile(times, 95)),
        "checks_median": statistics.median(p.stats["collision_checks"] for p in plans),
        "turn_median_deg": statistics.median(turns) if turns else None,
        "turn_max_deg": max(turns) if turns else None,
        "turn_le_1deg": sum(t <= 1.0 for t in turns),
        "statuses": sorted({p.status for p in plans}),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--scene", default=str(REPO / "examples" / "fig17_cup.toml"))
    ap.add_argument("--time-limit", type=float, default=10.0)
    args = ap.parse_args()
    scene = ms.Scene.load(args.scene)
    h = scene.load_humanoid()
    kept = scene.relocation["constraint"]
    runs = {kept: [], "none": []}
    for seed in range(args.seeds):
        runs[kept].append(ms.plan(h, scene, seed=seed, time_limit=args.time_limit))
        runs["none"].append(ms.plan(h, scene, seed=seed, time_limit=args.time_limit, carry="none"))
    rows = [_row(f"constraint {kept} (carry)", runs[kept]), _row("no constraint (reach, baseline)", runs["none"])]
    info = {**_runinfo.base_properties(), "scene": str(Path(args.scene).relative_to(REPO)) if Path(args.scene).is_relative_to(REPO) else args.scene, "seeds": args.seeds}
    out = Path(__file__).resolve().parent / "results"
    with open(out / "relocation.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps({**r, "run": info}) + "\n")
    md = [
        "| variant | solved | tilt ≤ 1° | tilt median / worst (°) | time median / p95 (ms) | checks median |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        tilt = "—" if r["turn_median_deg"] is None else f"{r['turn_median_deg']:.2f} / {r['turn_max_deg']:.2f}"
        md.append(f"| {r['variant']} | {r['solved']}/{r['runs']} | {r['turn_le_1deg']}/{r['solved']} | {tilt} | {r['time_median_s'] * 1e3:.1f} / {r['time_p95_s'] * 1e3:.1f} | {r['checks_median']:.0f} |")
    ratio = rows[0]["time_median_s"] / rows[1]["time_median_s"]
    md.append("")
    md.append(f"Median planning time, constrained / unconstrained: {ratio:.2f}×.")
    text = "\n".join(md)
    print(text)
    desc = ", ".join(f"{k}: {v}" for k, v in info.items() if isinstance(v, (str, int, float)))
    (out / "relocation.md").write_text(f"# bench/relocation.py\n\n{desc}\n\n{text}\n")


if __name__ == "__main__":
    main()
