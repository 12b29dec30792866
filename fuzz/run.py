"""Fuzzing multiskill's loaders and planner entry points (issue #19; docs/fuzzing.md).

Each target takes an input made by mutating a shipped file (examples/, multiskill/models/,
a plan file planned at start) or, for the planner, random settings and tasks, and checks the
contract every input must keep:

- no crash (the process would die: the run fails) and no hang (a watchdog dumps the stacks
  and exits after ``WATCHDOG_S``); a plan returns within 2× its time limit (+ 50 ms grace
  and 100 ms for the call around it);
- no exception outside :mod:`multiskill.errors` (a Rust panic would be a PanicException);
- a loader's error names the file (``str(e)`` starts with its path, ``e.path`` is it) and a
  field or line after it; a planner's error names the argument or setting.

Two engines drive the same mutations. ``--engine hypothesis`` (the default, CI's): Hypothesis
chooses, with a fixed seed and no example database, so a run is reproducible and a failure
is shrunk to a small input. ``--engine random``: ``random.Random(seed)`` chooses, without
Hypothesis's bookkeeping, several times faster, for the long runs.

    python fuzz/run.py --ci                              # CI's short run (fixed seed)
    python fuzz/run.py --engine random --seconds 240     # a long run: 4 minutes per target
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import math
import random
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

import multiskill as ms
from multiskill import errors

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
MODELS = Path(ms.__file__).parent / "models"

#: A run that takes longer than this on one input is a hang: the stacks are printed and the
#: process exits (faulthandler), failing the run.
WATCHDOG_S = 60.0
#: A plan's allowance over its time limit: the certification's grace (50 ms) and the call's
#: own work around the search (model context, result conversion).
PLAN_SLACK_S = 0.15

# --- choices: one interface over Hypothesis and random.Random ---------------------------------


class Chooser:
    """Where a mutation's choices come from."""

    def below(self, n: int) -> int:  # an integer in [0, n)
        raise NotImplementedError

    def pick(self, items):
        return items[self.below(len(items))]

    def unit(self) -> float:  # a float in [0, 1)
        return self.below(1 << 30) / float(1 << 30)


class RandomChooser(Chooser):
    def __init__(self, rng: random.Random):
        self.rng = rng

    def below(self, n: int) -> int:
        return self.rng.randrange(n)


class HypothesisChooser(Chooser):
    def __init__(self, data):
        from hypothesis import strategies as st

        self.data, self.st = data, st

    def below(self, n: int) -> int:
        return self.data.draw(self.st.integers(0, n - 1))


# --- text mutations -------------------------------------------------------------------------

#: Values that have broken parsers and loops: the edges of f64 and of the input ranges, wrong
#: types, and text that is no number.
EDGE_VALUES = [
    "0", "-0.0", "-1", "1", "2", "1e-300", "1e-12", "1e300", "1e308", "-1e308", "1.7976931348623157e308",
    "5e-324", "nan", "inf", "-inf", "1e3", "1001", "-1e6", "1e7", "9223372036854775807", "18446744073709551616",
    "0.5", "360", "-720", "true", "false", '""', '"x"', "[]", "[1, 2]", "[1e308, 1e308, 1e308]", "{}", "NaN",
]
#: Bytes that are not UTF-8, and characters that are unusual in these files.
ODD_TEXT = ["\xff", "\ud800", "\u0000", "\t", "\r\n", "[", "]", "=", '"', "#", "<", ">", "/>", "&", "{", "}", "é", "\n\n"]

NUMBER = re.compile(r"-?\d+(\.\d*)?([eE][-+]?\d+)?")
QUOTED = re.compile(r'"[^"\n]*"')
KEY = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=", re.M)


