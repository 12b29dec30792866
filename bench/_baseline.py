"""Another build of multiskill beside this one, for bench/planner.py --baseline REV: the
commit REV checked out in a git worktree (bench/.baseline/, ignored by git), installed from
source into a venv of its own, and driven through bench/_plan_worker.py, as this build is.
Both answer the same requests, alternating, in the same run: like with like.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Dict, List, Optional

REPO = Path(__file__).resolve().parent.parent
BASE = REPO / "bench" / ".baseline"
WORKER = REPO / "bench" / "_plan_worker.py"
ROBOT_PACKAGES = ["example-robot-data"]


def _run(cmd: List[str], **kw) -> None:
    print("+ " + " ".join(map(str, cmd)), file=sys.stderr)
    subprocess.run(cmd, check=True, **kw)


def prepare(rev: str) -> Path:
    """The Python interpreter of a venv holding REV's build (made once, then reused)."""
    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=REPO, check=True, capture_output=True, text=True).stdout.strip()
    src, venv = BASE / f"{sha}-src", BASE / f"{sha}-venv"
    python = venv / "bin" / "python"
    if not src.exists():
        BASE.mkdir(parents=True, exist_ok=True)
        _run(["git", "worktree", "add", "--detach", str(src), sha], cwd=REPO)
    if not (venv / ".built").exists():
        _run([sys.executable, "-m", "venv", str(venv)])
        _run([str(python), "-m", "pip", "install", "--quiet", "--upgrade", "pip"])
        # With the robot models the scenarios load (Romeo's URDF comes from its PyPI package).
        _run([str(python), "-m", "pip", "install", "--quiet", str(src), *ROBOT_PACKAGES])
        (venv / ".built").write_text(sha)
    return python


class Worker:
    """One build's planning process."""

    def __init__(self, python: str, name: str):
        # Run from bench/ so that the repository's python/ folder is not on sys.path: each
        # interpreter imports the multiskill installed in its own environment.
        self.proc = subprocess.Popen([str(python), str(WORKER)], cwd=WORKER.parent, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.name = name
        self.info = json.loads(self.proc.stdout.readline())

    def plan(self, scene: Path, seed: int, time_limit: float, settings: Dict[str, object]) -> Dict[str, object]:
        self.proc.stdin.write(json.dumps({"scene": str(scene), "seed": seed, "time_limit": time_limit, "settings": settings}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the {self.name} worker ended")
        return json.loads(line)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def compare(rev: str, scenarios, examples: Path, seeds: int, time_limit: float, overrides: Dict[str, object]) -> List[Dict[str, object]]:
    """Each scenario, seed by seed, by this build and REV's, alternating which goes first."""
    old = Worker(prepare(rev), rev)
    new = Worker(sys.executable, "this build")
    rows = []
    try:
        for sc in scenarios:
            settings = {**sc.settings, **overrides}
            path = examples / f"{sc.name}.toml"
            runs = {"old": [], "new": []}
            for seed in range(seeds):
                order = [("old", old), ("new", new)] if seed % 2 == 0 else [("new", new), ("old", old)]
                for key, w in order:
                    runs[key].append(w.plan(path, seed, time_limit, settings))
            row = {"kind": "baseline", "scenario": sc.name, "baseline": rev, "seeds": seeds, "settings": settings,
                   "baseline_build": old.info, "this_build": new.info}
            for key in ("old", "new"):
                rs = runs[key]
                row[f"{key}_solved"] = sum(r["status"] == "solved" for r in rs)
                row[f"{key}_time_median_s"] = statistics.median(r["time_s"] for r in rs)
                row[f"{key}_expansions_median"] = statistics.median(r["expansions"] for r in rs)
            row["time_ratio"] = row["new_time_median_s"] / row["old_time_median_s"] if row["old_time_median_s"] else None
            rows.append(row)
            print(f"{sc.name}: {rev} {row['old_solved']}/{seeds} {row['old_time_median_s'] * 1e3:.1f} ms, this build {row['new_solved']}/{seeds} "
                  f"{row['new_time_median_s'] * 1e3:.1f} ms ({row['time_ratio']:.2f}x)", file=sys.stderr)
    finally:
        old.close()
        new.close()
    return rows


def table(rows: List[Dict[str, object]]) -> str:
    if not rows:
        return ""
    rev = rows[0]["baseline"]
    lines = [
        f"| scenario | solved, {rev} | solved, this build | median time, {rev} | median time, this build | ratio | median expansions, {rev} / this build |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['old_solved']}/{r['seeds']} | {r['new_solved']}/{r['seeds']} | {r['old_time_median_s'] * 1e3:.1f} ms "
            f"| {r['new_time_median_s'] * 1e3:.1f} ms | {r['time_ratio']:.2f}x | {r['old_expansions_median']:.0f} / {r['new_expansions_median']:.0f} |"
        )
    return "\n".join(lines)
