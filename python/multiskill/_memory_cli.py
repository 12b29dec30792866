"""``multiskill memory ...``: look after a task memory file (docs/task-memory.md).

    multiskill memory stats [MEMORY] [--json]
    multiskill memory list [MEMORY] [--model M] [--hand H] [--scene S] [--limit N] [--json]
    multiskill memory show [MEMORY] ID
    multiskill memory prune [MEMORY] [--model M] [--hand H] [--scene S] [--older-than AGE|DATE]
                            [--keep-per-cell N] [--superseded] [--dry-run] [--json]
    multiskill memory export [MEMORY] OUT.jsonl        (OUT "-": standard output)
    multiskill memory merge [MEMORY] OTHER...          (memory files or JSON-lines exports)

The memory file is the first argument or ``--memory FILE``; only ``merge`` creates it.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import re
import sys
from typing import Any, List, Tuple

from .memory import Memory, record_json

__all__ = ["add_memory", "run_memory"]


def _usage(msg: str) -> Exception:
    """Bad arguments: one line, ``error: ...``, exit 2 (no usage text: the message says it)."""
    from .errors import InvalidArgumentError

    return InvalidArgumentError(msg)


def _open(path: str, create: bool = False) -> Memory:
    if not create and not os.path.lexists(path):
        from .errors import MemoryFileError

        raise MemoryFileError(f"{path}: no such task memory file", path)
    return Memory(path)


def _memory_and_operands(args: argparse.Namespace, what: str) -> Tuple[str, List[str]]:
    """The memory file (``--memory`` or the first positional) and the remaining operands."""
    items = list(getattr(args, "items", None) or [])
    if args.memory is not None:
        return args.memory, items
    if not items:
        raise _usage(f"memory {args.memory_command}: name the memory file (first argument or --memory FILE){what}")
    return items[0], items[1:]


def _age_or_date(text: str) -> Any:
    """``30d``, ``12h``, ``45m``, ``90s``, ``2w`` (an age) or an ISO date/time (naive = local)."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([smhdw])\s*", text)
    if m:
        n, unit = float(m.group(1)), m.group(2)
        return _dt.timedelta(seconds=n * {"s": 1, "m": 60, "h": 3600, "d": 86400, "w": 604800}[unit])
    try:
        return _dt.datetime.fromisoformat(text.strip())
    except ValueError:
        raise _usage(f"--older-than {text!r}: expected an age (30d, 12h, 45m, 90s, 2w) or an ISO date (2026-01-31)") from None


def _iso(t: float) -> str:
    return _dt.datetime.fromtimestamp(t, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S")


def _summary(e) -> dict:
    r = e.record
    return {
        "id": e.id,
        "added": _iso(e.added_at),
        "model": r["model"]["name"],
        "model_hash": r["model"]["hash"],
        "hand": r["hand"],
        "skill": r["skill"],
        "scene": r["scene"],
        "seed": r["seed"],
        "target": r["target"],
        "obstacles_start": len(r["obstacles_start"]),
        "obstacles_goal": len(r["obstacles_goal"]),
        "attractors": len(r["attractors"]),
        "rrt_nodes": r["stats"]["rrt_nodes"],
        "time_s": r["stats"]["time_s"],
    }


# --- the subcommands ---


def _stats(args: argparse.Namespace) -> int:
    path, _ = _memory_and_operands(args, "")
    with _open(path) as mem:
        s = mem.stats()
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    w = 9
    print(f"{'memory':<{w}}{s['path']}  (schema {s['schema_version']}, cell {s['cell_size']:g} m, {s['file_bytes'] / 1e6:.2f} MB)")
    span = f", added {s['first_added']} to {s['last_added']}" if s["tasks"] else ""
    print(f"{'tasks':<{w}}{s['tasks']}{span}")
    if s["tasks"]:
        print(f"{'models':<{w}}" + "; ".join(f"{m['name']} {m['hash'][:12]}: {m['tasks']}" for m in s["by_model"]))
        print(f"{'hands':<{w}}" + ", ".join(f"{h} {n}" for h, n in s["by_hand"].items()))
        print(f"{'scenes':<{w}}" + ", ".join(f"{x['scene'] if x['scene'] is not None else '(none)'} {x['tasks']}" for x in s["by_scene"]))
        print(f"{'skills':<{w}}" + ", ".join(f"{k} {n}" for k, n in s["by_skill"].items()))
    return 0


def _list(args: argparse.Namespace) -> int:
    path, _ = _memory_and_operands(args, "")
    if args.limit is not None and args.limit < 0:
        raise _usage(f"--limit {args.limit}: expected a count >= 0")
    rows = []
    with _open(path) as mem:
        for e in mem.entries(args.model, args.hand, args.scene):
            if args.limit is not None and len(rows) >= args.limit:
                break
            rows.append(_summary(e))
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'id':>6}  {'added (UTC)':<19}  {'model':<8} {'hand':<5} {'scene':<16} {'seed':>6}  {'target (body frame, m)':<24} {'obst.':>5} {'attr.':>5} {'nodes':>6} {'time':>7}")
    for r in rows:
        t = r["target"]
        scene = r["scene"] if r["scene"] is not None else "-"
        seed = r["seed"] if r["seed"] is not None else "-"
        print(
            f"{r['id']:>6}  {r['added']:<19}  {r['model'][:8]:<8} {r['hand']:<5} {scene[:16]:<16} {seed!s:>6}  "
            f"{f'({t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f})':<24} {r['obstacles_start']:>2}/{r['obstacles_goal']:<2} "
            f"{r['attractors']:>5} {r['rrt_nodes']:>6} {r['time_s']:>6.3f}s"
        )
    return 0


