"""Segmentation against synthetic truth (issue 15): per-frame type accuracy, boundary F1
within ±50 ms, axis / line / plane errors, label invariance under rigid transforms and 2×
time scaling, and time per demonstration. Prints and writes bench/results/imitation.{md,jsonl}.

    python bench/imitation.py [--demos 500]
"""

import argparse
import json
import os
import time

import numpy as np

import multiskill.imitation as im
from multiskill.imitation import _rotations as rot
from multiskill.imitation import evaluation as ev


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demos", type=int, default=500)
    ap.add_argument("--invariance", type=int, default=100, help="demonstrations checked for invariance")
    args = ap.parse_args()
    rows = []
    tp = pp = tt = 0
    geo = {"axis_deg": [], "line_m": [], "plane_m": []}
    times = []
    for s in range(args.demos):
        sd = im.synthetic(s)
        t0 = time.perf_counter()
        seg = im.segment(sd.demonstration)
        times.append(time.perf_counter() - t0)
        acc = ev.frame_accuracy(seg, sd)
        a, b, c = ev.boundary_matches(seg, sd)
        tp, pp, tt = tp + a, pp + b, tt + c
        for k, v in ev.geometry_errors(seg, sd).items():
            geo[k] += v
        row = {"seed": s, "accuracy": acc, "tp": a, "predicted": b, "true": c, "segment_s": times[-1]}
        if s < args.invariance:
            rng = np.random.default_rng(10_000 + s)
            moved = im.segment(sd.demonstration.transformed(rot.random_rotation(rng), rng.uniform(-2, 2, 3)))
            row["rigid_agreement"] = ev.label_agreement(seg, moved, sd.demonstration.times, sd.demonstration.times)
            for name, k in (("faster", 0.5), ("slower", 2.0)):
                d = im.Demonstration.from_samples(sd.raw_times * k, sd.raw_positions, sd.raw_quaternions)
                row[f"{name}_agreement"] = ev.label_agreement(seg, im.segment(d), sd.demonstration.times, sd.demonstration.times * k)
        rows.append(row)
    P = tp / max(pp, 1)
    R = tp / max(tt, 1)
    f1 = 2 * P * R / max(P + R, 1e-12)
    acc = np.array([r["accuracy"] for r in rows])
    inv = {k: np.array([r[k] for r in rows if k in r]) for k in ("rigid_agreement", "faster_agreement", "slower_agreement")}
    lines = [
        f"# Imitation: segmentation against synthetic truth ({args.demos} demonstrations)", "",
        "| figure | value | target |", "|---|---:|---:|",
        f"| per-frame type accuracy (mean; median) | {acc.mean():.3f}; {np.median(acc):.3f} | ≥ 0.95 |",
        f"| boundary F1 within ±50 ms (P {P:.3f}, R {R:.3f}) | {f1:.3f} | ≥ 0.9 |",
        f"| axis direction error, median / 95th pct (deg, n={len(geo['axis_deg'])}) | {np.median(geo['axis_deg']):.2f} / {np.percentile(geo['axis_deg'], 95):.2f} | ≤ 3 |",
        f"| line error, median / 95th pct (mm, n={len(geo['line_m'])}) | {1000 * np.median(geo['line_m']):.2f} / {1000 * np.percentile(geo['line_m'], 95):.2f} | ≤ 5 |",
        f"| plane error, median / 95th pct (mm, n={len(geo['plane_m'])}) | {1000 * np.median(geo['plane_m']):.2f} / {1000 * np.percentile(geo['plane_m'], 95):.2f} | ≤ 5 |",
    ]
    for k, v in inv.items():
        lines.append(f"| label agreement, {k.split('_')[0]} (mean; share of demos ≥ 0.95; n={len(v)}) | {v.mean():.3f}; {np.mean(v >= 0.95):.2f} | 1 |")
    lines.append(f"| segment() time per demonstration, median (ms) | {1000 * np.median(times):.1f} | |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = os.path.join(os.path.dirname(__file__), "results")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "imitation.md"), "w") as f:
        f.write(text)
    with open(os.path.join(out, "imitation.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
