"""The learning families (ms.scenarios, docs/scenarios.md) planned from scratch: do they need
a real search, and is it still solved?

    python bench/families.py                  # 20 seeds per family, base scenes only
    python bench/families.py --seeds 30 --variations 20   # and 20 mixed variations each

Each family's base scene is planned by the reach alone (`mobility=False`, the reaching search
measured by itself) from seeds 0..N-1, time limit 10 s (the default). With `--variations K`,
K variations of each kind (moved, added, target, placed; seed 0 of the generator) are planned
from scratch too (seed 0 each). Reported per family and kind: success rate, planning time
(`stats["time_total"]`) median and p95 over all runs, and the medians of the reach search's
collision checks (`stats["collision_checks"]`) and RRT nodes. Results: bench/results/families.md
and one JSON line per run in bench/results/families.jsonl (with the machine and commit).

There is no peer here: the point is the scenes (issue 14 asks for a median of >= 5,000
collision checks, solved from scratch in most seeds); bench/learning.py measures the learning
against this from-scratch baseline in the same run.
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

KINDS = ("moved", "added", "target", "placed")


def _row(fam: str, kind: str, plans) -> dict:
    times = [p.stats["time_total"] for p in plans]
    checks = [p.stats["collision_checks"] for p in plans]
    nodes = [p.stats["rrt_nodes"] for p in plans]
    return {
        "family": fam,
        "kind": kind,
        "runs": len(plans),
        "solved": sum(p.solved for p in plans),
        "time_median_s": statistics.median(times),
        "time_p95_s": float(np.percentile(times, 95)),
        "checks_median": statistics.median(checks),
        "nodes_median": statistics.median(nodes),
        "statuses": sorted({p.status for p in plans}),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--variations", type=int, default=0, help="variations of each kind planned from scratch")
    ap.add_argument("--families", default=",".join(ms.scenarios.families()))
    ap.add_argument("--time-limit", type=float, default=10.0)
    args = ap.parse_args()
    rows = []
    for name in args.families.split(","):
        fam = ms.scenarios.family(name)
        h, scene = fam.humanoid(), fam.scene()
        base = [ms.plan(h, scene, seed=s, time_limit=args.time_limit, mobility=False) for s in range(args.seeds)]
        rows.append(_row(name, "base", base))
        print(_fmt(rows[-1]), flush=True)
        for kind in KINDS if args.variations else ():
            vs = fam.variations(args.variations, seed=0, kind=kind)
            plans = [ms.plan(h, v.scene, seed=0, time_limit=args.time_limit, mobility=False) for v in vs]
            rows.append(_row(name, kind, plans))
            print(_fmt(rows[-1]), flush=True)
    info = _runinfo.base_properties()
    out = Path(__file__).resolve().parent / "results"
    with open(out / "families.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps({**r, "run": info}) + "\n")
    md = ["| family | kind | solved | time median / p95 (s) | checks median | RRT nodes median |", "|---|---|---|---|---|---|"]
    md += [f"| {r['family']} | {r['kind']} | {r['solved']}/{r['runs']} | {r['time_median_s']:.3f} / {r['time_p95_s']:.2f} | {r['checks_median']:.0f} | {r['nodes_median']:.0f} |" for r in rows]
    (out / "families.md").write_text(f"# bench/families.py\n\n{_describe(info)}\n\n" + "\n".join(md) + "\n")


def _fmt(r: dict) -> str:
    return f"{r['family']:9s} {r['kind']:7s} solved {r['solved']}/{r['runs']}  time median {r['time_median_s']:.3f} s p95 {r['time_p95_s']:.2f} s  checks median {r['checks_median']:.0f}  nodes median {r['nodes_median']:.0f}"


def _describe(info: dict) -> str:
    return ", ".join(f"{k}: {v}" for k, v in info.items() if isinstance(v, (str, int, float))) or "(no run info)"


if __name__ == "__main__":
    main()
