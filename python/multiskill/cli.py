"""The ``multiskill`` command line.

    multiskill check SCENE.toml [--json] [--model NAME|URDF] [--limbs PATH]
    multiskill models [--json]
    multiskill view SCENE.toml|TRAJ.csv [--trajectory TRAJ.csv] [--model NAME] [--scene SCENE.toml] [--port N]
    multiskill render SCENE.toml|TRAJ.csv [--out PNG] [--html HTML] [--frames N] ...
    multiskill export TRAJ.csv --model NAME [--csv OUT.csv] [--bvh OUT.bvh] [--gltf OUT.glb] [--fps F]
    multiskill plan SCENE.toml [--out PLAN.json] [--seed N] [--set K=V] [--memory TASKS.db [--learn]]
    multiskill learn SCENES... --memory TASKS.db [--seeds N] [--guided] [--workers N]
    multiskill batch SCENES... --out RESULTS.jsonl [--seeds 0-99] [--workers N] [--ray auto|ADDRESS]   (_batch_cli.py)
    multiskill memory stats|list|show|prune|export|merge [MEMORY] ...   (see _memory_cli.py)
    multiskill simulate PLAN.json [--json] [--video OUT.mp4] [--slowdown F | --auto-slowdown]   (_physics_cli.py)

Exit codes (every subcommand):

    0  success (``check``: the start configuration is valid)
    1  the answer is "no" (``check``: the start configuration is invalid)
    2  bad input: a file cannot be read or parsed, a bad argument, a missing robot package
    3  internal error (a bug: please report it)

Errors print ``error: <message>`` on stderr, without a traceback. Subcommands are entries
of ``COMMANDS``; ``plan`` and ``bench`` will join them. ``view``, ``render`` and ``export``
live in ``_motion_cli.py``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np

from . import __version__, _batch_cli, _memory_cli, _motion_cli, _physics_cli, robots
from ._humanoid import Humanoid
from ._scene import Scene
from .errors import InternalError, MultiskillError

__all__ = ["main", "EXIT_OK", "EXIT_NO", "EXIT_BAD_INPUT", "EXIT_INTERNAL"]

EXIT_OK = 0
EXIT_NO = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3


class _UsageError(Exception):
    """A combination of arguments argparse cannot reject by itself."""


@dataclass(frozen=True)
class Command:
    """A subcommand: its name, one-line help, argument declarations and runner (which
    returns the exit code)."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _jsonable(x: Any) -> Any:
    """numpy arrays and scalars as lists and floats; non-finite floats as None (strict JSON)."""
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        f = float(x)
        return f if math.isfinite(f) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


# --- check -------------------------------------------------------------------------------


def _add_check(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", metavar="SCENE.toml", help="the scene file")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument(
        "--model",
        metavar="NAME|URDF",
        help="the humanoid to use instead of the one the scene names: a built-in model "
        f"({', '.join(Humanoid.builtin_models)}), a robot ({', '.join(robots.names())}) or a URDF path",
    )
    p.add_argument("--limbs", metavar="PATH|NAME", help="the limb map for --model URDF (a path or a shipped name)")