def _show(args: argparse.Namespace) -> int:
    path, ops = _memory_and_operands(args, " and the task id")
    if len(ops) != 1:
        raise _usage("memory show: expected one task id" + (f", got {len(ops)}: {' '.join(ops)}" if ops else ""))
    try:
        task_id = int(ops[0])
    except ValueError:
        raise _usage(f"memory show: the task id {ops[0]!r} is not an integer") from None
    with _open(path) as mem:
        record = mem.get(task_id)
    print(json.dumps({"id": task_id, "record": record}, indent=2))
    return 0


def _prune(args: argparse.Namespace) -> int:
    path, _ = _memory_and_operands(args, "")
    older = None if args.older_than is None else _age_or_date(args.older_than)
    if args.keep_per_cell is not None and args.keep_per_cell < 0:
        raise _usage(f"--keep-per-cell {args.keep_per_cell}: expected a count >= 0")
    if not (args.model or args.hand or args.scene or older is not None or args.keep_per_cell is not None or args.superseded):
        raise _usage("memory prune: say what to remove (--model, --hand, --scene, --older-than, --keep-per-cell, --superseded)")
    with _open(path) as mem:
        ids = mem.prune(
            model=args.model, hand=args.hand, scene=args.scene, older_than=older,
            keep_per_cell=args.keep_per_cell, superseded=args.superseded, dry_run=args.dry_run,
        )
        left = len(mem)
    if args.json:
        print(json.dumps({"removed": [] if args.dry_run else ids, "would_remove": ids if args.dry_run else [], "tasks_left": left}))
    else:
        verb = "would remove" if args.dry_run else "removed"
        shown = ", ".join(map(str, ids[:20])) + (", ..." if len(ids) > 20 else "")
        print(f"{verb} {len(ids)} task{'s' if len(ids) != 1 else ''}" + (f": {shown}" if ids else "") + f" ({left} in the memory)")
    return 0


def _export(args: argparse.Namespace) -> int:
    path, ops = _memory_and_operands(args, " and the output file")
    if len(ops) != 1:
        raise _usage("memory export: expected one output file (- for standard output)")
    out = ops[0]
    with _open(path) as mem:
        if out == "-":
            n = 0
            for e in mem.entries(args.model, args.hand, args.scene):
                sys.stdout.write(record_json(e.record) + "\n")
                n += 1
            sys.stdout.flush()
        else:
            n = mem.export(out, args.model, args.hand, args.scene)
            print(f"wrote {n} task{'s' if n != 1 else ''} to {out}")
    return 0


def _merge(args: argparse.Namespace) -> int:
    path, ops = _memory_and_operands(args, " and the files to merge into it")
    if not ops:
        raise _usage("memory merge: expected one or more files to merge (memory files or JSON-lines exports)")
    for o in ops:
        if not os.path.exists(o):
            from .errors import MemoryFileError

            raise MemoryFileError(f"{o}: no such file", o)
    results = []
    with _open(path, create=True) as mem:
        for o in ops:
            results.append({"file": o, **mem.import_(o)})
        total = len(mem)
    if args.json:
        print(json.dumps({"merged": results, "tasks": total}, indent=1))
    else:
        for r in results:
            print(f"{r['file']}: added {r['added']}, {r['duplicates']} already stored")
        print(f"{path}: {total} tasks")
    return 0


