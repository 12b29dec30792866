"""Task memory benchmark: ``Memory.candidates()`` and ``Memory.add()`` with 1,000 and 100,000
stored tasks (issue 14's target: a candidates() call <= 1 ms median with 100,000).

    python bench/memory.py            # from the repository root, ~3-5 minutes
    python bench/memory.py --quick    # 1,000 and 10,000 tasks

There is no peer: no other planner keeps a task memory keyed by local obstacles, and a
general-purpose store would not answer the same query; the figures stand alone, against the
issue's target.

The records are generated, the size of the built-in human's (41 values a configuration, a
7-joint arm, 8 reach parameters), with 0-6 obstacle boxes near the start and near the target,
10-40 path points and 2-6 attractors (about 2.5 kB of JSON each). One model, both hands, half
the tasks each; targets uniform in each hand's box in the body frame (x 0-0.8 m, y -0.8-0.3 m
for the right hand and mirrored for the left, z 0.2-1.8 m: 1.41 m³), so 100,000 tasks put
~35,000 tasks per m³ under each hand: a memory built from many learning runs over a
workspace, denser than any one scene family would make it.

Timed:
- ``candidates(model_hash, hand, target, radius)`` at 1,000 query targets drawn as the stored
  ones, radius 0.05, 0.1 and 0.2 m, on memories with cell sizes 0.05, 0.1 (the default) and
  0.2 m (the 0.05 and 0.2 m files made by ``import_`` of the first); median, p95, and the
  median number returned. Also candidates() plus reading every
  candidate's scoring arrays (what the similarity's scorer does next).
- both ways of answering: ``sql`` (``Memory(target_index=False)``: the grid's cells in the
  file) and ``index`` (``target_index=True``: the in-process index of the targets, timed
  once built; the scoring arrays then read on first use). The index's build (the first
  query) is timed apart, and the automatic choice (``Memory(path)``) by how many queries it
  answers by SQL before it builds the index.
- wall time and this process's CPU time (``time.process_time``) per call: the machine is
  shared, and the CPU time is what the call cost with the processor to itself.
- ``add(record)``: one transaction each (WAL, synchronous=FULL: one fsync per add), 200 adds
  into the filled memory; ``add_many`` per record when filling (1,000 a transaction).
- opening the filled memory, and its file size.

Writes one JSON line per figure to ``bench/results/memory.jsonl`` (appended, each line with
the run's properties) and the table to ``bench/results/memory.md`` (overwritten).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

from _runinfo import base_properties

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "bench" / "results"
from multiskill.memory import Memory

MODEL_HASH = "5e1f0c3a9b7d2e48"
NQ, ARM, N_PARAMS = 41, list(range(27, 34)), 8
SEED = 1
TARGET_MS = 1.0


def _quat(rng: np.random.Generator) -> List[float]:
    q = rng.standard_normal(4)
    return (q / np.linalg.norm(q)).tolist()


def _target(rng: np.random.Generator, hand: str) -> List[float]:
    y = rng.uniform(-0.8, 0.3)
    return [float(rng.uniform(0.0, 0.8)), float(y if hand == "right" else -y), float(rng.uniform(0.2, 1.8))]


def _boxes(rng: np.random.Generator, centre: List[float]) -> List[List[float]]:
    return [
        (np.asarray(centre) + rng.uniform(-0.3, 0.3, 3)).tolist() + rng.uniform(0.01, 0.3, 3).tolist() + _quat(rng)
        for _ in range(int(rng.integers(0, 7)))
    ]


def make_record(rng: np.random.Generator, i: int) -> Dict[str, Any]:
    hand = "right" if i % 2 else "left"
    target = _target(rng, hand)

    def q() -> List[float]:
        v = rng.uniform(-1.0, 1.0, NQ).tolist()
        v[3:7] = _quat(rng)
        return v

    start_q = q()
    return {
        "format": "multiskill-task",
        "version": 1,
        "model": {"name": "human", "hash": MODEL_HASH},
        "hand": hand,
        "skill": f"reach_{hand}",
        "scene": f"family-{i % 7}",
        "seed": i,
        "target": target,
        "orientation": None if i % 3 == 0 else _quat(rng),
        "start_q": start_q,
        "goal_q": q(),
        "arm": ARM,
        "start_param": rng.uniform(-1, 1, N_PARAMS).tolist(),
        "goal_param": rng.uniform(-1, 1, N_PARAMS).tolist(),
        "obstacles_start": _boxes(rng, [0.2, -0.2 if hand == "right" else 0.2, 1.0]),
        "obstacles_goal": _boxes(rng, target),
        "radius": 0.3,
        "path": rng.uniform(-1, 1, (int(rng.integers(10, 41)), 3)).tolist(),
        "attractors": rng.uniform(-1, 1, (int(rng.integers(2, 7)), N_PARAMS)).tolist(),
        "stats": {"rrt_nodes": int(rng.integers(0, 5000)), "collision_checks": int(rng.integers(0, 100000)),
                  "reach_checks": int(rng.integers(0, 2000)), "time_s": float(rng.uniform(0, 3))},
        "mobility": {"skills": ["balance", f"reach_{hand}"], "stance": rng.uniform(-1, 1, 3).tolist(), "steps": []},
    }


def fill(path: Path, n: int, cell_size: float) -> Dict[str, float]:
    rng = np.random.default_rng(SEED)
    t_gen = t_add = 0.0
    with Memory(path, cell_size=cell_size) as mem:
        for start in range(0, n, 1000):
            t0 = time.perf_counter()
            batch = [make_record(rng, i) for i in range(start, min(n, start + 1000))]
            t1 = time.perf_counter()
            mem.add_many(batch)
            t_add += time.perf_counter() - t1
            t_gen += t1 - t0
            if start % 20000 == 0 and n > 20000:
                print(f"  filled {start + len(batch)} / {n}", file=sys.stderr, flush=True)
        assert len(mem) == n
    return {"add_many_us_per_record": t_add / n * 1e6, "generate_us_per_record": t_gen / n * 1e6}


def time_switch(path: Path, radius: float, limit: int) -> Dict[str, float]:
    """The automatic choice: the queries answered by SQL before the index is built, and that
    build's time (the query that built it)."""
    rng = np.random.default_rng(SEED + 3)
    with Memory(path) as mem:
        for k in range(limit):
            hand = ("left", "right")[k % 2]
            t0 = time.perf_counter()
            mem.candidates(MODEL_HASH, hand, _target(rng, hand), radius)
            dt = time.perf_counter() - t0
            if mem._index is not None:
                return {"sql_queries_before_index": k, "index_build_ms": dt * 1e3}
    return {"sql_queries_before_index": limit, "index_build_ms": float("nan")}