def _run_check(args: argparse.Namespace) -> int:
    scene = Scene.load(args.scene)
    if args.limbs is not None and args.model is None:
        raise _UsageError("--limbs needs --model URDF")
    h = Humanoid.load(args.model, args.limbs) if args.model is not None else scene.load_humanoid()
    q = scene.start(h)
    result = scene.check(h, q)
    com = h.com(q)
    mode = h.mode(q)
    task = scene.task
    # Distance of the task's hand (the closer one for "either") from the target, at the start.
    hand_error: Optional[float] = None
    closest_hand: Optional[str] = None
    if task is not None:
        hands = ("left", "right") if task.hand == "either" else (task.hand,)
        dists = {s: float(np.linalg.norm(h.frame_pose(f"{s}_hand", q)[:3, 3] - task.target)) for s in hands}
        closest_hand = min(dists, key=dists.__getitem__)
        hand_error = dists[closest_hand]
    placement = scene.placement

    if args.json:
        out: Dict[str, Any] = {
            "scene": {
                "path": scene.path,
                "name": scene.name,
                "obstacles": [o.name for o in scene.obstacles],
                "floor": scene.floor,
            },
            "model": {
                "name": h.name,
                "source": h.source,
                "dof": h.dof,
                "nq": h.nq,
                "joints": len(h.joint_names),
                "total_mass": h.total_mass,
            },
            "placement": None if placement is None else {"position": placement["position"], "yaw": placement["yaw"]},
            "start": {"q": q, **result.to_dict()},
            "com": com,
            "mode": mode,
            "task": None
            if task is None
            else {
                "hand": task.hand,
                "target": task.target,
                "tolerance": task.tolerance,
                "orientation": task.orientation,
                "hand_distance": hand_error,
                "closest_hand": closest_hand,
            },
        }
        print(json.dumps(_jsonable(out), indent=2, allow_nan=False))
    else:
        w = 8
        print(f"{'scene':<{w}}{scene.path}" + (f"  ({scene.name})" if scene.name else ""))
        obs = scene.obstacles
        print(f"{'':<{w}}{len(obs)} obstacle{'s' if len(obs) != 1 else ''}" + (": " + ", ".join(o.name for o in obs) if obs else ""))
        print(f"{'model':<{w}}{h.name}  ({h.source})")
        print(f"{'':<{w}}dof {h.dof}, nq {h.nq}, {len(h.joint_names)} joints, {h.total_mass:.2f} kg")
        if placement is not None:
            x, y = placement["position"]
            print(f"{'start':<{w}}standing at ({x:.3f}, {y:.3f}), yaw {math.degrees(placement['yaw']):.1f} deg")
        else:
            print(f"{'start':<{w}}standing at the origin (the scene places no humanoid)")
        if result.valid:
            print(f"{'':<{w}}valid")
        else:
            print(f"{'':<{w}}INVALID ({result.kind}): {result.reason}")
        print(f"{'com':<{w}}({com[0]:.4f}, {com[1]:.4f}, {com[2]:.4f}) m")
        print(f"{'mode':<{w}}{mode}")
        if task is None:
            print(f"{'task':<{w}}none")
        else:
            t = task.target
            line = f"{task.hand} hand to ({t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}), tolerance {task.tolerance * 1000:.1f} mm"
            if task.orientation is not None:
                line += ", with orientation"
            print(f"{'task':<{w}}{line}")
            if hand_error is not None:
                print(f"{'':<{w}}the {closest_hand} hand is {hand_error:.3f} m from the target at the start")
    return EXIT_OK if result.valid else EXIT_NO


# --- models ------------------------------------------------------------------------------


def _add_models(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")


def _run_models(args: argparse.Namespace) -> int:
    builtin = list(Humanoid.builtin_models)
    rs = []
    for n in robots.names():
        i = robots.info(n)
        rs.append({**i, "installed": robots.is_installed(n)})
    if args.json:
        print(json.dumps({"builtin": builtin, "robots": rs}, indent=2))
    else:
        print("built-in models: " + ", ".join(builtin))
        print("robots (Humanoid.robot(name)):")
        for r in rs:
            state = "installed" if r["installed"] else f"not installed: pip install {r['package']}"
            print(f"  {r['name']:<8}{r['description']}  [{state}]")
    return EXIT_OK


# --- plan ---------------------------------------------------------------------------------


def _add_plan(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML) with a [task]")
    p.add_argument("--out", metavar="PLAN.json", help="write the plan file (JSON, multiskill.plan/1)")
    p.add_argument("--seed", type=int, default=0, help="random seed (the same seed gives the same plan; default 0)")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="S", help="seconds (default 10)")
    p.add_argument("--fps", type=float, default=60.0, help="trajectory rate in the plan file (default 60)")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="a planner setting, e.g. --set k1=200 --set mobility=false (see `multiskill settings`)",
    )
    p.add_argument("--model", help="override the scene's model (built-in name, robot name or URDF)")
    p.add_argument("--limbs", help="limb map for --model URDF")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--memory", metavar="TASKS.db", help="a task memory: the most similar remembered task guides the search")
    p.add_argument("--learn", action="store_true", help="add the solved task to --memory")
    p.add_argument(
        "--carry", choices=["none", "orientation", "line", "position"],
        help="a relocation scene: carry with this constraint instead of the scene's (none: the unconstrained baseline)",
    )
    p.add_argument(
        "--demonstration", metavar="NAME|SEGMENTS.json",
        help="a relocation scene: follow these segments (a file, or with --memory a remembered demonstration's name)",
    )


