"""``multiskill batch``: plan scenes × seeds on a process pool or Ray, results as JSON lines.

    multiskill batch SCENES... [--seeds 0-99] [--set K=V] --out results.jsonl [--plans DIR]
                     [--workers N] [--ray auto|ADDRESS] [--time-limit S] [--ordered]
                     [--memory TASKS.db] [--quiet]

One JSON object per line in ``--out`` (``docs/batch.md``), written and flushed as each result
arrives, so the file is valid JSON lines whenever it is read, a Ctrl-C included (exit 130;
the lines of the jobs that finished are there). Exit 0 when every job ran (whatever the
planner's status), 1 when some job failed (a status of ``multiskill.batch.BATCH_STATUSES``),
2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path
from typing import List

__all__ = ["add_batch", "run_batch", "parse_seeds"]


def parse_seeds(text: str) -> List[int]:
    """``0-99`` (both ends included), ``7``, or a comma list of both (``0-9,20,30-39``)."""
    from .errors import InvalidArgumentError

    seeds: List[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise InvalidArgumentError(f"--seeds {text!r}: expected N, A-B or a comma list of them (e.g. 0-99)")
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) is not None else a
        if b < a:
            raise InvalidArgumentError(f"--seeds {part.strip()!r}: the range ends before it starts")
        seeds.extend(range(a, b + 1))
    return seeds


def add_batch(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenes", nargs="+", metavar="SCENE.toml", help="scenes whose tasks to plan")
    p.add_argument("--seeds", default="0", metavar="SPEC", help="seeds per scene: 0-99, 7, or a comma list (default 0)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a planner setting for every job (see `multiskill settings`)")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="S", help="seconds per plan (default 10)")
    p.add_argument("--out", required=True, metavar="RESULTS.jsonl", help="the results, one JSON line per job as it finishes")
    p.add_argument("--plans", metavar="DIR", help="also write each plan file (multiskill.plan/1) into DIR as SCENE_seedN.json")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes (default: every core); with --ray, tasks in flight")
    p.add_argument("--ray", metavar="auto|ADDRESS", help="run on Ray: auto (RAY_ADDRESS, else a local Ray) or a cluster's address")
    p.add_argument("--ordered", action="store_true", help="write the lines in job order (scene, then seed) instead of as they finish")
    p.add_argument("--memory", metavar="TASKS.db", help="learn the solved tasks into this task memory (written by this process alone)")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def run_batch(args: argparse.Namespace) -> int:
    from .batch import BATCH_STATUSES, jobs_for, plan_many
    from .cli import _settings_of
    from .errors import InvalidArgumentError
    from ._scene import Scene

    seeds = parse_seeds(args.seeds)
    if args.workers is not None and args.workers < 1:
        raise InvalidArgumentError(f"--workers: expected N >= 1, got {args.workers}")
    settings = _settings_of(args.set)
    for path in args.scenes:  # every scene read once here: a bad file is exit 2 before any work
        Scene.load(path)
    jobs = jobs_for(args.scenes, seeds, settings=settings, time_limit=args.time_limit)
    plans_dir = Path(args.plans) if args.plans else None
    if plans_dir is not None:
        plans_dir.mkdir(parents=True, exist_ok=True)
    if args.ray is not None:
        backend, address = "ray", (None if args.ray == "local" else args.ray)
        if args.ray == "auto":
            address = os.environ.get("RAY_ADDRESS")  # else Ray's own default: a local Ray
    else:
        backend, address = "auto", None
    stems = [Path(s).stem for s in args.scenes]
    clash = len(set(stems)) != len(stems)  # two scenes of one name: their plan files take the index
    failed = 0
    out = open(args.out, "w", encoding="utf-8")
    batch = plan_many(jobs, backend=backend, workers=args.workers, progress=not args.quiet, ordered=args.ordered,
                      learn_into=args.memory, keep_plans=plans_dir is not None, ray_address=address)
    try:
        for r in batch:
            line = r.to_dict()
            if plans_dir is not None and r.plan_data is not None:
                name = f"{stems[r.index // len(seeds)]}{f'_{r.index // len(seeds)}' if clash else ''}_seed{r.job.seed}.json"
                (plans_dir / name).write_text(json.dumps(r.plan_data, indent=1))
                line["plan"] = str(plans_dir / name)
            # One write per line, flushed: an interrupted run leaves whole lines only.
            out.write(json.dumps(_strict(line), allow_nan=False) + "\n")
            out.flush()
            failed += r.status in BATCH_STATUSES
    except KeyboardInterrupt:
        batch.close()
        out.close()
        c = batch.counts
        print(f"error: interrupted: {c['done']} of {len(jobs)} jobs finished, in {args.out}", file=sys.stderr)
        return 130
    finally:
        batch.close()
        out.close()
    c = batch.counts
    learned = f"; learned {c['learned']} into {args.memory} ({c['lost']} lost with their worker)" if args.memory else ""
    print(f"{c['done']} jobs: {c['solved']} solved, {c['failed']} failed{learned}; wrote {args.out}", file=sys.stderr)
    return 0 if failed == 0 else 1


def _strict(x):
    """Non-finite floats as None (strict JSON), numpy values as Python ones."""
    from .cli import _jsonable

    return _jsonable(x)
