"""How natural a plan's motion is (issue 16, docs/walking.md): numbers anyone can read and
test, from the plan's trajectory and its skill sequence.

    q = ms.quality(plan)          # or plan_quality(plan, fps=100)
    q["ends_in_double_support"], q["max_lean_stepping_deg"], q["max_swing_slide_mm"], q["steps"]

- ``final_mode`` / ``ends_in_double_support``: the last sample's mode; both feet on the floor
  (``ss..``).
- ``max_lean_stepping_deg``: the largest angle between the trunk's (the arms' base body's) up
  axis and the vertical over the samples of stepping skills (``step*`` and ``walk``);
  ``max_lean_deg`` over the whole plan (bending for the final reach is allowed).
- ``max_swing_slide_mm``: per swing (a step, or each footstep of a walk: a foot's run of
  moving samples that leaves the floor band), the foot's horizontal travel while its sole is
  within ``floor_band_m`` (5 mm) of the floor, summed; the largest.
- ``steps``: per stepping skill, its foot travel (m, horizontal) and duration (s), and its
  swings (each a foot's run of moving samples that leaves the floor band): how many
  (``swings``), their median horizontal travel (``swing_length_m``) and duration
  (``swing_s``), and the median time from one swing's start to the next's
  (``step_period_s``, None with fewer than two): a walk's pace.
"""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np

#: A swing foot lower than this above the floor "slides" when it moves horizontally.
FLOOR_BAND_M = 0.005


def _is_stepping(name: str) -> bool:
    return name.startswith("step") or name == "walk"


def plan_quality(plan, fps: float = 100.0, floor_band_m: float = FLOOR_BAND_M) -> Dict[str, Any]:
    """The quality numbers of a solved plan (see the module's docstring). A plan that is not
    solved has no motion: every number is None and ``steps`` is empty."""
    if not plan.solved:
        return {"final_mode": None, "ends_in_double_support": None, "max_lean_stepping_deg": None, "max_lean_deg": None, "max_swing_slide_mm": None, "steps": []}
    h = plan.humanoid
    tr = plan.trajectory(fps)
    times, Q = tr.times, tr.Q
    trunk = h.limb_info("left_arm")["base_frame"]
    lean = np.empty(len(Q))
    feet = np.empty((len(Q), 2, 3))
    for k, q in enumerate(Q):
        up = h.frame_pose(trunk, q)[:3, 2]
        lean[k] = np.degrees(np.arccos(np.clip(up[2] / np.linalg.norm(up), -1.0, 1.0)))
        for i, name in enumerate(("left_foot", "right_foot")):
            feet[k, i] = h.frame_pose(name, q)[:3, 3]
    stepping = np.zeros(len(Q), bool)
    steps: List[Dict[str, float]] = []
    slide = 0.0
    for s in plan.skills:
        if not _is_stepping(s["skill"]):
            continue
        t0, t1 = s["start_time"], s["start_time"] + s["duration"]
        inside = (times >= t0 - 1e-9) & (times <= t1 + 1e-9)
        stepping |= inside
        idx = np.flatnonzero(inside)
        if len(idx) < 2:
            continue
        travel = np.linalg.norm(np.diff(feet[idx, :, :2], axis=0), axis=2)  # (n-1, 2 feet)
        low = (feet[idx[1:], :, 2] < floor_band_m) & (feet[idx[:-1], :, 2] < floor_band_m)
        moved = travel.sum(axis=0)
        swings = []  # (start time, duration, horizontal travel)
        # Per swing: a foot's run of moving samples (a walk holds many, one per footstep)
        # that leaves the floor band somewhere; its slide is its travel within the band.
        for i in range(2):
            moving = travel[:, i] > 1e-7
            k = 0
            while k < len(moving):
                if not moving[k]:
                    k += 1
                    continue
                end = k
                while end < len(moving) and moving[end]:
                    end += 1
                lifted = np.any(feet[idx[k:end + 1], i, 2] >= floor_band_m)
                if lifted:
                    slide = max(slide, float(travel[k:end, i][low[k:end, i]].sum()))
                    swings.append((float(times[idx[k]]), float(times[idx[end]] - times[idx[k]]), float(travel[k:end, i].sum())))
                k = end
        swings.sort()
        starts = [w[0] for w in swings]
        steps.append({
            "skill": s["skill"], "travel_m": float(moved.max()), "duration_s": float(s["duration"]),
            "swings": len(swings),
            "swing_length_m": float(np.median([w[2] for w in swings])) if swings else None,
            "swing_s": float(np.median([w[1] for w in swings])) if swings else None,
            "step_period_s": float(np.median(np.diff(starts))) if len(starts) >= 2 else None,
        })
    final_mode = h.mode(Q[-1])
    return {
        "final_mode": final_mode,
        "ends_in_double_support": final_mode[:2] == "ss",
        "max_lean_stepping_deg": float(lean[stepping].max()) if stepping.any() else 0.0,
        "max_lean_deg": float(lean.max()),
        "max_swing_slide_mm": 1e3 * slide,
        "steps": steps,
    }