def _setting_value(key: str, text: str) -> Any:
    """A ``--set`` value, parsed and checked by the core's declaration of the setting."""
    from . import _native
    from .errors import InvalidArgumentError

    try:
        return _native.parse_setting(key, text)
    except InvalidArgumentError as e:
        raise _UsageError(f"--set: {e}") from None


def _settings_of(items: Sequence[str]) -> Dict[str, Any]:
    """The ``--set KEY=VALUE`` items as planner settings."""
    settings: Dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise _UsageError(f"--set {item!r}: expected KEY=VALUE")
        k, v = item.split("=", 1)
        settings[k.strip()] = _setting_value(k.strip(), v.strip())
    return settings


def _run_plan(args: argparse.Namespace) -> int:
    from .planning import plan as run_plan
    from .trajectory import _check_fps

    _check_fps(args.fps, 0.0)  # before the search, not after it (issue #19)
    scene = Scene.load(args.scene)
    if args.limbs is not None and args.model is None:
        raise _UsageError("--limbs needs --model URDF")
    h = Humanoid.load(args.model, args.limbs) if args.model is not None else scene.load_humanoid()
    settings = _settings_of(args.set)

    def progress(t: float) -> None:
        if t >= 1.0 and not args.json:
            print(f"  planning... {t:.1f} s", file=sys.stderr, flush=True)

    if args.learn and args.memory is None:
        raise _UsageError("--learn needs --memory TASKS.db")
    if args.demonstration is not None and scene.relocation is None:
        raise _UsageError("--demonstration: only a relocation scene ([task] kind = \"relocate\") follows a demonstration")
    memory = _open_memory(args.memory)
    try:
        result = run_plan(h, scene, seed=args.seed, time_limit=args.time_limit, progress=progress, memory=memory, learn=args.learn, carry=args.carry, demonstration=args.demonstration, **settings)
    finally:
        if memory is not None:
            memory.close()
    if args.out:
        result.save(args.out, fps=args.fps)
    st = result.stats
    if args.json:
        out = {
            "scene": scene.path,
            "model": h.name,
            "status": result.status,
            "duration": result.duration,
            "skills": result.skills,
            "stats": st,
            "settings": result.settings,
            "out": args.out,
            "guided_by": result.guided_by,
            "memory_id": result.memory_id,
            "relocation": result.relocation,
        }
        print(json.dumps(_jsonable(out), indent=2, allow_nan=False))
    else:
        print(f"{'scene':<9}{scene.path}")
        print(f"{'model':<9}{h.name}  ({h.source})")
        print(f"{'status':<9}{result.status}" + (f": {result._data.get('start_reason')}" if result._data.get("start_reason") else ""))
        if result.skills:
            print(f"{'plan':<9}{len(result.skills)} skills, {result.duration:.2f} s of motion")
            for s in result.skills:
                print(f"{'':<9}{s['start_time']:6.2f} s  {s['skill']:<12} {s['duration']:5.2f} s  {s['mode_before']} -> {s['mode_after']}")
        print(
            f"{'search':<9}{st['time_total'] * 1e3:.1f} ms: {st['expansions']} expansions, {st['rrt_nodes']} RRT nodes, "
            f"{st['motions_tried']} motions tried, {st['collision_checks']} checks (seed {args.seed})"
        )
        r = result.relocation
        if r is not None:
            turn = "" if r["max_turn_deg"] is None else f"; the hand turned at most {r['max_turn_deg']:.2f}°"
            kept = f"the {r['demonstration']} segments" if r.get("demonstration") else f"constraint {r['constraint']}"
            print(f"{'carry':<9}{r['object'] or 'nothing'} in the {r['hand']} hand, {kept}{turn}")
        if args.memory is not None:
            g = result.guided_by
            print(f"{'memory':<9}" + ("nothing similar remembered: planned from scratch" if g is None else f"guided by task {g['id']} (distance {g['distance']:.3f} m)")
                  + ("" if result.memory_id is None else f"; learned as task {result.memory_id}"))
        if args.out:
            print(f"{'wrote':<9}{args.out}")
    return EXIT_OK if result.status == "solved" else EXIT_NO


