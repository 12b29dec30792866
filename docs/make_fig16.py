"""docs/img/fig16.png: four kinds of segmentation, like the paper's Fig. 16, from synthetic
demonstrations of fixed sequences (python docs/make_fig16.py)."""

import os

import multiskill.imitation as im
from multiskill.viewer.demo import render_segmentation

CASES = [
    ("two translations", ("translation_line", "stationary", "translation_plane")),
    ("translation and rotation", ("translation_line", "stationary", "rotation_axis")),
    ("translation, rotation, translation", ("translation_line", "rotation_axis", "translation_line")),
    ("translation and free rotation", ("translation_plane", "stationary", "rotation")),
]

items, titles = [], []
for i, (title, seq) in enumerate(CASES):
    sd = im.synthetic(16 + i, segments=(len(seq), len(seq)), types=None)
    # the fixed sequence: draw until the generator produced it (it picks types at random)
    seed = 16 + i
    while tuple(s["type"] for s in sd.truth) != seq:
        seed += 1000
        sd = im.synthetic(seed, segments=(len(seq), len(seq)), types=tuple(sorted(set(seq))))
    items.append((sd.demonstration, im.segment(sd.demonstration)))
    titles.append(title)
out = os.path.join(os.path.dirname(__file__), "img", "fig16.png")
render_segmentation(items, out, titles)
print("wrote", out)
