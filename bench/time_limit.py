"""The time limit over the whole plan with a scene of many obstacles (issue #19): wall time
of ``ms.plan(..., time_limit=L)`` on examples/table_reach.toml with 20,000 small spheres far
from the robot (every check tests them all; a limit of 0.05 s once returned after 0.36 s),
against the same scene without them, in the same run. The issue's bound: the limit + 50 ms.

    python bench/time_limit.py [--seeds 10] [--extra 20000]

Appends a line to bench/results/time_limit.jsonl and prints the table.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runinfo  # noqa: E402

import multiskill as ms  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


def crowded(text: str, n: int) -> str:
    """``n`` spheres of 1 cm on a grid 20 m away (the issue's probe)."""
    spheres = [
        f'\n[[obstacle]]\nname = "s{i}"\nshape = "sphere"\nradius = 0.01\nposition = [{20 + (i % 100) * 0.1:.1f}, {20 + (i // 100) * 0.1:.1f}, 0.5]\n'
        for i in range(n)
    ]
    return text + "".join(spheres)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--extra", type=int, default=20_000)
    ap.add_argument("--limits", default="0.05,0.2")
    a = ap.parse_args()
    path = REPO / "examples" / "table_reach.toml"
    text = path.read_text()
    scenes = {"table_reach": ms.Scene.parse(text, path=path), f"+{a.extra} spheres": ms.Scene.parse(crowded(text, a.extra), path=path)}
    h = ms.Humanoid.builtin("human")
    rows = []
    for limit in [float(x) for x in a.limits.split(",")]:
        for name, scene in scenes.items():
            took, statuses = [], {}
            for seed in range(a.seeds):
                t = time.perf_counter()
                p = ms.plan(h, scene, seed=seed, time_limit=limit)
                took.append(time.perf_counter() - t)
                statuses[p.status] = statuses.get(p.status, 0) + 1
            rows.append({"scene": name, "time_limit": limit, "median_s": statistics.median(took), "max_s": max(took), "statuses": statuses})
    print(f"{'scene':<20} {'limit':>6} {'median':>8} {'max':>8}  statuses")
    for r in rows:
        print(f"{r['scene']:<20} {r['time_limit']:>6.2f} {r['median_s']:>8.3f} {r['max_s']:>8.3f}  {r['statuses']}")
    out = REPO / "bench" / "results"
    out.mkdir(exist_ok=True)
    with open(out / "time_limit.jsonl", "a") as f:
        f.write(json.dumps({**_runinfo.base_properties(), "seeds": a.seeds, "extra": a.extra, "rows": rows}) + "\n")


if __name__ == "__main__":
    main()