def time_candidates(mem: Memory, radius: float, queries: int, touch: bool) -> Dict[str, float]:
    rng = np.random.default_rng(SEED + 1)
    hands = ["left", "right"]
    targets = [(_target(rng, hands[k % 2]), hands[k % 2]) for k in range(queries)]
    times, cpu, counts = [], [], []
    for k, (t, hand) in enumerate(targets):
        t0, c0 = time.perf_counter(), time.process_time()
        cs = mem.candidates(MODEL_HASH, hand, t, radius)
        if touch:
            for c in cs:
                c.target, c.orientation, c.start_arm, c.obstacles_start, c.obstacles_goal
        cpu.append(time.process_time() - c0)
        times.append(time.perf_counter() - t0)
        counts.append(len(cs))
    times.sort()
    return {
        "median_ms": statistics.median(times) * 1e3,
        "p95_ms": times[int(0.95 * (len(times) - 1))] * 1e3,
        "cpu_median_ms": statistics.median(cpu) * 1e3,
        "candidates_median": statistics.median(counts),
        "queries": queries,
    }


def time_add(mem: Memory, n: int) -> Dict[str, float]:
    rng = np.random.default_rng(SEED + 2)
    recs = [make_record(rng, 10**7 + i) for i in range(n)]
    times, ids = [], []
    for r in recs:
        t0 = time.perf_counter()
        ids.append(mem.add(r))
        times.append(time.perf_counter() - t0)
    mem.remove(ids)  # the file holds the n tasks again (the other cell sizes import it)
    times.sort()
    return {"median_ms": statistics.median(times) * 1e3, "p95_ms": times[int(0.95 * (len(times) - 1))] * 1e3, "adds": n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="1,000 and 10,000 tasks, fewer queries")
    ap.add_argument("--dir", help="folder for the memory files (default: a temporary one, removed after)")
    args = ap.parse_args()
    sizes = [1000, 10000] if args.quick else [1000, 100000]
    queries = 300 if args.quick else 1000
    props = {**base_properties(), "quick": args.quick, "seed": SEED, "sqlite": __import__("sqlite3").sqlite_version}
    work = Path(args.dir) if args.dir else Path(tempfile.mkdtemp(prefix="multiskill-bench-memory-"))
    work.mkdir(parents=True, exist_ok=True)
    rows: List[Dict[str, Any]] = []
    try:
        for n in sizes:
            for cell in (0.1, 0.05, 0.2) if n == sizes[-1] else (0.1,):
                path = work / f"tasks-{n}-{cell}.db"
                if path.exists():
                    path.unlink()
                print(f"filling {n} tasks, cell {cell} m ...", file=sys.stderr, flush=True)
                if cell == 0.1:
                    f = fill(path, n, cell)
                    first = path
                else:  # the same tasks, in a file of another cell size (the first one's kept)
                    t0 = time.perf_counter()
                    with Memory(path, cell_size=cell) as m2:
                        m2.import_(first)
                    f = {"import_us_per_record": (time.perf_counter() - t0) / n * 1e6}
                t0 = time.perf_counter()
                mem = Memory(path, target_index=False)
                open_ms = (time.perf_counter() - t0) * 1e3
                size = mem.stats()["file_bytes"]
                base = {"tasks": n, "cell_size": cell, "file_mb": size / 1e6, "open_ms": open_ms, **f}
                indexed = Memory(path, target_index=True)
                t0 = time.perf_counter()
                indexed.candidates(MODEL_HASH, "left", [0.4, 0.3, 1.0], 0.1)  # builds the index
                base["index_build_ms"] = (time.perf_counter() - t0) * 1e3
                for radius in (0.05, 0.1, 0.2):
                    for way, m in (("sql", mem), ("index", indexed)):
                        for touch in (False, True):
                            r = time_candidates(m, radius, queries, touch)
                            rows.append({"figure": "candidates+arrays" if touch else "candidates", "way": way, "radius": radius, **base, **r})
                            print(f"  {rows[-1]['figure']:<17} {way:<5} r {radius:4} m: median {r['median_ms']:.3f} ms, p95 {r['p95_ms']:.3f} ms, "
                                  f"CPU {r['cpu_median_ms']:.3f} ms, {r['candidates_median']:.0f} candidates", file=sys.stderr, flush=True)
                indexed.close()
                if cell == 0.1:
                    r = time_add(mem, 200)
                    rows.append({"figure": "add", **base, **r})
                    print(f"  add: median {r['median_ms']:.3f} ms, p95 {r['p95_ms']:.3f} ms", file=sys.stderr, flush=True)
                    r = time_switch(path, 0.1, 5000)
                    rows.append({"figure": "automatic", **base, **r})
                    print(f"  automatic: {r['sql_queries_before_index']} SQL queries, then the index (built in {r['index_build_ms']:.1f} ms)", file=sys.stderr, flush=True)
                mem.close()
                if cell != 0.1:
                    path.unlink()
            if first.exists():
                first.unlink()
    finally:
        if not args.dir:
            shutil.rmtree(work, ignore_errors=True)

    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "memory.jsonl", "a") as fh:
        for r in rows:
            fh.write(json.dumps({**r, "run": props}) + "\n")
    lines = [
        "| tasks | cell (m) | figure | way | radius (m) | median (ms) | p95 (ms) | CPU median (ms) | candidates (median) |",
        "|---:|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        if r["figure"] in ("add", "automatic"):
            continue
        lines.append(f"| {r['tasks']:,} | {r['cell_size']:g} | {r['figure']} | {r['way']} | {r['radius']:g} | {r['median_ms']:.3f} | {r['p95_ms']:.3f} | {r['cpu_median_ms']:.3f} | {r['candidates_median']:.0f} |")
    lines += ["", "| tasks | add(), one transaction (ms, median / p95) | add_many per record (µs) | file (MB) | open (ms) | index build (ms) | automatic: SQL queries before the index |",
              "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if r["figure"] == "add":
            auto = next(a for a in rows if a["figure"] == "automatic" and a["tasks"] == r["tasks"])
            lines.append(f"| {r['tasks']:,} | {r['median_ms']:.2f} / {r['p95_ms']:.2f} | {r['add_many_us_per_record']:.0f} | {r['file_mb']:.1f} | {r['open_ms']:.2f} "
                         f"| {r['index_build_ms']:.1f} | {auto['sql_queries_before_index']} |")

    def pick(figure: str, way: str) -> Dict[str, Any]:
        return next(r for r in rows if r["figure"] == figure and r.get("way") == way and r["tasks"] == sizes[-1] and r["cell_size"] == 0.1 and r["radius"] == 0.1)

    verdict = ""
    if sizes[-1] == 100000:
        q, qa, s, sa = pick("candidates", "index"), pick("candidates+arrays", "index"), pick("candidates", "sql"), pick("candidates+arrays", "sql")
        verdict = (f"\n\nTarget: candidates() <= {TARGET_MS:g} ms median with 100,000 tasks (default cell, radius 0.1 m): "
                   f"{q['median_ms']:.3f} ms wall with the target index ({'met' if q['median_ms'] <= TARGET_MS else 'NOT met'}; "
                   f"{q['cpu_median_ms']:.3f} ms CPU), {s['median_ms']:.3f} ms by SQL (baseline, the same run: "
                   f"{s['median_ms'] / q['median_ms']:.1f}x). With every candidate's scoring arrays read: "
                   f"{qa['median_ms']:.3f} ms (index), {sa['median_ms']:.3f} ms (SQL).")
    table = "\n".join(lines) + verdict + (
        f"\n\nNo peer (nothing else answers this query). Generated records (bench/memory.py's docstring), "
        f"{props['cpu']}, {props['cores']} cores, load {props['load_avg_1min_start']:.1f} at the start, SQLite {props['sqlite']}, "
        f"commit {(props['git_commit'] or '')[:7]}{' (dirty)' if props['git_dirty'] else ''}, {props['date']}."
    )
    (RESULTS / "memory.md").write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
