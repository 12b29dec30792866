"""Writes the hoap3 variants of the human walking scenes: every length of a human scene times
hoap3's standing hip height over the human's (the scenes at the robot's size), the model
hoap3. Run from the repository's root: python examples/walking/scale.py

A passage whose width is the scene's point (the corridor) keeps the room it leaves round the
body instead: its sideways lengths are scaled by the bodies' half widths (the arms hanging),
not their heights; and a wall the target is reached against keeps the gap it leaves the hand,
scaled by the hands' radii. hoap3 is broad for its height (a half width 0.45 of the human's,
a hip height 0.26 of it, a hand 0.67 as thick): scaled by height alone its corridor was
narrower than its body, and the switch on its end wall nearer the wall than its hand is
thick."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import multiskill as ms

HERE = Path(__file__).resolve().parent
LENGTH_KEYS = ("size", "position", "radius", "length", "target")
# Per scene, the obstacles whose y (position or size) is the passage's width.
PASSAGES = {"human_corridor.toml": ("wall_left", "wall_right", "end_wall")}
# Human scenes without a hoap3 variant, and why (docs/walking.md, "Arms in").
NO_VARIANT = {
    # The arms in narrow hoap3's cylinder by 1.5 cm of radius (0.146 m against 0.161), less
    # than its floor map's cell (2.5 cm, a third of its sole's width): a gap that only the
    # arms-in body passes leaves it no cell free for a sole. Scaled so (the gap by the half
    # widths), hoap3 timed out in 3 of 3 seeds at 20 s. The human's gain is 4.5 cm (1.4 of its
    # 3.3 cm cells).
    "human_narrow_gap.toml",
    "human_squeeze.toml",
}
# Per scene, the wall (facing -x) the target is reached against.
REACHED_AGAINST = {"human_corridor.toml": "end_wall"}


def half_width(model: str) -> float:
    """The standing body's half width: the largest |y| of its collision capsules (every
    built-in model's shapes are capsules)."""
    h = ms.Humanoid.builtin(model)
    poses = h.fk(h.standing())  # body frame name -> 4x4
    extent = 0.0
    for s in h.collision_shapes():
        if s["kind"] != "capsule":
            raise ValueError(f"{model}: shape {s['index']} is a {s['kind']}, not a capsule")
        t = np.asarray(poses[s["body_frame"]])
        for end in (s["a"], s["b"]):
            extent = max(extent, abs((t @ np.r_[end, 1.0])[1]) + s["radius"])
    return extent


def hand_radius(model: str) -> float:
    """The thickest capsule of the right hand's link."""
    return max(s["radius"] for s in ms.Humanoid.builtin(model).collision_shapes() if s["link"] == "r_hand")


def main() -> None:
    ratio = ms.Humanoid.builtin("hoap3").standing()[2] / ms.Humanoid.builtin("human").standing()[2]
    width_ratio = half_width("hoap3") / half_width("human")
    hand_ratio = hand_radius("hoap3") / hand_radius("human")
    for src in sorted(p for p in HERE.glob("human_*.toml") if p.name not in NO_VARIANT):
        wall_x = None
        if src.name in REACHED_AGAINST:
            # The wall's x: the target's, plus the gap to its face at the hands' scale, plus half its thickness.
            text = src.read_text()
            target_x = float(re.search(r"^target\s*=\s*\[([^,]+),", text, re.M).group(1))
            block = text.split(f'name = "{REACHED_AGAINST[src.name]}"', 1)[1]
            size_x = float(re.search(r"^size\s*=\s*\[([^,]+),", block, re.M).group(1))
            pos_x = float(re.search(r"^position\s*=\s*\[([^,]+),", block, re.M).group(1))
            gap = pos_x - 0.5 * size_x - target_x
            wall_x = (target_x + 0.5 * size_x) * ratio + gap * hand_ratio
        out = []
        obstacle = None
        for line in src.read_text().splitlines():
            if line.startswith("["):
                obstacle = None  # a new table: no obstacle's lengths until its name
            m = re.match(r"^name\s*=\s*\"(.+)\"$", line)
            if m:
                obstacle = m.group(1)
            m = re.match(r"^(\w+)\s*=\s*(.+)$", line)
            if m and m.group(1) in LENGTH_KEYS:
                k = [0]
                sideways = obstacle in PASSAGES.get(src.name, ()) and m.group(1) in ("size", "position")

                against = wall_x is not None and obstacle == REACHED_AGAINST[src.name] and m.group(1) == "position"

                def scaled(n: re.Match) -> str:
                    # The second number of a size or position is its y, the first its x.
                    r = width_ratio if sideways and k[0] == 1 else ratio
                    k[0] += 1
                    if against and k[0] == 1:
                        return f"{wall_x:.4g}"
                    return f"{float(n.group(0)) * r:.4g}"

                line = f"{m.group(1)} = " + re.sub(r"-?\d+(\.\d+)?", scaled, m.group(2))
            line = line.replace('model = "human"', 'model = "hoap3"').replace('name = "human:', 'name = "hoap3:')
            out.append(line)
        head = f"# The hoap3 variant of {src.name}, every length × {ratio:.4f} (examples/walking/scale.py)"
        if src.name in PASSAGES:
            head += f";\n# the passage's width (y of {', '.join(PASSAGES[src.name])}) × {width_ratio:.4f}, the bodies' half widths"
        if src.name in REACHED_AGAINST:
            head += f";\n# the gap from the target to {REACHED_AGAINST[src.name]} × {hand_ratio:.4f}, the hands' radii"
        (HERE / src.name.replace("human_", "hoap3_")).write_text(head + ".\n" + "\n".join(out) + "\n")


if __name__ == "__main__":
    main()