def _open_memory(path: Optional[str]):
    from .memory import Memory

    return None if path is None else Memory(path)


# --- learn -------------------------------------------------------------------------------


def _add_learn(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", nargs="+", metavar="SCENE.toml", help="scenes whose tasks to plan and remember")
    p.add_argument("--memory", required=True, metavar="TASKS.db", help="the task memory (created if missing)")
    p.add_argument("--seeds", type=int, default=1, metavar="N", help="plan each scene with seeds 0..N-1 (default 1)")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="S", help="seconds per plan (default 10)")
    p.add_argument("--guided", action="store_true", help="plan each task guided by what is already remembered (default: from scratch)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a planner setting (see `multiskill settings`)")
    p.add_argument("--json", action="store_true", help="print one JSON line per plan")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="plan on N worker processes (default 1; not with --guided, whose plans follow each other)")


def _run_learn(args: argparse.Namespace) -> int:
    from .planning import plan as run_plan

    if args.seeds < 1:
        raise _UsageError(f"--seeds: expected N >= 1, got {args.seeds}")
    if args.workers < 1:
        raise _UsageError(f"--workers: expected N >= 1, got {args.workers}")
    if args.guided and args.workers > 1:
        raise _UsageError("--guided plans each task with what the ones before it taught: it runs on one worker (drop --workers)")
    settings = _settings_of(args.set)
    scenes = [Scene.load(path) for path in args.scenes]  # all read before any planning
    if not args.guided:
        return _learn_batch(args, settings)
    memory = _open_memory(args.memory)
    total = len(scenes) * args.seeds
    learned = done = 0
    try:
        for scene in scenes:
            h = scene.load_humanoid()
            for seed in range(args.seeds):
                retrieval = "similarity" if args.guided else "none"
                plan = run_plan(h, scene, seed=seed, time_limit=args.time_limit, memory=memory, learn=True, retrieval=retrieval, **settings)
                done += 1
                learned += plan.memory_id is not None
                if args.json:
                    print(json.dumps({"scene": scene.path, "seed": seed, "status": plan.status, "memory_id": plan.memory_id, "time_s": plan.stats["time_total"]}), flush=True)
                else:
                    print(f"\r[{done}/{total}] {scene.path} seed {seed}: {plan.status}" + " " * 8, end="", file=sys.stderr, flush=True)
        if not args.json:
            print(file=sys.stderr)
            print(f"learned {learned} of {total} tasks; the memory holds {len(memory)}")
    finally:
        memory.close()
    return EXIT_OK


