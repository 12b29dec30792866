"""Makes the README's headline from the current planner: plans examples/table_reach.toml
(seed 0), draws its film strip to docs/img/table_reach.png and writes the picture's
caption into README.md between ``<!-- headline:begin -->`` and ``<!-- headline:end -->``.

    python docs/make_headline.py            # plan, render, rewrite the README's block
    python docs/make_headline.py --check    # plan only; exit 1 if the README's block differs

The picture is what ``multiskill plan examples/table_reach.toml --out plan.json &&
multiskill render plan.json --out docs/img/table_reach.png`` draws (the same plan, the same
renderer and defaults). tests/test_headline.py re-plans and checks the caption's skill count
and duration against the README, without rendering.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path
from typing import List

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "examples" / "table_reach.toml"
IMAGE = REPO / "docs" / "img" / "table_reach.png"
README = REPO / "README.md"
SEED = 0
BEGIN = "<!-- headline:begin (written by docs/make_headline.py: edit the script, not this block) -->"
END = "<!-- headline:end -->"
_BLOCK = re.compile(r"<!-- headline:begin[^\n]*-->\n.*?<!-- headline:end -->", re.S)

_FEET = ("left", "right")
# A bend smaller than this is not worth a word in the caption.
_BEND_WORTH_SAYING = math.radians(5.0)


def make_plan():
    """The headline plan: the shipped table scene, its humanoid, seed 0, default settings."""
    import multiskill as ms

    scene = ms.Scene.load(SCENE)
    return ms.plan(scene.load_humanoid(), scene, seed=SEED)


def _supporting(mode: str) -> List[str]:
    return [_FEET[i] for i in range(2) if mode[i] == "s"]


def _describe(skill: dict) -> str:
    """One skill instance in words, from its name, parameters and modes."""
    name, before, after, p = skill["skill"], skill["mode_before"], skill["mode_after"], skill["param"]
    change = f" (`{before}` → `{after}`)" if before != after else ""
    if name.startswith("step"):
        free = [_FEET[i] for i in range(2) if before[i] == "f"]
        return f"steps with the {free[0] if free else 'free'} foot{change}"
    if name.startswith("reach"):
        hand = name.split("_", 1)[1] if "_" in name else "either"
        return f"reaches with the {hand} hand{change}"
    if name == "balance":
        pitch = p[4]  # the balance parameters: dz, dx, dy, yaw, pitch, roll
        bend = f"bends forward by {math.degrees(pitch):.0f}°" if pitch > _BEND_WORTH_SAYING else ""
        s0, s1 = _supporting(before), _supporting(after)
        if len(s1) == 1 and len(s0) != 1:
            words = f"shifts its weight onto the {s1[0]} foot"
        elif len(s1) == 2 and len(s0) == 1:
            words = "puts its weight on both feet"
        else:
            words = "" if bend else "shifts its balance"
        return (words + (" and " if words and bend else "") + bend + change).strip()
    return f"{name}{change}"


def headline_block(plan) -> str:
    """The README block: the picture with its alternative text, and the caption."""
    skills = plan.skills
    names = [s["skill"].split("_")[0] for s in skills]
    steps = [_describe(s) for s in skills]
    if len(steps) > 1:
        story = "the target is beyond the arm's reach from where the human stands, so the planner " + ", ".join(steps[:-1]) + ", then " + steps[-1]
    elif steps:
        story = "the planner " + steps[0]
    else:
        story = f"no plan ({plan.status})"
    rel = IMAGE.relative_to(REPO).as_posix()
    n = len(skills)
    caption = (
        f"*`python docs/make_headline.py`: `multiskill plan {SCENE.relative_to(REPO).as_posix()} --seed {SEED}`, drawn as "
        f"`multiskill render plan.json` does — {story} (the paper's Fig. 8; "
        f"seed {SEED}, {n} skill{'s' if n != 1 else ''}, {plan.duration:.2f} s of motion).*"
    )
    alt = f"The planner's answer for {SCENE.relative_to(REPO).as_posix()}: " + ", ".join(names)
    return f"{BEGIN}\n![{alt}]({rel})\n\n{caption}\n{END}"


def readme_block(text: str) -> str:
    """The headline block of the README's ``text`` (ValueError if the markers are missing)."""
    m = _BLOCK.search(text)
    if m is None:
        raise ValueError(f"{README}: no <!-- headline:begin --> ... {END} block")
    return m.group(0)


def caption_figures(block: str):
    """(skill count, seconds of motion) as a headline block states them."""
    m = re.search(r"(\d+) skills?, (\d+(?:\.\d+)?) s of motion", block)
    if m is None:
        raise ValueError("the headline caption states no 'N skills, T s of motion'")
    return int(m.group(1)), float(m.group(2))


def render(plan) -> None:
    from multiskill.viewer.film import render_png

    IMAGE.parent.mkdir(parents=True, exist_ok=True)
    render_png(IMAGE, plan.humanoid, plan.scene, plan.trajectory())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="plan only; exit 1 if the README's block is not what this script would write")
    args = ap.parse_args(argv)
    plan = make_plan()
    if not plan.solved:
        print(f"the headline scene was not solved ({plan.status}): nothing written", file=sys.stderr)
        return 1
    block = headline_block(plan)
    text = README.read_text()
    old = readme_block(text)
    if args.check:
        if old != block:
            print(f"{README.name}: the headline block is stale; run python docs/make_headline.py", file=sys.stderr)
            return 1
        return 0
    render(plan)
    README.write_text(text.replace(old, block))
    print(f"wrote {IMAGE.relative_to(REPO)} and the README's headline: {len(plan.skills)} skills, {plan.duration:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
