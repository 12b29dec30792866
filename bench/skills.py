"""Skills benchmark: µs per instantiate and instantiate + validate, each skill, `human` and
`hoap3` (medians over the skill's own sampled parameters, fixed seed).

    python bench/skills.py            # from the repository root

Runs the Rust bench (`cargo bench -p multiskill --bench skills`), prints a table and writes
bench/results/skills.jsonl (with machine details) and bench/results/skills.md.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

from _runinfo import cpu_model, git

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results"


def machine() -> dict:
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "commit": git("rev-parse", "--short", "HEAD"),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def run(model: str) -> list[dict]:
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "multiskill", "--bench", "skills", "--", model],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def main() -> int:
    RESULTS.mkdir(parents=True, exist_ok=True)
    info = machine()
    rows = run("human") + run("hoap3")
    header = "| model | skill | from | instantiate (µs) | instantiate + validate (µs) | samples checked | produced | valid |"
    lines = [header, "|---|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['skill']} | {r['start_mode']} | {r['instantiate_us']:.1f} | {r['instantiate_validate_us']:.1f} "
            f"| {r['samples_checked']:.0f} | {r['produced_fraction']:.0%} | {r['valid_fraction']:.0%} |"
        )
    table = "\n".join(lines)
    print(table)
    print(f"\n{info['cpu']}, {info['cores']} cores, commit {info['commit']}, {info['date']}")
    with open(RESULTS / "skills.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps({**r, "machine": info}) + "\n")
    (RESULTS / "skills.md").write_text(
        table + f"\n\nMedians; Rust, release build. {info['cpu']}, {info['cores']} cores, commit {info['commit']}, {info['date']}.\n"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