def _learn_batch(args: argparse.Namespace, settings: Dict[str, Any]) -> int:
    """Learning from scratch: every plan is independent, so ``plan_many`` plans them (on
    ``--workers`` processes) and this process writes the memory, in the jobs' order (the
    same ids as one after another)."""
    from .batch import jobs_for, plan_many

    jobs = jobs_for(args.scenes, range(args.seeds), settings=settings, time_limit=args.time_limit)
    memory = _open_memory(args.memory)
    try:
        batch = plan_many(jobs, backend="serial" if args.workers == 1 else "process", workers=args.workers,
                          progress=False, ordered=True, learn_into=memory, keep_plans=False)
        with batch:
            for r in batch:
                if args.json:
                    print(json.dumps({"scene": r.job.scene, "seed": r.job.seed, "status": r.status, "memory_id": r.memory_id, "time_s": r.time_s}), flush=True)
                else:
                    print(f"\r[{r.index + 1}/{len(jobs)}] {r.job.scene} seed {r.job.seed}: {r.status}" + " " * 8, end="", file=sys.stderr, flush=True)
        if not args.json:
            print(file=sys.stderr)
            lost = f" ({batch.counts['lost']} lost with their worker)" if batch.counts["lost"] else ""
            print(f"learned {batch.counts['learned'] + batch.counts['duplicates']} of {len(jobs)} tasks{lost}; the memory holds {len(memory)}")
    finally:
        memory.close()
    return EXIT_OK


# --- settings -------------------------------------------------------------------------------


def _add_settings(p: argparse.ArgumentParser) -> None:
    p.add_argument("--markdown", action="store_true", help="print the table of docs/planner-settings.md")
    p.add_argument("--json", action="store_true", help="print the declaration as JSON")


def _run_settings(args: argparse.Namespace) -> int:
    from .planning import settings_markdown, settings_schema

    if args.json:
        print(json.dumps(settings_schema(), indent=1))
    elif args.markdown:
        print(settings_markdown())
    else:
        for d in settings_schema():
            unit = f" ({d['unit']})" if d["unit"] else ""
            print(f"{d['name']:<22} {str(d['default']):<20} {d['kind']}{unit}: {d['doc']}")
    return EXIT_OK


COMMANDS: List[Command] = [
    Command("check", "check a scene's start configuration and show the model and task", _add_check, _run_check),
    Command("models", "list the built-in models and the known robots", _add_models, _run_models),
    Command("plan", "plan the scene's task (reach, step, balance) and write the plan file", _add_plan, _run_plan),
    Command("settings", "list the planner settings (for plan --set), with their defaults", _add_settings, _run_settings),
    Command("view", "serve the 3-D viewer of a scene or trajectory (prints the URL)", _motion_cli.add_view, _motion_cli.run_view),
    Command("render", "draw a film strip (PNG) or a self-contained HTML replay", _motion_cli.add_render, _motion_cli.run_render),
    Command("export", "write a trajectory as CSV, BVH or glTF", _motion_cli.add_export, _motion_cli.run_export),
    Command("learn", "plan scenes' tasks and remember the solved ones in a task memory", _add_learn, _run_learn),
    Command("batch", "plan scenes × seeds on a process pool or Ray, results as JSON lines", _batch_cli.add_batch, _batch_cli.run_batch),
    Command("memory", "look after a task memory: stats, list, show, prune, export, merge", _memory_cli.add_memory, _memory_cli.run_memory),
    Command("simulate", "check a plan in physics (MuJoCo): quasi-static forces and a PD replay", _physics_cli.add_simulate, _physics_cli.run_simulate),
]


# --- entry point -------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="multiskill",
        description="Whole-body humanoid motion planning by skill coordination (Kallmann & Jiang 2010).",
        epilog="exit codes: 0 ok/valid, 1 invalid, 2 bad input, 3 internal error",
    )
    parser.add_argument("--version", action="version", version=f"multiskill {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for c in COMMANDS:
        p = sub.add_parser(c.name, help=c.help, description=c.help)
        c.add_arguments(p)
        p.set_defaults(_run=c.run)
    return parser


def _error(msg: str) -> None:
    print(f"error: {msg}", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Runs the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)  # exits with 2 on a usage error, as argparse does
    try:
        return args._run(args)
    except _UsageError as e:
        parser.print_usage(sys.stderr)
        _error(str(e))
        return EXIT_BAD_INPUT
    except InternalError as e:
        _error(str(e))
        return EXIT_INTERNAL
    except MultiskillError as e:
        _error(str(e))
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into `head`
        return EXIT_OK
    except OSError as e:  # e.g. a file the Python side opens itself
        _error(str(e))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _error("interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