def mutate(text: str, c: Chooser, keys: List[str]) -> str:
    """``text`` with 1 to 4 mutations: a number, a quoted value or a key replaced, a line
    deleted, duplicated or swapped, odd text inserted, the text cut short."""
    for _ in range(1 + c.below(4)):
        op = c.below(9)
        if op <= 2:  # a number → an edge value (the commonest: ranges are what breaks)
            spans = [m.span() for m in NUMBER.finditer(text)]
            if spans:
                a, b = c.pick(spans)
                text = text[:a] + c.pick(EDGE_VALUES) + text[b:]
        elif op == 3:  # a quoted value → an edge value or another quoted value of the file
            spans = [m.span() for m in QUOTED.finditer(text)]
            if spans:
                a, b = c.pick(spans)
                other = c.pick([text[x:y] for x, y in spans] + ['"' + v.strip('"') + '"' for v in EDGE_VALUES])
                text = text[:a] + other + text[b:]
        elif op == 4 and keys:  # a key → another key the corpus uses
            spans = [m.span(1) for m in KEY.finditer(text)]
            if spans:
                a, b = c.pick(spans)
                text = text[:a] + c.pick(keys) + text[b:]
        else:
            lines = text.split("\n")
            i = c.below(len(lines))
            if op == 5:
                del lines[i]
            elif op == 6:
                lines.insert(i, lines[c.below(len(lines))])
            elif op == 7:
                j = c.below(len(lines))
                lines[i], lines[j] = lines[j], lines[i]
            else:  # odd text at a random place, or the file cut short
                if c.below(4) == 0:
                    return "\n".join(lines)[: c.below(len(text) + 1)]
                at = c.below(len(lines[i]) + 1)
                lines[i] = lines[i][:at] + c.pick(ODD_TEXT + EDGE_VALUES) + lines[i][at:]
            text = "\n".join(lines)
    return text


def write_text(path: Path, text: str) -> None:
    """Writes ``text`` as UTF-8; a lone surrogate becomes the byte 0xFF (a non-UTF-8 file)."""
    path.write_bytes(text.encode("utf-8", "surrogatepass").replace("\ud800".encode("utf-8", "surrogatepass"), b"\xff"))


# --- the contract ---------------------------------------------------------------------------


class Finding(Exception):
    """An input that broke the contract."""


def check_file_error(e: BaseException, path: Path, *others: Path) -> None:
    """A loader's exception: a MultiskillError naming ``path`` (or one of ``others``, the
    files loaded with it: a URDF's joint that its limb map names is the limb map's field),
    then a field or a line."""
    if not isinstance(e, errors.MultiskillError):
        raise Finding(f"{type(e).__module__}.{type(e).__name__} outside multiskill.errors: {e}") from e
    s = str(e)
    if isinstance(e, errors.ModelError):
        # A URDF and its limb map that disagree: named by the model and the joint or limb.
        if not s.startswith("model "):
            raise Finding(f"ModelError not naming the model: {s}")
        return
    if isinstance(e, errors.InvalidArgumentError):
        raise Finding(f"a bad file raised InvalidArgumentError, not a file error: {s}")
    named = next((p for p in (path, *others) if s.startswith(f"{p}: ") and getattr(e, "path", None) == str(p)), None)
    if named is None:
        raise Finding(f"{type(e).__name__} not naming the file {path}: {s}")
    rest = s[len(f"{named}: "):]
    if isinstance(e, errors.ParseError) and not (getattr(e, "field", None) and rest.split(": ", 1)[0]):
        raise Finding(f"ParseError without a field or line: {s}")


class Stats:
    def __init__(self, name: str):
        self.name, self.inputs, self.accepted, self.errors, self.slowest = name, 0, 0, {}, 0.0
        self.findings: List[str] = []

    def count(self, outcome: Optional[BaseException], took: float) -> None:
        self.inputs += 1
        self.slowest = max(self.slowest, took)
        if outcome is None:
            self.accepted += 1
        else:
            k = type(outcome).__name__
            self.errors[k] = self.errors.get(k, 0) + 1

    def line(self) -> str:
        errs = ", ".join(f"{k} {v}" for k, v in sorted(self.errors.items()))
        return f"{self.name:<8} {self.inputs:>9} inputs, {self.accepted:>8} accepted; errors: {errs or '-'}; slowest {self.slowest * 1e3:.1f} ms; findings {len(self.findings)}"


# --- targets --------------------------------------------------------------------------------


class Target:
    name = ""

    def __init__(self, work: Path):
        self.work = work
        self.stats = Stats(self.name)

    def one(self, c: Chooser) -> None:
        raise NotImplementedError


