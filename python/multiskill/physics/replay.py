"""PD replay: the plan's joint trajectory as the servos' position targets at 1 kHz, the
floating base free, from the plan's start; what the simulated body did."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np

from ._sim import q_from_mujoco, q_to_mujoco
from .mjcf import TIMESTEP

__all__ = ["ReplayReport", "replay", "FALL_TILT_DEG", "FALL_DROP", "HOLD_FALL_TIMES"]

#: The body fell when its root tilts this far from the plan's root orientation...
FALL_TILT_DEG = 45.0
#: ... or its root drops below the plan's by this fraction of the leg's length (a knee bent
#: far beyond any plan's; a fallen body lies far lower still).
FALL_DROP = 0.33
#: After the plan ends the last targets are held for this many of the body's fall times
#: √(COM height / g): a posture that cannot hold has toppled well within it.
HOLD_FALL_TIMES = 5.0
#: Per-sample arrays are kept at this rate (the simulation runs at 1 kHz).
RECORD_FPS = 100.0


@dataclass
class ReplayReport:
    fell: bool
    #: When the fall was detected (s, the plan's clock), else None.
    fall_time: Optional[float]
    #: Per foot frame, the largest horizontal slide of its sole while it supported (m).
    foot_slip: Dict[str, float]
    #: The task hand's distance to the target at the end of the hold (m), None if no target.
    hand: Optional[str]
    hand_error_end: Optional[float]
    #: The largest distance between simulated and planned COM, and hand frame (m).
    max_com_error: float
    max_hand_error: Optional[float]
    #: Simulated seconds per wall-clock second.
    realtime_factor: float
    duration: float
    hold: float
    #: At RECORD_FPS: times (s), simulated q (ours), COM error, hand error, root tilt (deg).
    times: np.ndarray
    q: np.ndarray
    com_error: np.ndarray
    hand_error: np.ndarray
    tilt_deg: np.ndarray


def _z_axis(Q: np.ndarray) -> np.ndarray:
    """World z axis of the root's frame for (n, nq) configurations (quaternion x, y, z, w)."""
    x, y, z, w = (Q[:, 3 + k] for k in range(4))
    return np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], axis=1)


def replay(sim, traj, hand: Optional[str] = None, target: Optional[np.ndarray] = None, progress: Optional[Callable[[float], None]] = None) -> ReplayReport:
    """Replays ``traj`` (resampled at 1 kHz) on the servos of ``sim``, then holds its last
    targets for HOLD_FALL_TIMES fall times. ``hand`` ("left" / "right") and ``target`` (3,):
    the task's hand and target, for the hand errors."""
    mujoco = sim.mujoco
    h = sim.h
    m, d = sim.model, sim.data
    mujoco.mj_resetData(m, d)
    fine = traj.sample(1.0 / TIMESTEP)
    Qp = fine.Q
    hold = HOLD_FALL_TIMES * sim.fall_time
    n_plan = len(Qp)
    n_total = n_plan + int(math.ceil(hold / TIMESTEP))
    d.qpos[:] = q_to_mujoco(Qp[0])
    d.qvel[:] = 0.0
    nj = Qp.shape[1] - 7
    rates = fine.v[:, 6:]  # the joints' rates: the velocity servos' targets
    d.ctrl[:nj] = Qp[0, 7:]
    d.ctrl[nj:] = 0.0
    mujoco.mj_forward(m, d)
    qpos = np.empty((n_total, m.nq))
    t0 = time.perf_counter()
    for k in range(n_total):
        if k < n_plan:
            d.ctrl[:nj] = Qp[k, 7:]
            d.ctrl[nj:] = rates[k]
        else:
            d.ctrl[nj:] = 0.0
        mujoco.mj_step(m, d)
        qpos[k] = d.qpos
    wall = time.perf_counter() - t0
    Qs = q_from_mujoco(qpos)
    Qs[:, 3:7] /= np.linalg.norm(Qs[:, 3:7], axis=1, keepdims=True)
    # The plan at the same instants (after its end: its last configuration).
    Qref = Qp[np.minimum(np.arange(1, n_total + 1), n_plan - 1)]
    times = fine.start_time + np.arange(1, n_total + 1) * TIMESTEP

    com_err = np.linalg.norm(h.com_batch(Qs) - h.com_batch(Qref), axis=1)
    zs, zr = _z_axis(Qs), _z_axis(Qref)
    tilt = np.degrees(np.arccos(np.clip(np.sum(zs * zr, axis=1), -1.0, 1.0)))
    drop = Qref[:, 2] - Qs[:, 2]
    fallen = (tilt > FALL_TILT_DEG) | (drop > FALL_DROP * sim.leg_length)
    fell = bool(fallen.any())
    fall_time = float(times[int(np.argmax(fallen))]) if fell else None

    # Feet: slide while supporting (the plan's mode at the same instant says which support).
    feet = [(0, h.limb_info("left_leg")["end_frame"]), (1, h.limb_info("right_leg")["end_frame"])]
    stride = max(1, int(round(1.0 / (TIMESTEP * RECORD_FPS))))
    idx = np.arange(0, n_total, stride)
    foot_names = [f for _, f in feet]
    sim_feet = h.fk_batch(Qs[idx], frames=foot_names)[:, :, :2, 3]
    modes = [h.mode(q) for q in Qref[idx]]
    slip = {}
    for k, frame in feet:
        worst, anchor = 0.0, None
        for s_i, mode in enumerate(modes):
            if mode[k] == "s":
                if anchor is None:
                    anchor = sim_feet[s_i, k]
                worst = max(worst, float(np.linalg.norm(sim_feet[s_i, k] - anchor)))
            else:
                anchor = None
        slip[frame] = worst

    hand_frame = None if hand is None else f"{hand}_hand"
    hand_err = np.full(len(idx), np.nan)
    hand_end = max_hand = None
    if hand_frame is not None:
        hs = h.fk_batch(Qs[idx], frames=[hand_frame])[:, 0, :3, 3]
        hr = h.fk_batch(Qref[idx], frames=[hand_frame])[:, 0, :3, 3]
        hand_err = np.linalg.norm(hs - hr, axis=1)
        max_hand = float(hand_err.max())
        if target is not None:
            hand_end = float(np.linalg.norm(h.frame_pose(hand_frame, Qs[-1])[:3, 3] - np.asarray(target, dtype=float)))
    sim_time = n_total * TIMESTEP
    return ReplayReport(
        fell=fell,
        fall_time=fall_time,
        foot_slip=slip,
        hand=hand,
        hand_error_end=hand_end,
        max_com_error=float(com_err.max()),
        max_hand_error=max_hand,
        realtime_factor=sim_time / wall if wall > 0 else float("inf"),
        duration=float(fine.duration),
        hold=float(hold),
        times=times[idx],
        q=Qs[idx],
        com_error=com_err[idx],
        hand_error=hand_err,
        tilt_deg=tilt[idx],
    )