def _add_demo(args: argparse.Namespace) -> int:
    path, rest = _memory_and_operands(args, " and the segments file")
    if len(rest) != 1:
        raise _usage("memory add-demo: expected the memory file (unless --memory) and one segments file")
    with _open(path, create=True) as mem:
        i = mem.add_demonstration(rest[0], args.name, replace=args.replace)
        d = next(x for x in mem.demonstrations() if x["id"] == i)
    print(f"remembered {rest[0]} as demonstration {args.name!r} (id {i}): {', '.join(d['segments'])}")
    return 0


def _demos(args: argparse.Namespace) -> int:
    path, _ = _memory_and_operands(args, "")
    with _open(path) as mem:
        demos = mem.demonstrations()
    if args.json:
        print(json.dumps(demos, indent=2))
        return 0
    if not demos:
        print(f"{path}: no demonstrations (multiskill memory add-demo {path} SEGMENTS.json --name NAME)")
    for d in demos:
        print(f"{d['id']:>5}  {d['name']:<20} {d['added']}  {', '.join(d['segments'])}" + (f"  ({d['source']})" if d["source"] else ""))
    return 0


_SUBCOMMANDS = {
    "stats": ("counts by model, hand, scene; the file's size", _stats),
    "list": ("one line per stored task", _list),
    "show": ("print a stored task record (JSON)", _show),
    "prune": ("remove tasks: by model, hand, scene, age, density per grid cell, superseded models", _prune),
    "export": ("write the records as JSON lines", _export),
    "merge": ("add the tasks of other memory files or exports (identical records stored once)", _merge),
    "add-demo": ("remember a demonstration's segments (a demonstrated task) under a name", _add_demo),
    "demos": ("one line per remembered demonstration", _demos),
}


def add_memory(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="memory_command", metavar="SUBCOMMAND")
    sub.required = True
    for name, (help_text, _) in _SUBCOMMANDS.items():
        s = sub.add_parser(name, help=help_text, description=help_text)
        s.add_argument("--memory", metavar="FILE", help="the task memory file (or give it as the first argument)")
        if name in ("stats", "list", "prune", "demos"):
            s.add_argument("items", nargs="?", metavar="MEMORY", help="the task memory file")
        elif name == "add-demo":
            s.add_argument("items", nargs="+", metavar="[MEMORY] SEGMENTS", help="the task memory file (unless --memory; created if missing), then the segments file (docs/imitation.md)")
            s.add_argument("--name", required=True, help="the name relocations ask for it by (plan --memory FILE --demonstration NAME)")
            s.add_argument("--replace", action="store_true", help="replace a demonstration of that name")
        elif name == "show":
            s.add_argument("items", nargs="+", metavar="[MEMORY] ID", help="the task memory file (unless --memory), then the task's id")
        elif name == "export":
            s.add_argument("items", nargs="+", metavar="[MEMORY] OUT", help="the task memory file (unless --memory), then the JSON-lines file to write (- for standard output)")
        else:
            s.add_argument("items", nargs="+", metavar="[MEMORY] OTHER", help="the task memory file (unless --memory; created if missing), then the memory files or JSON-lines exports to add")
        if name in ("list", "prune", "export"):
            s.add_argument("--model", help="only the tasks of this model (name or kinematics hash)")
            s.add_argument("--hand", choices=("left", "right"), help="only the tasks of this hand")
            s.add_argument("--scene", help="only the tasks of this scene")
        if name == "list":
            s.add_argument("--limit", type=int, metavar="N", help="at most N tasks")
        if name == "prune":
            s.add_argument("--older-than", metavar="AGE|DATE", help="tasks added longer ago (30d, 12h) or before a date (2026-01-31)")
            s.add_argument("--keep-per-cell", type=int, metavar="N", help="keep only the newest N tasks of each grid cell (per model and hand)")
            s.add_argument("--superseded", action="store_true", help="tasks of a model whose newest task has another kinematics hash")
            s.add_argument("--dry-run", action="store_true", help="say what would be removed, remove nothing")
        if name in ("stats", "list", "prune", "merge", "demos"):
            s.add_argument("--json", action="store_true", help="print JSON")


def run_memory(args: argparse.Namespace) -> int:
    if not isinstance(args.items, list):  # stats, list, prune: one optional MEMORY
        args.items = [] if args.items is None else [args.items]
    if args.memory is not None and args.memory_command in ("stats", "list", "prune", "demos") and args.items:
        raise _usage(f"memory {args.memory_command}: the memory file given twice ({args.items[0]} and --memory {args.memory})")
    return _SUBCOMMANDS[args.memory_command][1](args)