def corpus_keys(texts: List[str]) -> List[str]:
    return sorted({k for t in texts for k in KEY.findall(t)})


class FileTarget(Target):
    """Mutates one of ``seeds`` and loads it from a file with ``load(path)``."""

    suffix = ".toml"

    def __init__(self, work: Path, seeds: List[Path]):
        super().__init__(work)
        self.seeds = [p.read_text() for p in seeds]
        self.keys = corpus_keys(self.seeds)
        self.path = work / f"fuzzed{self.suffix}"

    #: Files loaded with the fuzzed one (their names may be the ones an error gives).
    others: tuple = ()

    def load(self, path: Path) -> None:
        raise NotImplementedError

    def one(self, c: Chooser) -> None:
        text = mutate(c.pick(self.seeds), c, self.keys)
        write_text(self.path, text)
        t = time.perf_counter()
        try:
            self.load(self.path)
            outcome = None
        except Exception as e:  # the contract is checked on every exception
            outcome = e
        took = time.perf_counter() - t
        self.stats.count(outcome, took)
        if outcome is not None:
            check_file_error(outcome, self.path, *self.others)


class SceneTarget(FileTarget):
    """Scene files (reaching and relocation tasks), with the model they name resolved as
    ``Scene.load`` does; a scene's relative file references resolve against examples/."""

    name = "scene"

    def __init__(self, work: Path):
        super().__init__(work, sorted(EXAMPLES.glob("*.toml")))
        # The files the scenes name (meshes, segments files) beside the fuzzed one.
        for f in EXAMPLES.iterdir():
            if f.suffix != ".toml" and not (work / f.name).exists():
                (work / f.name).symlink_to(f)

    def load(self, path: Path) -> None:
        s = ms.Scene.load(path)
        _ = s.obstacles, s.task, s.relocation


class UrdfTarget(FileTarget):
    name = "urdf"
    suffix = ".urdf"

    def __init__(self, work: Path):
        super().__init__(work, [MODELS / "hoap3.urdf", MODELS / "human.urdf"])
        self.keys = []  # attributes are mutated through their quoted values

    def one(self, c: Chooser) -> None:
        self.limbs = MODELS / ("hoap3.limbs.toml" if c.below(2) == 0 else "human.limbs.toml")
        self.others = (self.limbs,)
        super().one(c)

    def load(self, path: Path) -> None:
        ms.Humanoid.from_urdf(path, limbs=self.limbs)


class LimbsTarget(FileTarget):
    name = "limbs"

    def __init__(self, work: Path):
        super().__init__(work, [MODELS / "hoap3.limbs.toml", MODELS / "human.limbs.toml"])
        self.path = work / "fuzzed.limbs.toml"

    def one(self, c: Chooser) -> None:
        i = c.below(len(self.seeds))
        text = mutate(self.seeds[i], c, self.keys)
        write_text(self.path, text)
        urdf = MODELS / ("hoap3.urdf" if i == 0 else "human.urdf")
        t = time.perf_counter()
        try:
            ms.Humanoid.from_urdf(urdf, limbs=self.path)
            outcome = None
        except Exception as e:
            outcome = e
        self.stats.count(outcome, time.perf_counter() - t)
        if outcome is not None:
            check_file_error(outcome, self.path, urdf)


class PlanFileTarget(FileTarget):
    """Plan files: loaded, then everything a loaded plan reads lazily (model, trajectory)."""

    name = "plan"
    suffix = ".json"

    def __init__(self, work: Path):
        h = ms.Humanoid.builtin("human")
        seeds = []
        for scene in ("table_reach.toml", "human_obstacles.toml", "fig17_cup.toml"):  # fig17: a relocation
            p = ms.plan(h, ms.Scene.load(EXAMPLES / scene), seed=0, time_limit=20)
            f = work / f"seed-{scene}.json"
            # A coarse trajectory keeps each mutated file small (the loader's work is the same).
            f.write_text(json.dumps(p.to_dict(fps=5), indent=1))
            seeds.append(f)
        super().__init__(work, seeds)
        self.keys = []

    def load(self, path: Path) -> None:
        p = ms.Plan.load(path)
        _ = p.skills, p.stats, p.settings, p.task, p.duration, p.rrt_edges, p.guided_by, p.relocation, repr(p)
        if p.solved:
            p.trajectory(fps=5)


