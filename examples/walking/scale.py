"""Writes the hoap3 variants of the human walking scenes: every length of a human scene times
hoap3's standing hip height over the human's (the scenes at the robot's size), the model
hoap3. Run from the repository's root: python examples/walking/scale.py"""
from __future__ import annotations

import re
from pathlib import Path

import multiskill as ms

HERE = Path(__file__).resolve().parent
LENGTH_KEYS = ("size", "position", "radius", "length", "target")


def main() -> None:
    ratio = ms.Humanoid.builtin("hoap3").standing()[2] / ms.Humanoid.builtin("human").standing()[2]
    for src in sorted(HERE.glob("human_*.toml")):
        out = []
        for line in src.read_text().splitlines():
            m = re.match(r"^(\w+)\s*=\s*(.+)$", line)
            if m and m.group(1) in LENGTH_KEYS:
                nums = re.sub(r"-?\d+(\.\d+)?", lambda n: f"{float(n.group(0)) * ratio:.4g}", m.group(2))
                line = f"{m.group(1)} = {nums}"
            line = line.replace('model = "human"', 'model = "hoap3"').replace('name = "human:', 'name = "hoap3:')
            out.append(line)
        head = f"# The hoap3 variant of {src.name}, every length × {ratio:.4f} (examples/walking/scale.py).\n"
        (HERE / src.name.replace("human_", "hoap3_")).write_text(head + "\n".join(out) + "\n")


if __name__ == "__main__":
    main()
