"""Segmentation against synthetic truth (issue 15): per-frame type accuracy, boundary F1
within ±50 ms, axis / line / plane errors, label invariance under rigid transforms, 2× and 1.5×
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
    ap.add_argument("--baseline", type=int, default=100, help="demonstrations for the paper-literal baseline")
    args = ap.parse_args()
    # the baseline: the paper's instantaneous values between consecutive frames (a window of
    # three frames, the least a slope takes), calibrated from the same templates
    from multiskill.imitation._make_default import make
    from multiskill.imitation import template_motion
    try:
        literal = im.calibrate(template_motion("stationary", 0), template_motion("rotation", 1), template_motion("translation", 2),
                               window_s=2.0 / 60.0, origin="paper-literal baseline")
        literal_error = None
    except im.CalibrationError as e:  # at 2 mm / 1° the templates' motion is within this noise
        literal, literal_error = None, str(e)
    fixed_scale = im.Calibration.from_dict({**im.default_calibration().to_dict(), "pace_rad_s": 0.0})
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
            # the same motion moved rigidly, played 2x faster or slower (the recorded rows'
            # times scaled: the tracker with them), and resampled at 30 or 120 Hz; labels
            # compared at corresponding times. The baseline: the same method with its time
            # scale held at 1 (the calibration without its pace), as before the pace was used
            t = sd.demonstration.times
            rng = np.random.default_rng(10_000 + s)
            variants = {"rigid": (sd.demonstration.transformed(rot.random_rotation(rng), rng.uniform(-2, 2, 3)), 1.0)}
            for name, k in (("faster", 0.5), ("slower", 2.0), ("slower1.5", 1.5)):  # 1.5: not a power of two
                variants[name] = (im.Demonstration.from_samples(sd.raw_times * k, sd.raw_positions, sd.raw_quaternions), k)
            for name, hz in (("30hz", 30.0), ("120hz", 120.0)):
                variants[name] = (im.Demonstration.from_samples(sd.raw_times, sd.raw_positions, sd.raw_quaternions, rate_hz=hz), 1.0)
            t0 = time.perf_counter()
            base = im.segment(sd.demonstration, fixed_scale)
            row["fixed_segment_s"] = time.perf_counter() - t0
            for name, (d, k) in variants.items():
                for key, value in ev.invariance(seg, im.segment(d), t, t * k).items():
                    row[f"{name}_{key}"] = value
                if name in ("faster", "slower"):
                    for key, value in ev.invariance(base, im.segment(d, fixed_scale), t, t * k).items():
                        row[f"{name}_fixed_{key}"] = value
        if s < args.baseline and literal is not None:
            t0 = time.perf_counter()
            bseg = im.segment(sd.demonstration, literal)
            row["baseline_segment_s"] = time.perf_counter() - t0
            row["baseline_accuracy"] = ev.frame_accuracy(bseg, sd)
            row["baseline_tp"], row["baseline_predicted"], _ = ev.boundary_matches(bseg, sd)
        rows.append(row)
    P = tp / max(pp, 1)
    R = tp / max(tt, 1)
    f1 = 2 * P * R / max(P + R, 1e-12)
    acc = np.array([r["accuracy"] for r in rows])

    lines = [
        f"# Imitation: segmentation against synthetic truth ({args.demos} demonstrations)", "",
        "| figure | value | target |", "|---|---:|---:|",
        f"| per-frame type accuracy (mean; median) | {acc.mean():.3f}; {np.median(acc):.3f} | ≥ 0.95 |",
        f"| boundary F1 within ±50 ms (P {P:.3f}, R {R:.3f}) | {f1:.3f} | ≥ 0.9 |",
        f"| axis direction error, median / 95th pct / max (deg, n={len(geo['axis_deg'])}) | {np.median(geo['axis_deg']):.2f} / {np.percentile(geo['axis_deg'], 95):.2f} / {np.max(geo['axis_deg']):.2f} | ≤ 3 |",
        f"| line error, median / 95th pct / max (mm, n={len(geo['line_m'])}) | {1000 * np.median(geo['line_m']):.2f} / {1000 * np.percentile(geo['line_m'], 95):.2f} / {1000 * np.max(geo['line_m']):.2f} | ≤ 5 |",
        f"| plane error, median / 95th pct / max (mm, n={len(geo['plane_m'])}) | {1000 * np.median(geo['plane_m']):.2f} / {1000 * np.percentile(geo['plane_m'], 95):.2f} / {1000 * np.max(geo['plane_m']):.2f} | ≤ 5 |",
    ]
    inv_rows = [r for r in rows if "rigid_agreement" in r]

    def col(key):
        return np.array([r[key] for r in inv_rows])
    inv_lines = ["", f"Labels of the same motion moved, played at another speed or resampled, at corresponding times "
              f"(n={len(inv_rows)} demonstrations): all frames; the frames more than one sample (of either recording) "
              "from a boundary of either segmentation, and the share of demonstrations where all of those agree; the "
              "share with the same sequence of segment types. Baseline, same run: the time scale held at 1.", "",
              "| variant | agreement, all frames (mean) | off boundaries (mean; share of demos all equal) | same types | target |",
              "|---|---:|---:|---:|---:|"]
    for name, label in (("rigid", "random rigid transform"), ("faster", "2× faster"), ("slower", "2× slower"), ("slower1.5", "1.5× slower"),
                        ("30hz", "resampled at 30 Hz"), ("120hz", "resampled at 120 Hz")):
        inv_lines.append(f"| {label} | {col(name + '_agreement').mean():.3f} | {col(name + '_off_boundaries').mean():.4f}; "
                     f"{np.mean(col(name + '_off_boundaries') == 1.0):.2f} | {col(name + '_same_types').mean():.2f} | 1 |")
        if name in ("faster", "slower"):
            inv_lines.append(f"| {label}, baseline (time scale 1) | {col(name + '_fixed_agreement').mean():.3f} | "
                         f"{col(name + '_fixed_off_boundaries').mean():.4f}; {np.mean(col(name + '_fixed_off_boundaries') == 1.0):.2f} | "
                         f"{col(name + '_fixed_same_types').mean():.2f} | |")
    fixed = [r for r in rows if "fixed_segment_s" in r]
    if fixed:  # the same demonstrations, the same run: the cost of the time scale and its grid
        ours = np.median([r["segment_s"] for r in fixed])
        held = np.median([r["fixed_segment_s"] for r in fixed])
        lines.append(f"| segment() time, first {len(fixed)}, median (ms): this; time scale held at 1 (the 60 Hz samples); ratio "
                     f"| {1000 * ours:.1f}; {1000 * held:.1f}; {ours / held:.2f} | |")
    base = [r for r in rows if "baseline_accuracy" in r]
    if not base:
        lines.append(f"| segment() time per demonstration, median (ms) | {1000 * np.median(times):.1f} | |")
        lines += ["", "Baseline, same run: the paper's values between consecutive frames (3-frame window) cannot be "
                  f"calibrated at this noise: `{literal_error}`"]
        base = None
    if base:
        btp = sum(r["baseline_tp"] for r in base)
        bpp = sum(r["baseline_predicted"] for r in base)
        btt = sum(r["true"] for r in base)
        bf1 = 2 * btp / max(bpp + btt, 1)
        ours = [r for r in rows if "baseline_accuracy" in r]
        lines.append(f"| segment() time per demonstration, median (ms) | {1000 * np.median(times):.1f} | |")
        lines += ["", f"Baseline, same run, first {len(base)} demonstrations: the paper's values between consecutive frames "
                  "(3-frame window), calibrated from the same templates.", "",
                  "| | this | paper-literal | ratio |", "|---|---:|---:|---:|",
                  f"| per-frame accuracy (mean) | {np.mean([r['accuracy'] for r in ours]):.3f} | {np.mean([r['baseline_accuracy'] for r in base]):.3f} | |",
                  f"| boundary F1 ±50 ms | {2 * sum(r['tp'] for r in ours) / max(sum(r['predicted'] + r['true'] for r in ours), 1):.3f} | {bf1:.3f} | |",
                  f"| segment() median (ms) | {1000 * np.median([r['segment_s'] for r in ours]):.1f} | {1000 * np.median([r['baseline_segment_s'] for r in base]):.1f} | "
                  f"{np.median([r['segment_s'] for r in ours]) / np.median([r['baseline_segment_s'] for r in base]):.2f} |"]
    text = "\n".join(lines + inv_lines + real_recordings()) + "\n"
    print(text)
    out = os.path.join(os.path.dirname(__file__), "results")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "imitation.md"), "w") as f:
        f.write(text)
    with open(os.path.join(out, "imitation.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


def real_recordings():
    """The Qualisys recording (tests/data/demos/hand_embodiment): the pillow's frame and the
    hand's, their segments' shares, and how fast each turns and moves in them."""
    from multiskill.imitation.values import local_rates
    path = os.path.join(os.path.dirname(__file__), "..", "tests", "data", "demos", "hand_embodiment", "recording.tsv")
    if not os.path.exists(path):
        return ["", f"(no Qualisys recording at {path})"]
    kinds = {"holds": ("stationary",), "translations": ("translation", "translation_line", "translation_plane"),
             "rotations (in place or about a fixed axis)": ("rotation", "rotation_axis"), "turning while translating": ("free",)}
    out = ["", "Qualisys recording (hand_embodiment, 60 s at 100 Hz), default calibration: the share of each kind "
           "of segment, and the median angular and linear speed of the frames in it (over the segmentation's window).", "",
           "| frame | time scale | kind | share | angular speed, median (°/s) | linear speed, median (mm/s) |",
           "|---|---:|---|---:|---:|---:|"]
    for name, markers in (("pillow", ["pillow_top", "pillow_left", "pillow_right"]), ("hand", ["hand_top", "hand_left", "hand_right"])):
        demo = im.Demonstration.load(path, markers=markers)
        seg = im.segment(demo)
        v, w = local_rates(demo, im.default_calibration().window_s * seg.time_scale)
        labels = seg.labels(demo.times)
        shares = seg.shares()
        for kind, types in kinds.items():
            share = sum(shares.get(t, 0.0) for t in types)
            m = np.isin(labels, types)
            if not m.any():
                continue
            out.append(f"| {name} | {seg.time_scale:.2f} | {kind} ({', '.join(t for t in types if t in shares)}) | {share:.3f} | "
                       f"{np.degrees(np.median(np.linalg.norm(w[m], axis=1))):.1f} | {1000 * np.median(np.linalg.norm(v[m], axis=1)):.0f} |")
    return out


if __name__ == "__main__":
    main()
