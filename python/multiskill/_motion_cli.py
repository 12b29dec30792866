"""The ``view``, ``render`` and ``export`` subcommands (registered in ``cli.COMMANDS``).

Each takes one input file, by its suffix:

- ``SCENE.toml``: the scene, with its humanoid standing at the start (or replaying
  ``--trajectory TRAJ.csv``);
- ``TRAJ.csv``: a trajectory (``Trajectory.to_csv``); a CSV file does not name its model, so
  ``--model`` or ``--scene`` (whose humanoid is used) says which;
- ``plan.json``: plans, once the planner writes them (not yet).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Optional, Tuple

from ._humanoid import Humanoid
from ._scene import Scene
from .errors import InvalidArgumentError
from .trajectory import DEFAULT_FPS, Trajectory

__all__ = ["add_view", "run_view", "add_render", "run_render", "add_export", "run_export"]


def _usage(msg: str) -> Exception:
    from .cli import _UsageError

    return _UsageError(msg)


def _add_inputs(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("input", metavar="SCENE.toml|TRAJ.csv", help=f"the scene or trajectory to {what}")
    p.add_argument("--model", metavar="NAME|URDF", help="the humanoid (needed for a CSV file without --scene; overrides the scene's)")
    p.add_argument("--limbs", metavar="PATH|NAME", help="the limb map for --model URDF")
    p.add_argument("--scene", metavar="SCENE.toml", help="the scene a trajectory moves in (obstacles, target, floor)")
    p.add_argument("--trajectory", metavar="TRAJ.csv", help="with a scene as input: the trajectory to show")


def _load(args: argparse.Namespace) -> Tuple[Humanoid, Optional[Scene], Optional[Trajectory]]:
    """(humanoid, scene or None, trajectory or None) from the input and the options."""
    path = Path(args.input)
    suffix = path.suffix.lower()
    if args.limbs is not None and args.model is None:
        raise _usage("--limbs needs --model URDF")
    if suffix == ".json":
        from .planning import Plan

        plan = Plan.load(path)
        h = Humanoid.load(args.model, args.limbs) if args.model is not None else plan.humanoid
        scene_p = Scene.load(args.scene) if getattr(args, "scene", None) else plan.scene
        return h, scene_p, plan.trajectory()
    scene: Optional[Scene] = None
    traj_path: Optional[str] = None
    if suffix == ".toml":
        if args.scene is not None:
            raise _usage("--scene is for a trajectory input; the input is a scene already")
        scene = Scene.load(path)
        traj_path = args.trajectory
    elif suffix == ".csv":
        if args.trajectory is not None:
            raise _usage("--trajectory is for a scene input; the input is a trajectory already")
        scene = Scene.load(args.scene) if args.scene is not None else None
        traj_path = str(path)
    else:
        raise InvalidArgumentError(f"{path}: unknown input type {suffix or '(no suffix)'!r}: expected a scene (.toml) or a trajectory (.csv)")
    if args.model is not None:
        h = Humanoid.load(args.model, args.limbs)
    elif scene is not None:
        h = scene.load_humanoid()
    else:
        raise _usage("a CSV trajectory does not name its model: add --model NAME (or --scene SCENE.toml)")
    traj = Trajectory.from_csv(h, traj_path) if traj_path is not None else None
    return h, scene, traj


# --- view --------------------------------------------------------------------------------


def add_view(p: argparse.ArgumentParser) -> None:
    _add_inputs(p, "show")
    p.add_argument("--host", default="127.0.0.1", help="the address to serve on (default 127.0.0.1; 0.0.0.0 for every interface)")
    p.add_argument("--port", type=int, default=None, help="the port (default: a free one, printed; a given port is tried first, then the next free one)")


def run_view(args: argparse.Namespace) -> int:
    from .viewer import show

    h, scene, traj = _load(args)
    show(h, scene, traj, host=args.host, port=args.port, block=True)
    return 0


# --- render ------------------------------------------------------------------------------


def _size(text: str) -> Tuple[int, int]:
    try:
        w, hh = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if not (16 <= w <= 4000 and 16 <= hh <= 4000):
        raise argparse.ArgumentTypeError(f"each side must be 16 to 4000 pixels, got {text!r}")
    return w, hh


def add_render(p: argparse.ArgumentParser) -> None:
    _add_inputs(p, "draw")
    p.add_argument("--out", metavar="PNG", help="write a film strip of key postures (PNG)")
    p.add_argument("--html", metavar="HTML", help="write a self-contained HTML page that replays the motion")
    p.add_argument("--frames", type=int, help="key postures in the strip (default: skill boundaries, else 5)")
    p.add_argument("--panel-size", type=_size, default=(360, 480), metavar="WxH", help="pixels per panel (default 360x480)")
    p.add_argument("--elev", type=float, default=16.0, help="camera elevation, degrees (default 16)")
    p.add_argument("--azim", type=float, default=-58.0, help="camera azimuth, degrees (default -58)")
    p.add_argument("--fps", type=float, default=30.0, help="HTML frames per second (default 30)")
    p.add_argument("--json", action="store_true", help="print what was written as one JSON object")


def run_render(args: argparse.Namespace) -> int:
    if args.out is None and args.html is None:
        raise _usage("nothing to render: give --out PNG and/or --html HTML")
    if args.frames is not None and args.frames < 1:
        raise _usage("--frames must be at least 1")
    h, scene, traj = _load(args)
    out = {}
    if args.out is not None:
        from .viewer.film import render_png

        w, hh = render_png(args.out, h, scene, traj, frames=args.frames, panel_size=args.panel_size, elev=args.elev, azim=args.azim)
        out["png"] = {"path": args.out, "width": w, "height": hh}
    if args.html is not None:
        from .viewer.html import write_html

        write_html(args.html, h, scene, traj, fps=args.fps)
        out["html"] = {"path": args.html, "bytes": os.path.getsize(args.html)}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        if "png" in out:
            print(f"wrote {out['png']['path']} ({out['png']['width']}x{out['png']['height']} px)")
        if "html" in out:
            print(f"wrote {out['html']['path']} ({out['html']['bytes'] // 1024} KiB)")
    return 0


# --- export ------------------------------------------------------------------------------


def add_export(p: argparse.ArgumentParser) -> None:
    _add_inputs(p, "export")
    p.add_argument("--csv", metavar="OUT.csv", help="joint trajectories: time, root pose, one column per joint")
    p.add_argument("--velocities", action="store_true", help="with --csv: add the velocity and acceleration columns (v_*, a_*; Pinocchio's convention)")
    p.add_argument("--bvh", metavar="OUT.bvh", help="a BVH skeleton and animation (Y up; see multiskill.export.bvh)")
    p.add_argument("--gltf", metavar="OUT.glb", help="a binary glTF file with the animated body (and the scene's obstacles)")
    p.add_argument("--fps", type=float, help=f"resample at this rate first (BVH default: the samples if equally spaced, else {DEFAULT_FPS:g})")


def run_export(args: argparse.Namespace) -> int:
    if args.csv is None and args.bvh is None and args.gltf is None:
        raise _usage("nothing to export: give --csv, --bvh and/or --gltf")
    if args.fps is not None and not args.fps > 0:
        raise _usage("--fps must be positive")
    h, scene, traj = _load(args)
    if traj is None:  # a scene alone: its start posture, one frame
        traj = Trajectory(h, [0.0], [(scene or Scene.empty()).start(h)])
    if args.fps is not None:
        traj = traj.sample(args.fps)
    if args.velocities and args.csv is None:
        raise _usage("--velocities is for --csv")
    if args.csv is not None:
        traj.to_csv(args.csv, velocities=args.velocities)
        print(f"wrote {args.csv} ({len(traj)} sample{'s' if len(traj) != 1 else ''}, {len(traj.column_names)} columns)")
    if args.bvh is not None:
        traj.to_bvh(args.bvh, fps=args.fps)
        print(f"wrote {args.bvh}")
    if args.gltf is not None:
        from .export.gltf import write_gltf

        write_gltf(traj, args.gltf, scene=scene)
        print(f"wrote {args.gltf}")
    return 0
