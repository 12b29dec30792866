"""Plans checked in physics (MuJoCo): the quasi-static check and a PD replay.

    >>> import multiskill as ms
    >>> report = ms.simulate(plan)                    # doctest: +SKIP
    >>> report.passes, report.summary()["speed_limit"]  # doctest: +SKIP

Needs the ``physics`` extra (``pip install "multiskill[physics]"``: the PyPI ``mujoco``
package). What is built and why: ``docs/physics.md``. Modules: :mod:`.mjcf` (the MuJoCo model
from ours), :mod:`.quasistatic` (contact forces at every sample), :mod:`.replay` (servos
tracking the plan), :mod:`.video` (headless rendering).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Dict, Optional

import numpy as np

from .. import _native
from ..errors import InvalidArgumentError
from ..trajectory import Trajectory
from ._sim import Sim, import_mujoco
from .mjcf import FLOOR_FRICTION, build_mjcf
from .quasistatic import RESIDUAL_LIMIT, QuasiStaticReport, check
from .replay import ReplayReport, replay

__all__ = [
    "simulate", "SimulationReport", "quasi_static", "gate", "slowed_trajectory", "speed_limit_slowdown", "build_mjcf", "Sim",
    "CHECK_FPS", "AUTO_SLOWDOWN_MARGIN", "MAX_SLOWDOWN", "import_mujoco", "FLOOR_FRICTION", "RESIDUAL_LIMIT",
]

#: The quasi-static check's sample rate (its "every sample of a plan"): 20 ms apart, a few
#: millimetres of travel at the skills' speeds; velocities and accelerations are central
#: differences of these samples (Trajectory.v / .a).
CHECK_FPS = 50.0
#: The servos' target rate (the simulation's step).
REPLAY_FPS = 1000.0
#: An automatic slowdown is the plan's speed limit's inverse times this (the speed limit is
#: found to 1.6 %, and a plan exactly at its limit has no margin left).
AUTO_SLOWDOWN_MARGIN = 1.1
#: The most an automatic slowdown stretches a plan (its quasi-static search range's end).
MAX_SLOWDOWN = 64.0


def _positive(x: Any, field: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x <= 0:
        raise InvalidArgumentError(f"{field}: expected a finite number > 0, got {x!r}")
    return float(x)


def slowed_trajectory(traj: Trajectory, factor: float) -> Trajectory:
    """``traj`` played ``factor`` times slower (times × factor; its skills' times too)."""
    factor = _positive(factor, "slowdown")
    skills = []
    for s in traj.skills:
        s = dict(s)
        s["start_time"] = s["start_time"] * factor
        s["duration"] = s["duration"] * factor
        skills.append(s)
    return Trajectory(traj.humanoid, traj.times * factor, traj.Q, skills=skills)


def _plan_trajectory(plan, fps: float) -> Trajectory:
    if hasattr(plan, "trajectory") and hasattr(plan, "solved"):
        if not plan.solved:
            raise InvalidArgumentError(f"plan: not solved (status {plan.status!r}): there is no motion to simulate")
        return plan.trajectory(fps)
    if isinstance(plan, Trajectory):
        return plan.sample(fps)
    raise InvalidArgumentError(f"plan: expected a multiskill Plan or Trajectory, got {type(plan).__name__}")


def _task_hand(plan, traj: Trajectory):
    """The hand that reached (the last reach skill's), and the task's target."""
    hand = None
    for s in traj.skills:
        name = s.get("skill", "")
        if name.startswith("reach_"):
            hand = name.split("_", 1)[1]
    target = None
    task = getattr(plan, "task", None)
    if isinstance(task, dict) and task.get("target") is not None:
        target = np.asarray(task["target"], dtype=float)
        if hand is None and task.get("hand") in ("left", "right"):
            hand = task["hand"]
    return hand, target


def quasi_static(plan, model=None, *, scene=None, slowdown: float = 1.0, fps: float = CHECK_FPS, sim: Optional[Sim] = None) -> QuasiStaticReport:
    """The quasi-static check alone (:mod:`.quasistatic`) of a plan or trajectory played
    ``slowdown`` times slower."""
    h = model if model is not None else plan.humanoid
    slowdown = _positive(slowdown, "slowdown")
    sim = sim if sim is not None else Sim(h, scene if scene is not None else getattr(plan, "scene", None))
    return check(sim, _plan_trajectory(plan, _positive(fps, "fps")), slowdown)


def speed_limit_slowdown(qs: QuasiStaticReport) -> Optional[float]:
    """The slowdown that makes a plan pass given its check (1 if it passes as it is), or None
    when no slowdown can (the static check fails somewhere)."""
    if qs.passes_dynamic:
        return 1.0
    if not qs.passes_static:
        return None
    return min(MAX_SLOWDOWN, AUTO_SLOWDOWN_MARGIN / max(qs.speed_limit, 1.0 / MAX_SLOWDOWN))


@dataclass
class SimulationReport:
    """What :func:`simulate` found. ``quasi_static`` and ``replay`` hold the per-sample arrays;
    :meth:`summary` the numbers, :meth:`to_dict` / :meth:`to_json` everything."""

    model: str
    #: The slowdown the report is for (given, or found by ``auto_slowdown``).
    slowdown: float
    auto_slowdown: bool
    quasi_static: QuasiStaticReport
    replay: Optional[ReplayReport]
    #: The slowdowns tried by ``auto_slowdown``, in order (the last is ``slowdown``).
    tried: list

    @property
    def passes(self) -> bool:
        """Quasi-static at this timing (dynamic check) and, when replayed, stayed up."""
        ok = self.quasi_static.passes_dynamic
        return ok and (self.replay is None or not self.replay.fell)

    def summary(self) -> Dict[str, Any]:
        out: Dict[str, Any] = {"model": self.model, "slowdown": self.slowdown, "passes": self.passes}
        out.update(self.quasi_static.summary())
        if self.replay is not None:
            r = self.replay
            out.update(
                fell=r.fell,
                fall_time=r.fall_time,
                foot_slip=max(r.foot_slip.values()) if r.foot_slip else 0.0,
                hand=r.hand,
                hand_error_end=r.hand_error_end,
                max_com_error=r.max_com_error,
                max_hand_error=r.max_hand_error,
                realtime_factor=r.realtime_factor,
            )
        return out

    def to_dict(self, arrays: bool = True) -> Dict[str, Any]:
        d: Dict[str, Any] = {"format": "multiskill.simulation/1", "summary": self.summary(), "tried_slowdowns": list(self.tried)}
        if arrays:
            q = self.quasi_static
            d["quasi_static"] = {
                k: _json_array(getattr(q, k))
                for k in (
                    "times", "residual_force", "residual_torque", "dynamic_residual_force", "dynamic_residual_torque",
                    "friction_margin", "dynamic_friction_margin", "cop_margin", "dynamic_cop_margin", "max_speedup",
                )
            }
            d["quasi_static"]["support"] = list(q.support)
            if self.replay is not None:
                r = self.replay
                d["replay"] = {
                    "foot_slip": dict(r.foot_slip),
                    "hold": r.hold,
                    **{k: _json_array(getattr(r, k)) for k in ("times", "com_error", "hand_error", "tilt_deg", "q")},
                }
        return d

    def to_json(self, arrays: bool = True, indent: Optional[int] = None) -> str:
        return json.dumps(self.to_dict(arrays), indent=indent)

    def show(self, plan, block: bool = False, port: Optional[int] = None, **kwargs: Any):
        """The viewer on ``plan`` (:meth:`Plan.show`) with the simulated motion beside the
        planned one: the replay's body, translucent, on the plan's clock (the replay's times
        divided by the slowdown it ran at). Returns the running viewer."""
        from ..errors import InvalidArgumentError

        if self.replay is None:
            raise InvalidArgumentError("show: this report has no replay (simulated with replay_plan=False): no simulated motion to show")
        v = plan.show(block=False, port=port, **kwargs)
        v.add_ghost("simulated", np.asarray(self.replay.times) / self.slowdown, self.replay.q)
        fell = f"fell at {self.replay.fall_time:.2f} s" if self.replay.fell else "stayed up"
        v.set_note(f"translucent: the PD replay in MuJoCo at {self.slowdown:g}× slower ({fell})")
        if block:
            v.wait()
        return v


def _json_array(a) -> Any:
    """An array as nested lists, NaN as null (JSON has no NaN)."""
    return _nan_to_none(np.asarray(a, dtype=float).tolist())


def _nan_to_none(v):
    if isinstance(v, list):
        return [_nan_to_none(x) for x in v]
    return None if isinstance(v, float) and not math.isfinite(v) else v


def simulate(
    plan,
    model=None,
    *,
    scene=None,
    slowdown: float = 1.0,
    auto_slowdown: bool = False,
    replay_plan: bool = True,
    fps: float = CHECK_FPS,
) -> SimulationReport:
    """Checks ``plan`` (a :class:`multiskill.Plan`, or a :class:`multiskill.Trajectory`) in
    MuJoCo: the quasi-static check at every sample (statically and at the plan's timing) and,
    unless ``replay_plan=False``, a PD replay at 1 kHz with the floating base free.

    ``model``: the humanoid (default: the plan's); ``scene``: its obstacles (default: the
    plan's scene). ``slowdown``: play the plan this many times slower (0.1: ten times faster).
    ``auto_slowdown``: when the plan at that timing fails the dynamic check, slow it by its
    speed limit (× ``AUTO_SLOWDOWN_MARGIN``) until it passes (at most ``MAX_SLOWDOWN``); a
    plan that fails statically cannot be helped and is reported as it is.
    """
    h = model if model is not None else getattr(plan, "humanoid", None)
    if h is None:
        raise InvalidArgumentError("model: the trajectory's humanoid is unknown; pass model=")
    if getattr(plan, "humanoid", h).nq != h.nq:
        raise InvalidArgumentError(f"model: {h.name!r} has nq = {h.nq}, the plan's model nq = {plan.humanoid.nq}")
    slowdown = _positive(slowdown, "slowdown")
    fps = _positive(fps, "fps")
    scene = scene if scene is not None else getattr(plan, "scene", None)
    sim = Sim(h, scene)
    base = _plan_trajectory(plan, fps)
    tried = []
    while True:
        tried.append(slowdown)
        qs = check(sim, base, slowdown)
        if not auto_slowdown or qs.passes_dynamic:
            break
        k = speed_limit_slowdown(qs)
        if k is None or slowdown * k > MAX_SLOWDOWN * (1 + 1e-9) or len(tried) >= 4:
            break
        slowdown *= k
    rep = None
    if replay_plan:
        hand, target = _task_hand(plan, base)
        # The servos' targets at 1 kHz of the slowed clock, from the plan itself where it can
        # give them (a live plan samples its motions; a loaded one interpolates its file's).
        fine = _plan_trajectory(plan, min(_native.MAX_FPS, REPLAY_FPS / slowdown))
        rep = replay(sim, slowed_trajectory(fine, slowdown), hand, target)
    return SimulationReport(model=h.name, slowdown=slowdown, auto_slowdown=auto_slowdown, quasi_static=qs, replay=rep, tried=tried)


def gate(plan, slow: bool = False, fps: float = CHECK_FPS):
    """The planner's physics gate (``ms.plan(..., physics="check" | "slow")``): the
    quasi-static check at the plan's own timing; with ``slow``, a failing plan is slowed by
    its speed limit (× AUTO_SLOWDOWN_MARGIN) until it passes. Returns the plan (slowed or
    not) with ``Plan.physics`` set: the check's summary, ``passes`` and ``slowdown``."""
    sim = Sim(plan.humanoid, plan.scene)
    base = plan.trajectory(fps)
    slowdown = 1.0
    for _ in range(4):
        qs = check(sim, base, slowdown)
        k = speed_limit_slowdown(qs)
        if not slow or qs.passes_dynamic or k is None or slowdown * k > MAX_SLOWDOWN * (1 + 1e-9):
            break
        slowdown *= k
    out = plan.slowed(slowdown) if slowdown != 1.0 else plan
    summary = qs.summary()
    summary.update(passes=qs.passes_dynamic, slowdown=slowdown, checked_fps=fps)
    out._data["physics"] = summary
    return out
