"""Scores of a segmentation against a synthetic demonstration's truth (bench and tests)."""

from __future__ import annotations

import math
from typing import Dict, List

import numpy as np

from .segmentation import Segmentation
from .synthetic import SyntheticDemo

__all__ = ["frame_accuracy", "boundary_matches", "geometry_errors", "label_agreement", "invariance"]


def frame_accuracy(seg: Segmentation, truth: SyntheticDemo) -> float:
    t = truth.demonstration.times
    return float(np.mean(seg.labels(t) == truth.labels(t)))


def boundary_matches(seg: Segmentation, truth: SyntheticDemo, tolerance_s: float = 0.05):
    """(true positives, predicted count, true count): one-to-one, nearest first."""
    pred = list(seg.boundaries())
    true = list(truth.boundaries())
    pairs = sorted((abs(p - t), i, j) for i, p in enumerate(pred) for j, t in enumerate(true) if abs(p - t) <= tolerance_s)
    used_p, used_t = set(), set()
    for _, i, j in pairs:
        if i not in used_p and j not in used_t:
            used_p.add(i)
            used_t.add(j)
    return len(used_p), len(pred), len(true)


def geometry_errors(seg: Segmentation, truth: SyntheticDemo) -> Dict[str, List[float]]:
    """For each true patterned segment, the predicted segment of the same type that overlaps
    it most: axis direction error (deg), line error (m: the largest distance of the true
    segment's path from the fitted line), plane error (m, likewise from the fitted plane)."""
    out: Dict[str, List[float]] = {"axis_deg": [], "line_m": [], "plane_m": []}
    demo = truth.demonstration
    for ts in truth.truth:
        kind = ts["type"]
        if kind not in ("rotation_axis", "translation_line", "translation_plane"):
            continue
        best, overlap = None, 0.0
        for s in seg.segments:
            if s.type != kind:
                continue
            o = min(s.t1, ts["t1"]) - max(s.t0, ts["t0"])
            if o > overlap:
                best, overlap = s, o
        if best is None:
            continue
        g = ts["geometry"]
        # the noise-free path over the true segment's middle (the ends ramp at rest)
        m = (demo.times >= ts["t0"]) & (demo.times <= ts["t1"])
        if kind == "rotation_axis":
            d = best.geometry["axis"]["direction"]
            out["axis_deg"].append(math.degrees(math.acos(min(1.0, abs(float(d @ g["axis"]["direction"]))))))
        elif kind == "translation_line":
            pt, d = best.geometry["line"]["point"], best.geometry["line"]["direction"]
            length = g["line"]["direction"]
            ends = [g["line"]["point"], g["line"]["point"] + length * _extent(demo.positions[m], g["line"])]
            err = max(float(np.linalg.norm((e - pt) - ((e - pt) @ d) * d)) for e in ends)
            out["line_m"].append(err)
        else:
            pt, nrm = best.geometry["plane"]["point"], best.geometry["plane"]["normal"]
            # the true path's points, noise removed by projecting them onto the true plane
            tp, tn = g["plane"]["point"], g["plane"]["normal"]
            x = demo.positions[m]
            x = x - np.outer((x - tp) @ tn, tn)
            out["plane_m"].append(float(np.max(np.abs((x - pt) @ nrm))))
    return out


def _extent(x, line) -> float:
    return float(np.max((x - line["point"]) @ line["direction"])) if len(x) else 0.0


def label_agreement(a: Segmentation, b: Segmentation, times_a, times_b) -> float:
    """The share of matching labels of two segmentations at corresponding times."""
    return float(np.mean(a.labels(times_a) == b.labels(times_b)))


def invariance(a: Segmentation, b: Segmentation, times_a, times_b, samples: int = 1) -> Dict[str, float]:
    """How far two segmentations of one motion (b: the motion moved, resampled or played at
    another speed; ``times_b[i]`` is the time of b at ``times_a[i]``) agree: ``agreement``, the
    share of equal labels; ``off_boundaries``, the same share without the times within
    ``samples`` samples (each segmentation's own) of a boundary of either (a boundary lies
    between two frames: which side of it a frame that straddles falls on is the sampling's
    choice); ``same_types``, 1 if both have the same sequence of segment types, else 0."""
    ta, tb = np.asarray(times_a, float), np.asarray(times_b, float)
    equal = a.labels(ta) == b.labels(tb)
    near = np.zeros(len(ta), bool)
    for seg, t in ((a, ta), (b, tb)):
        bounds = seg.boundaries()
        if len(bounds):
            near |= np.min(np.abs(t[:, None] - bounds[None, :]), axis=1) <= samples / seg.rate_hz + 1e-9
    off = ~near
    return {"agreement": float(np.mean(equal)),
            "off_boundaries": float(np.mean(equal[off])) if off.any() else 1.0,
            "same_types": float([s.type for s in a.segments] == [s.type for s in b.segments])}
