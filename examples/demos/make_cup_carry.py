"""Writes cup_carry.csv, the demonstration behind examples/fig17_cup.toml, and its segments.

A person carries a cup of water 45 cm to the left and sets it down: it rests, is lifted 10 cm
while it starts to move, is carried along a curve that bows 6 cm toward the body, and is set
down, without turning (the paper's Fig. 17 demonstration, "translation only"). Recorded as a
tracker would: 60 Hz rows of a pose updated at 30 Hz (sample-and-hold), 2 mm of position noise
and 1° of orientation noise per axis, a fixed seed. Its segments, by `multiskill demo segment`
with the shipped calibration, are examples/fig17_cup.segments.json.

    python examples/demos/make_cup_carry.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import multiskill as ms

HERE = Path(__file__).resolve().parent


def main() -> None:
    rng = np.random.default_rng(17)
    rate, update = 60.0, 30.0
    rest, carry = 0.6, 2.4  # seconds: still at each end, and the carry between
    t = np.arange(0.0, 2 * rest + carry, 1.0 / rate)
    s = np.clip((t - rest) / carry, 0.0, 1.0)
    s = s * s * s * (10 - 15 * s + 6 * s * s)  # minimum jerk: starts and ends at rest
    p0 = np.array([0.40, -0.30, 0.95])
    pos = p0 + np.outer(s, [0.0, 0.45, 0.0])
    pos[:, 0] -= 0.06 * np.sin(np.pi * s)  # bows toward the body
    pos[:, 2] += 0.10 * np.sin(np.pi * s) ** 4  # lifted on the way, late (the curve is not planar)
    held = t - np.mod(t, 1.0 / update)  # sample-and-hold at the tracker's update rate
    idx = np.minimum(np.searchsorted(t, held, side="right") - 1, len(t) - 1)
    noisy = pos + rng.normal(0.0, 0.002, pos.shape)
    rot = rng.normal(0.0, np.radians(1.0), pos.shape)  # small rotation vectors about upright
    angle = np.linalg.norm(rot, axis=1, keepdims=True)
    axis = rot / np.maximum(angle, 1e-12)
    quat = np.hstack([np.cos(angle / 2), axis * np.sin(angle / 2)])  # w, x, y, z
    rows = np.hstack([t[:, None], noisy[idx], quat[idx]])
    csv = HERE / "cup_carry.csv"
    header = "time,x,y,z,qw,qx,qy,qz"
    np.savetxt(csv, rows, delimiter=",", header=header, comments="", fmt="%.6f")
    demo = ms.Demonstration.load(csv, quaternion="wxyz")
    seg = ms.imitation.segment(demo)
    out = HERE.parent / "fig17_cup.segments.json"
    seg.save(out)
    print(f"wrote {csv.relative_to(HERE.parent.parent)} ({len(rows)} rows) and {out.relative_to(HERE.parent.parent)}: "
          + ", ".join(f"{x.type} {x.t0:.2f}-{x.t1:.2f} s" for x in seg.segments))


if __name__ == "__main__":
    main()
