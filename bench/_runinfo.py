"""What every benchmark records about its run: machine, load, commit, date (bench/README.md).

The benchmark scripts import this module from their own folder (`python bench/<name>.py`).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Dict, Optional

REPO = Path(__file__).resolve().parent.parent


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run(*cmd: str, cwd: Path = REPO) -> Optional[str]:
    """A command's standard output, stripped; None when it cannot run or fails."""
    try:
        return subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def git(*args: str) -> Optional[str]:
    return run("git", *args)


def version(pkg: str) -> Optional[str]:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def base_properties() -> Dict[str, object]:
    """The properties every benchmark line carries; each script adds its own."""
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "git_commit": git("rev-parse", "HEAD"),
        "git_dirty": bool(dirty) if dirty is not None else None,
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_avg_1min_start": os.getloadavg()[0],
        "platform": platform.platform(),
        "python": platform.python_version(),
    }
