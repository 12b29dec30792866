"""Task records made up for the memory's tests (also run by their writer subprocesses).

``make_record(i)`` is a pure function of ``i`` (and the keyword arguments), so that a process
that only printed ``i`` lets the test rebuild the record it committed.
"""

from __future__ import annotations

import math
import struct
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

NQ = 41  # the built-in human's configuration length (7 + 34 joints)
ARM = list(range(27, 34))


def _awkward_floats(rng: np.random.Generator, n: int) -> List[float]:
    """Floats whose decimal form is long or special: random bit patterns over the whole
    exponent range, subnormals, -0.0, values like 0.1 + 0.2."""
    out = []
    for _ in range(n):
        kind = rng.integers(6)
        if kind == 0:  # any finite float64
            while True:
                f = struct.unpack("<d", rng.bytes(8))[0]
                if math.isfinite(f):
                    break
        elif kind == 1:
            f = float(rng.choice([-0.0, 5e-324, -2.2250738585072014e-308, 0.1 + 0.2, 1 / 3, 1e16 + 1.0]))
        else:
            f = float(rng.standard_normal())
        out.append(f)
    return out


def _unit_quat(rng: np.random.Generator) -> List[float]:
    q = rng.standard_normal(4)
    return [float(v) for v in q / np.linalg.norm(q)]


def _box(rng: np.random.Generator) -> List[float]:
    return [float(v) for v in rng.uniform(-1, 1, 3)] + [float(v) for v in rng.uniform(0, 0.3, 3)] + _unit_quat(rng)


def make_record(
    i: int,
    *,
    model: str = "human",
    model_hash: str = "0123456789abcdef",
    hand: Optional[str] = None,
    scene: Optional[str] = "table_reach",
    target: Optional[Sequence[float]] = None,
    awkward: bool = False,
    salt: int = 0,
) -> Dict[str, Any]:
    """A valid record; ``awkward`` fills the free float fields with hard-to-print values."""
    rng = np.random.default_rng([i, salt])
    floats = (lambda n: _awkward_floats(rng, n)) if awkward else (lambda n: [float(v) for v in rng.standard_normal(n)])
    if target is None:
        target = [float(v) for v in rng.uniform([-0.2, -0.8, 0.2], [0.9, 0.8, 1.8])]
    hand = hand or ("right" if i % 2 else "left")

    def q() -> List[float]:
        v = floats(NQ)
        v[3:7] = _unit_quat(rng)
        return v

    n_params = 8
    return {
        "format": "multiskill-task",
        "version": 1,
        "model": {"name": model, "hash": model_hash},
        "hand": hand,
        "skill": f"reach_{hand}",
        "scene": scene,
        "seed": int(i),
        "target": list(map(float, target)),
        "orientation": None if i % 3 == 0 else _unit_quat(rng),
        "start_q": q(),
        "goal_q": q(),
        "arm": list(ARM),
        "start_param": floats(n_params),
        "goal_param": floats(n_params),
        "obstacles_start": [_box(rng) for _ in range(int(rng.integers(0, 4)))],
        "obstacles_goal": [_box(rng) for _ in range(int(rng.integers(0, 4)))],
        "radius": 0.3,
        "path": [floats(3) for _ in range(int(rng.integers(2, 12)))],
        "attractors": [floats(n_params) for _ in range(int(rng.integers(0, 5)))],
        "stats": {
            "rrt_nodes": int(rng.integers(0, 5000)),
            "collision_checks": int(rng.integers(0, 100000)),
            "reach_checks": int(rng.integers(0, 1000)),
            "time_s": float(rng.uniform(0, 3)),
        },
        "mobility": {"skills": ["balance", f"reach_{hand}"], "stance": floats(3), "steps": [{"skill": "balance", "param": floats(6)}]},
    }


def float_bits(x: Any) -> Any:
    """The record with every float replaced by its 8 bytes: equal bits, equal results."""
    if isinstance(x, float):
        return struct.pack("<d", x)
    if isinstance(x, dict):
        return {k: float_bits(v) for k, v in x.items()}
    if isinstance(x, list):
        return [float_bits(v) for v in x]
    return x


if __name__ == "__main__":
    # A writer: `python _memory_records.py PATH FIRST COUNT [SALT [GO]]` adds records FIRST..
    # one transaction each and prints "i id" after each commit. With GO (a file name), it
    # prints "ready" and waits for that file before it opens the memory, so that several
    # writers start at once.
    import os
    import sys
    import time

    from multiskill.memory import Memory

    if sys.argv[1] == "--open-rounds":
        # `python _memory_records.py --open-rounds FOLDER ROUNDS SALT`: for each round r, waits
        # for FOLDER/go-r, then opens the new memory FOLDER/r.db (all openers at once), adds one
        # record and prints "r ok", or "r failed: why" and carries on.
        folder, rounds, salt = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
        print("ready", flush=True)
        for r in range(rounds):
            while not os.path.exists(os.path.join(folder, f"go-{r}")):
                time.sleep(0.0005)
            try:
                with Memory(os.path.join(folder, f"{r}.db")) as mem:
                    mem.add(make_record(r, salt=salt))
                print(f"{r} ok", flush=True)
            except Exception as e:  # reported to the test, which names it
                print(f"{r} failed: {e}", flush=True)
        sys.exit(0)

    path, first, count = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    salt = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    if len(sys.argv) > 5:
        print("ready", flush=True)
        while not os.path.exists(sys.argv[5]):
            time.sleep(0.001)
    with Memory(path) as mem:
        print(f"start {time.time()!r}", flush=True)
        for i in range(first, first + count):
            task_id = mem.add(make_record(i, salt=salt))
            print(f"{i} {task_id}", flush=True)
        print(f"end {time.time()!r}", flush=True)
