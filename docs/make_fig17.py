"""Draws the README's Fig. 17 picture: examples/fig17_cup.toml planned without the constraint
(top: the reach skill, the cup tilts) and with it (bottom: the carry skill, the cup stays
upright), seed 0 each, as `multiskill render` draws a plan (docs/img/fig17.png).

    python docs/make_fig17.py
"""

from __future__ import annotations

import io
from pathlib import Path

from PIL import Image

import multiskill as ms
from multiskill.viewer.film import film_strip

REPO = Path(__file__).resolve().parent.parent


def main() -> None:
    scene = ms.Scene.load(REPO / "examples" / "fig17_cup.toml")
    h = scene.load_humanoid()
    rows = []
    for carry, label in (("none", "no constraint"), (None, "following the demonstration (orientation held)")):
        plan = ms.plan(h, scene, seed=0, carry=carry)
        turn = plan.relocation["max_turn_deg"]
        fig = film_strip(h, scene, plan.trajectory(fps=60), frames=4, elev=22, azim=-35, title=f"{label}: the cup turns at most {turn:.1f}°")
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        rows.append(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))
    out = Image.new("RGB", (max(r.width for r in rows), sum(r.height for r in rows)), "white")
    y = 0
    for r in rows:
        out.paste(r, (0, y))
        y += r.height
    path = REPO / "docs" / "img" / "fig17.png"
    out.save(path, optimize=True)
    print(f"wrote {path.relative_to(REPO)} ({out.width}×{out.height})")


if __name__ == "__main__":
    main()