class PlannerTarget(Target):
    """``ms.plan`` with random settings (in range mostly, out of range sometimes), tasks and
    time limits on the shipped human scenes."""

    name = "planner"
    SCENES = ["table_reach.toml", "human_obstacles.toml", "low_target.toml", "book_shelf.toml", "palm_down_reach.toml"]

    def __init__(self, work: Path):
        super().__init__(work)
        self.h = ms.Humanoid.builtin("human")
        self.scenes = [ms.Scene.load(EXAMPLES / s) for s in self.SCENES]
        self.schema = [d for d in ms.planning.settings_schema() if d["name"] not in ("seed", "time_limit")]

    def value(self, kind: str, default: Any, c: Chooser) -> Any:
        if c.below(8) == 0:  # out of range or of the wrong type
            return c.pick([-1, -1e-9, 0, float("nan"), float("inf"), 1e308, 2**70, "1", None, True, [1], 1.5])
        if kind in ("count", "positive_count"):
            return c.pick([1, 2, 3, default, max(1, default // 2), default * 2, 10**6])
        if kind == "flag":
            return c.pick([True, False])
        if kind == "probability":
            return c.pick([0.0, 1.0, c.unit()])
        if kind == "optional_phase":
            return c.pick([None, 0.0, c.unit()])
        return c.pick([default, default * 0.1, default * 3, 1e-6, 1e3, 0.0 if kind == "real" else 1e-3])

    def one(self, c: Chooser) -> None:
        scene = c.pick(self.scenes)
        settings = {}
        for d in self.schema:
            if c.below(4) == 0:
                settings[d["name"]] = self.value(d["kind"], d["default"], c)
        base = scene.task.target
        task: Dict[str, Any] = {"target": [float(base[i] + (c.unit() - 0.5) * c.pick([0.0, 0.2, 1.0, 4.0])) for i in range(3)]}
        if c.below(3) == 0:
            task["hand"] = c.pick(["left", "right", "either"])
        if c.below(4) == 0:
            task["tolerance"] = c.pick([1e-4, 0.005, 0.05, 0.0, -1.0, float("nan")])
        if c.below(6) == 0:
            task["orientation_rpy_deg"] = [c.pick([0.0, -90.0, 90.0, 180.0, 1e9]) for _ in range(3)]
        limit = c.pick([0.0, 0.01, 0.05, 0.1, 0.2])
        seed = c.below(2**32)
        t = time.perf_counter()
        try:
            p = ms.plan(self.h, scene, task=task, seed=seed, time_limit=limit, settings=settings)
            outcome = None
        except Exception as e:
            outcome = e
        took = time.perf_counter() - t
        self.stats.count(outcome, took)
        if outcome is not None:
            if not isinstance(outcome, errors.InvalidArgumentError):
                raise Finding(f"{type(outcome).__name__} from ms.plan: {outcome}") from outcome
            named = [d["name"] for d in self.schema] + ["task.", "tolerance", "orientation", "hand", "target"]
            if not any(str(outcome).startswith(n) for n in named):
                raise Finding(f"an error naming no argument: {outcome}")
            return
        if took > 2 * limit + PLAN_SLACK_S:
            raise Finding(f"took {took:.3f} s for a time limit of {limit} s (status {p.status}, settings {settings}, task {task})")
        if p.status not in ms._native.STATUS_CODES:
            raise Finding(f"unknown status {p.status!r}")
        if p.solved:
            p.trajectory(fps=10)


TARGETS = {"scene": SceneTarget, "urdf": UrdfTarget, "limbs": LimbsTarget, "plan": PlanFileTarget, "planner": PlannerTarget}


# --- engines ----------------------------------------------------------------------------------


def with_watchdog(fn: Callable[[], None]) -> None:
    faulthandler.dump_traceback_later(WATCHDOG_S, exit=True)
    try:
        fn()
    finally:
        faulthandler.cancel_dump_traceback_later()


def run_random(target: Target, seed: int, examples: Optional[int], seconds: Optional[float], keep_going: bool) -> None:
    rng = random.Random(f"{target.name}:{seed}")
    c = RandomChooser(rng)
    end = None if seconds is None else time.perf_counter() + seconds
    while (examples is None or target.stats.inputs < examples) and (end is None or time.perf_counter() < end):
        try:
            with_watchdog(lambda: target.one(c))
        except Finding as f:
            target.stats.findings.append(str(f))
            print(f"FINDING [{target.name}] {f}", flush=True)
            if not keep_going:
                return


def run_hypothesis(target: Target, seed: int, examples: int) -> None:
    from hypothesis import HealthCheck, Phase, given, settings, strategies as st
    from hypothesis import seed as fixed_seed

    @fixed_seed(seed)
    @settings(
        max_examples=examples, deadline=None, database=None, derandomize=False,
        phases=[Phase.generate, Phase.shrink], suppress_health_check=list(HealthCheck),
    )
    @given(st.data())
    def prop(data):
        with_watchdog(lambda: target.one(HypothesisChooser(data)))

    try:
        prop()
    except Finding as f:  # Hypothesis re-raises the shrunk input's failure
        target.stats.findings.append(str(f))
        print(f"FINDING [{target.name}] {f}", flush=True)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--targets", default=",".join(TARGETS), help="comma-separated: " + ", ".join(TARGETS))
    ap.add_argument("--engine", choices=["hypothesis", "random"], default="hypothesis")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--examples", type=int, default=None, help="inputs per target")
    ap.add_argument("--seconds", type=float, default=None, help="per target (random engine)")
    ap.add_argument("--keep-going", action="store_true", help="random engine: count every finding instead of stopping at the first")
    ap.add_argument("--ci", action="store_true", help="CI's short run: the hypothesis engine, seed 0, a fixed count per target")
    ap.add_argument("--json", type=Path, default=None, help="write the figures here")
    a = ap.parse_args(argv)
    # CI's counts: about a minute in all on a loaded two-core machine.
    ci_counts = {"scene": 8000, "urdf": 5000, "limbs": 5000, "plan": 2500, "planner": 300}
    if a.ci:
        a.engine, a.seed = "hypothesis", 0
    names = [n.strip() for n in a.targets.split(",") if n.strip()]
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        ap.error(f"unknown targets: {', '.join(unknown)}")
    results = []
    started = time.perf_counter()
    # Rewriting one file per input: on a RAM disk where there is one (/tmp took 3 ms a write).
    shm = Path("/dev/shm")
    with tempfile.TemporaryDirectory(prefix="multiskill-fuzz-", dir=shm if shm.is_dir() else None) as tmp:
        for n in names:
            target = TARGETS[n](Path(tmp))
            t = time.perf_counter()
            count = ci_counts[n] if a.ci and a.examples is None else a.examples
            if a.engine == "hypothesis":
                run_hypothesis(target, a.seed, count or 1000)
            else:
                run_random(target, a.seed, count, a.seconds if (count is not None or a.seconds is not None) else 60.0, a.keep_going)
            s = target.stats
            took = time.perf_counter() - t
            print(f"{s.line()}; {took:.0f} s, {s.inputs / max(took, 1e-9):.0f} inputs/s", flush=True)
            results.append({"target": n, "inputs": s.inputs, "accepted": s.accepted, "errors": s.errors, "slowest_s": s.slowest, "seconds": took, "findings": s.findings})
    total_findings = sum(len(r["findings"]) for r in results)
    print(f"fuzz: {sum(r['inputs'] for r in results)} inputs, {total_findings} findings, {time.perf_counter() - started:.0f} s (engine {a.engine}, seed {a.seed})")
    failed = sum(1 for r in results if r["findings"])
    print(f"fuzz: {len(results) - failed} passed, {failed} failed")  # targets; the closing line CI reads
    if a.json:
        a.json.write_text(json.dumps({"engine": a.engine, "seed": a.seed, "targets": results}, indent=1))
    return 1 if total_findings else 0


if __name__ == "__main__":
    sys.exit(main())
