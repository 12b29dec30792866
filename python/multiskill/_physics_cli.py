"""``multiskill simulate PLAN.json``: a plan checked in physics (MuJoCo; docs/physics.md).

    multiskill simulate plan.json [--json] [--video out.mp4] [--slowdown F | --auto-slowdown]
                                  [--no-replay]

Prints the report's summary (or all of it as JSON with ``--json``); exit 0 when the plan
passes (quasi-static at its timing, and stayed up in the replay), 1 when it does not, 2 on bad
input (a missing ``mujoco`` says which extra to install).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

__all__ = ["add_simulate", "run_simulate"]


def add_simulate(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", help="a plan file (multiskill plan ... -o plan.json)")
    p.add_argument("--json", action="store_true", help="print the whole report (with per-sample arrays) as JSON")
    p.add_argument("--video", metavar="OUT.mp4", help="render the simulated motion (headless MuJoCo: EGL or OSMesa)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--slowdown", type=float, default=1.0, metavar="F", help="play the plan F times slower (0.1: ten times faster)")
    g.add_argument("--auto-slowdown", action="store_true", help="slow the plan until the quasi-static check passes")
    p.add_argument("--no-replay", action="store_true", help="the quasi-static check only, no PD replay")
    p.add_argument("--view", action="store_true", help="then open the viewer: the planned motion and the simulated one beside it (until Ctrl-C)")
    p.add_argument("--port", type=int, help="the viewer's port with --view (default: a free one)")


def _fmt(v) -> str:
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else f"{v:.4g}"
    return "-" if v is None else str(v)


def run_simulate(args: argparse.Namespace) -> int:
    from .errors import InvalidArgumentError
    from .physics import simulate
    from .physics._sim import import_mujoco
    from .planning import Plan

    video_note = None
    if args.video:
        from .physics.video import why_no_video

        video_note = why_no_video()  # chooses MuJoCo's GL backend: before mujoco is imported
    import_mujoco()  # the missing extra named before anything else
    if not (math.isfinite(args.slowdown) and args.slowdown > 0):
        raise InvalidArgumentError(f"--slowdown: expected a number > 0, got {args.slowdown}")
    plan = Plan.load(args.plan)
    if not plan.solved:
        raise InvalidArgumentError(f"{args.plan}: the plan is not solved (status {plan.status!r}): nothing to simulate")
    if args.view and args.no_replay:
        raise InvalidArgumentError("--view: shows the replay beside the plan; it cannot go with --no-replay")
    report = simulate(plan, slowdown=args.slowdown, auto_slowdown=args.auto_slowdown, replay_plan=not args.no_replay or bool(args.video))
    if args.video:
        if video_note is not None:
            print(f"note: no video written: {video_note}", file=sys.stderr)
        else:
            from .physics import Sim
            from .physics.video import write_video

            r = report.replay
            n = write_video(Sim(plan.humanoid, plan.scene), r.times, r.q, args.video)
            print(f"wrote {args.video} ({n} frames)", file=sys.stderr)
    if args.json:
        print(report.to_json())
    else:
        for k, v in report.summary().items():
            print(f"{k:<30} {_fmt(v)}")
    if args.view:
        try:
            report.show(plan, block=True, port=args.port)
        except KeyboardInterrupt:
            pass
    return 0 if report.passes else 1
