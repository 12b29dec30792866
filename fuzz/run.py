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
import traceback
import warnings
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

import numpy as np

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
#: --traceback: print a finding's traceback (where the loader raised it).
VERBOSE = False
#: --progress: seconds between a long run's progress lines (0: none).
PROGRESS_S = 0.0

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


# --- demonstrations: segments files and recordings ---------------------------------------------

#: Values a JSON field may be replaced by: wrong types, the edges of f64 (NaN and the
#: infinities are written as Python's json writes them), huge and negative counts.
JSON_EDGES: List[Any] = [
    None, True, False, 0, -1, 1, 2**31, 2**64, -(2**63) - 1, 1e-300, 1e300, 1e308, -1e308, 5e-324,
    float("nan"), float("inf"), float("-inf"), "", "x", "stationary", "multiskill.segments", [], [0], [1e308, 0, 0],
    [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0], [float("nan")] * 4, {}, {"point": [0, 0, 0]},
]


#: At most this many paths into a document are mutation sites: a grown document (20,000
#: copies of a value nested 200 deep) has millions, and listing them all took the harness
#: itself past the watchdog.
MAX_JSON_PATHS = 5000


def _json_paths(x: Any, at: tuple = (), out: Optional[List[tuple]] = None) -> List[tuple]:
    """Paths into a JSON value (keys and indices), the root included, depth first, the
    first ``MAX_JSON_PATHS`` of them."""
    out = [] if out is None else out
    if len(out) >= MAX_JSON_PATHS:
        return out
    out.append(at)
    if isinstance(x, dict):
        for k, v in x.items():
            _json_paths(v, at + (k,), out)
    elif isinstance(x, list):
        for i, v in enumerate(x):
            _json_paths(v, at + (i,), out)
    return out


def mutate_json(doc: Any, c: Chooser) -> Any:
    """``doc`` (a copy) with 1 to 4 structural mutations: a value replaced by an edge value or
    by another value of the document, a key or an element removed, an element duplicated (a
    list grown to a huge length now and then), a value nested very deep."""
    doc = json.loads(json.dumps(doc))
    grown = False  # one list grown huge at most: twice would be the harness's own 10 GB file
    for _ in range(1 + c.below(4)):
        paths = _json_paths(doc)
        at = c.pick(paths)
        parent, key = (None, None) if not at else (_json_at(doc, at[:-1]), at[-1])
        op = c.below(8)
        if op <= 2 or parent is None:
            value = c.pick(JSON_EDGES) if op <= 1 or parent is None else _json_at(doc, c.pick(paths))
            value = json.loads(json.dumps(value))
            if parent is None:
                doc = value
            else:
                parent[key] = value
        elif op == 3:  # a field or element removed
            del parent[key]
        elif op == 4 and isinstance(parent, list):  # an element duplicated, or many times
            times = 1 if grown else c.pick([1, 1, 1, 1, 1, 2, 100, 1000, 20000])
            grown = grown or times > 2
            parent[key:key] = [json.loads(json.dumps(parent[key]))] * times
            if times > 2:
                # The copies are one object: a later mutation inside one is inside all (a copy
                # of the grown list put there made 20,000 x 20,000 elements, and the harness
                # itself ran past the watchdog writing them). The growth is the last change.
                break
        elif op == 5:  # nested deeper than any reader's recursion allows
            parent[key] = json.loads(deep_json(200))  # past serde_json's 128 levels, within Python's if c.below(2) else [parent[key]]
        elif op == 6 and isinstance(parent, dict):  # a key renamed
            parent[c.pick(["", "Type", "t0 ", "type", "segments", "format", key + "x"])] = parent.pop(key)
        else:  # a number nudged off its value (a time reversed, a quaternion off unit)
            v = parent[key]
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                parent[key] = c.pick([-v, v * 1.01, v + 1.0, v * 1e6])
    return doc


def _json_at(doc: Any, at: tuple) -> Any:
    for k in at:
        doc = doc[k]
    return doc


def deep_json(depth: int) -> str:
    return "[" * depth + "]" * depth


class SegmentsTarget(Target):
    """Segments files (``multiskill.segments``, the relocation planner's demonstration): a
    mutated ``examples/fig17_cup.segments.json`` or a segmentation of synthetic demonstrations,
    read by every reader of the format: ``Segmentation.load`` (Python), ``Memory.add_demonstration``
    (the native ``_check_segments``) and ``ms.plan(..., demonstration=path)`` of the fig17
    relocation, or the same scene naming the file in its constraint."""

    name = "segments"

    def __init__(self, work: Path):
        super().__init__(work)
        import multiskill.imitation as im

        docs = [json.loads((EXAMPLES / "fig17_cup.segments.json").read_text())]
        for seed in (1, 4):  # between them every segment type, axes and planes among them
            docs.append(im.segment(im.synthetic(seed, segments=(5, 6)).demonstration).to_json())
        self.seeds = [json.dumps(d, indent=1) for d in docs]
        self.docs = docs
        self.path = work / "fuzzed.segments.json"
        self.h = ms.Humanoid.builtin("human")
        self.scene = ms.Scene.load(EXAMPLES / "fig17_cup.toml")
        scene_text = (EXAMPLES / "fig17_cup.toml").read_text()
        named = re.sub(r'demonstration\s*=\s*"[^"]*"', 'demonstration = "fuzzed.segments.json"', scene_text)
        if named == scene_text:
            raise RuntimeError("fig17_cup.toml names no demonstration file: the segments target needs one")
        (work / "fuzzed-relocation.toml").write_text(named)
        self.named_scene = ms.Scene.load(work / "fuzzed-relocation.toml")
        self.memory = ms.Memory(work / "fuzz-memory.sqlite")

    def text(self, c: Chooser) -> str:
        i = c.below(len(self.docs))
        op = c.below(8)
        if op < 5:  # structure-aware: a field's value, a field, an element
            doc = mutate_json(self.docs[i], c)
            text = json.dumps(doc)  # without indent= (Python's own encoder, 50 times slower on a grown list)
            return mutate(text, c, []) if c.below(4) == 0 else text
        if op < 7:  # text-level: numbers, lines, odd bytes, truncation
            return mutate(self.seeds[i], c, [])
        return c.pick([deep_json(100000), "", "{", "null", "[]", '{"format": "multiskill.segments", "version": 1}', "\ufeff" + self.seeds[i]])

    def one(self, c: Chooser) -> None:
        write_text(self.path, self.text(c))
        outcome: Optional[BaseException] = None
        t = time.perf_counter()
        for load in (self.load_python, self.load_memory):
            try:
                load()
            except Exception as e:
                check_file_error(e, self.path)
                outcome = outcome or e
        limit = c.pick([0.0, 0.02, 0.05, 0.1])
        scene, demo = (self.scene, self.path) if c.below(2) == 0 else (self.named_scene, None)
        # Reading the file is not planning: ms.plan reads and checks it, then the core parses
        # it again (a 12 MB file of 20,000 segments takes 0.15 s of that before the search).
        r = time.perf_counter()
        try:
            ms.memory.checked_segments(self.path)
        except errors.MultiskillError:
            pass  # the plan raises it too (checked below)
        read_s = 2 * (time.perf_counter() - r)
        started = time.perf_counter()
        try:
            p = ms.plan(self.h, scene, demonstration=demo, seed=c.below(2**32), time_limit=limit)
        except Exception as e:
            check_file_error(e, self.path)
            outcome = outcome or e
        else:
            took = time.perf_counter() - started
            if took > 2 * limit + PLAN_SLACK_S + read_s:
                raise Finding(f"a relocation took {took:.3f} s for a time limit of {limit} s (status {p.status}; reading the file {read_s:.3f} s)")
            if p.status not in ms._native.STATUS_CODES:
                raise Finding(f"unknown status {p.status!r}")
            if p.solved:
                p.trajectory(fps=10)
        self.stats.count(outcome, time.perf_counter() - t)

    def load_python(self) -> None:
        from multiskill.imitation import Segmentation

        s = Segmentation.load(self.path)
        _ = s.boundaries(), s.shares(), s.labels([0.0, 0.5, 1.0])

    def load_memory(self) -> None:
        self.memory.add_demonstration(self.path, "fuzzed", replace=True)


def _bvh_seed(rng: random.Random, frames: int) -> str:
    """A BVH arm (root with six channels, two rotating joints, an end site)."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0", "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
             "  JOINT Arm", "  {", "    OFFSET 10 20 5", "    CHANNELS 3 Zrotation Xrotation Yrotation",
             "    JOINT Hand", "    {", "      OFFSET 0 30 0", "      CHANNELS 3 Zrotation Xrotation Yrotation",
             "      End Site", "      {", "        OFFSET 0 5 0", "      }", "    }", "  }", "}", "MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    for k in range(frames):
        row = [rng.uniform(-50, 50) for _ in range(3)] + [rng.uniform(-90, 90) for _ in range(9)]
        lines.append(" ".join(f"{x:.4f}" for x in row))
    return "\n".join(lines) + "\n"


def _csv_text(demo, header: Optional[str], scalar_last: bool, delimiter: str = ",") -> str:
    q = demo.quaternions[:, [1, 2, 3, 0]] if scalar_last else demo.quaternions
    rows = [delimiter.join(f"{v:.6f}" for v in (t, *p, *qq)) for t, p, qq in zip(demo.times, demo.positions, q)]
    return "\n".join(([header] if header else []) + rows) + "\n"


#: Counts and rates a recording's header gives, replaced by these (the loops and allocations
#: they size must be bounded).
HUGE_COUNTS = ["-1", "0", "1", "2", "-2147483649", "2147483648", "999999999999", "1e9", "nan", "inf", "0.0", "1e-300"]
COUNT_FIELDS = re.compile(r"(?m)(Frames:\s*|Frame Time:\s*|CHANNELS\s+|NO_OF_FRAMES\t|NO_OF_MARKERS\t|FREQUENCY\t)(\S+)")


def mutate_table(text: str, c: Chooser, sep: str) -> str:
    """A recording's text with one table-aware mutation: a count field set to an edge, a
    column removed from every row (or one), a row of an edge value, or the generic mutations."""
    op = c.below(6)
    if op == 0:
        spans = [m.span(2) for m in COUNT_FIELDS.finditer(text)]
        if spans:
            a, b = c.pick(spans)
            return text[:a] + c.pick(HUGE_COUNTS) + text[b:]
    if op == 1:
        lines = text.split("\n")
        col = c.below(12)
        every = c.below(2) == 0
        row = c.below(len(lines))
        for i, ln in enumerate(lines):
            cells = ln.split(sep)
            if (every or i == row) and col < len(cells):
                del cells[col]
                lines[i] = sep.join(cells)
        return "\n".join(lines)
    if op == 2:
        lines = text.split("\n")
        i = c.below(len(lines))
        width = max(1, len(lines[i].split(sep)))
        lines[i] = sep.join(c.pick(EDGE_VALUES) for _ in range(width))
        return "\n".join(lines)
    return mutate(text, c, [])


class DemoTarget(Target):
    """A demonstration recording of one format, mutated, read by ``ms.Demonstration.load``
    with the options the format takes (columns, quaternion order, joint, markers, rate, unit),
    then one in eight of the loaded ones segmented (``ms.imitation.segment``)."""

    suffix = ""
    sep = ","

    def __init__(self, work: Path):
        super().__init__(work)
        self.path = work / f"fuzzed.{self.suffix}"
        self.seeds = self.make_seeds(work)

    def make_seeds(self, work: Path) -> List[str]:
        raise NotImplementedError

    def options(self, c: Chooser) -> Dict[str, Any]:
        return {}

    def write(self, c: Chooser) -> None:
        write_text(self.path, mutate_table(c.pick(self.seeds), c, self.sep))

    def one(self, c: Chooser) -> None:
        self.write(c)
        kw = self.options(c)
        if c.below(8) == 0:
            kw["rate_hz"] = c.pick([0.1, 1.0, 30.0, 240.0, 10000.0])
        t = time.perf_counter()
        try:
            d = ms.Demonstration.load(self.path, **kw)
            outcome = None
        except Exception as e:
            outcome = e
        self.stats.count(outcome, time.perf_counter() - t)
        if outcome is not None:
            if isinstance(outcome, errors.InvalidArgumentError) and str(outcome).startswith(f"{self.path}: ") and self.bad_option_ok(kw):
                return  # an option naming what the mutated file lacks (a joint, a marker, a column)
            check_file_error(outcome, self.path)
            return
        if not (np.isfinite(d.positions).all() and np.isfinite(d.quaternions).all() and len(d) >= 1):
            raise Finding(f"a loaded demonstration with non-finite samples ({len(d)} samples)")
        if c.below(8) == 0 and len(d) <= 2000:  # longer ones (a high rate_hz) segment slowly, and no differently
            import multiskill.imitation as im

            try:
                im.segment(d)
            except Exception as e:
                if not isinstance(e, errors.MultiskillError):
                    raise Finding(f"segment() of a loaded demonstration: {type(e).__name__}: {e}") from e

    def bad_option_ok(self, kw: Dict[str, Any]) -> bool:
        """Whether an InvalidArgumentError may be the right answer: the options name something
        (a joint, markers, columns) the mutated file may no longer have."""
        return any(k in kw for k in ("joint", "markers", "columns"))


class DemoCsvTarget(DemoTarget):
    name = "demo-csv"
    suffix = "csv"

    def make_seeds(self, work: Path) -> List[str]:
        import multiskill.imitation as im

        pour = (REPO / "tests/data/demos/invariants-py/pouring_segmentation.csv").read_text().splitlines()
        synthetic = im.synthetic(2, segments=(4, 4)).demonstration
        return [
            (EXAMPLES / "demos/cup_carry.csv").read_text(),
            "\n".join(pour[:240]) + "\n",  # a real tracker's rows (scalar last, no header)
            _csv_text(synthetic, "t;px;py;pz;qx;qy;qz;qw".replace(";", ","), True),
            _csv_text(synthetic, None, False, ";"),
        ]

    def options(self, c: Chooser) -> Dict[str, Any]:
        kw: Dict[str, Any] = {}
        k = c.below(8)
        if k == 0:
            kw["quaternion"] = c.pick(["wxyz", "xyzw"])
        elif k == 1:
            kw["columns"] = c.pick([list(range(8)), ["time", "x", "y", "z", "qw", "qx", "qy", "qz"], [0, 1, 2, 3, 7, 4, 5, 6]])
        elif k == 2:
            kw["length_unit_m"] = c.pick([1.0, 0.001, 1e3])
        return kw


class DemoBvhTarget(DemoTarget):
    name = "demo-bvh"
    suffix = "bvh"
    sep = " "

    def make_seeds(self, work: Path) -> List[str]:
        rng = random.Random(7)
        return [_bvh_seed(rng, 24), _bvh_seed(rng, 60)]

    def options(self, c: Chooser) -> Dict[str, Any]:
        k = c.below(4)
        return {"joint": c.pick(["Hand", "Arm", "Hips"])} if k else {}


class DemoTsvTarget(DemoTarget):
    name = "demo-tsv"
    suffix = "tsv"
    sep = "\t"
    MARKERS = [["hand_top", "hand_left", "hand_right"], ["pillow_top", "pillow_left", "pillow_right"]]

    def make_seeds(self, work: Path) -> List[str]:
        lines = (REPO / "tests/data/demos/hand_embodiment/recording.tsv").read_text().splitlines()
        head, columns, rows = lines[:11], lines[11], lines[12:]
        return ["\n".join(head + [columns] + rows[:80]) + "\n", "\n".join(head + rows[1000:1060]) + "\n"]  # with and without the column header

    def options(self, c: Chooser) -> Dict[str, Any]:
        return {"markers": c.pick(self.MARKERS)}


class DemoC3dTarget(DemoTarget):
    """C3D files (binary): header and parameter words set to edge values, bytes changed,
    inserted or cut, the file truncated."""

    name = "demo-c3d"
    suffix = "c3d"

    def make_seeds(self, work: Path) -> List[bytes]:  # type: ignore[override]
        import c3d
        import numpy as np

        out = []
        for n, labels, scale in ((40, ["a", "b", "c"], -1.0), (25, ["a", "b", "c", "d"], 0.1)):
            w = c3d.Writer(point_rate=100.0, point_scale=scale)
            w.set_point_labels(labels)
            for k in range(n):
                frame = np.zeros((len(labels), 5), dtype=np.float32)
                frame[:, :3] = np.array([[0, 0, 0], [100.0, 0, 0], [0, 80.0, 0], [50, 50, 50]][: len(labels)]) + k * 2.0
                if k == n // 2:
                    frame[1, 3] = -1  # a marker not seen
                w.add_frames([(frame, np.zeros((0, 0), dtype=np.float32))])
            seed = work / "seed.c3d"
            with open(seed, "wb") as f:
                w.write(f)
            out.append(seed.read_bytes())
        return out

    def options(self, c: Chooser) -> Dict[str, Any]:
        return {"markers": ["a", "b", "c"]}

    def write(self, c: Chooser) -> None:
        data = bytearray(c.pick(self.seeds))
        for _ in range(1 + c.below(4)):
            if len(data) < 2:  # truncated to nothing already
                break
            op = c.below(6)
            if op <= 1:  # a 16-bit word of the header or the parameters (counts, pointers, sizes)
                at = c.below(min(len(data), 1536) // 2) * 2
                data[at:at + 2] = c.pick([0, 1, 0x7FFF, 0x8000, 0xFFFF, c.below(65536)]).to_bytes(2, "little")
            elif op == 2:  # a byte anywhere
                data[c.below(len(data))] = c.below(256)
            elif op == 3:  # a float of the data set to an edge (nan, inf, huge)
                at = 512 * 3 + c.below(max(1, (len(data) - 1536) // 4)) * 4
                import struct

                data[at:at + 4] = struct.pack("<f", c.pick([float("nan"), float("inf"), -1.0, 3.0e38, 0.0]))[: max(0, len(data) - at)]
            elif op == 4:  # bytes cut out or inserted
                at = c.below(len(data))
                if c.below(2):
                    del data[at:at + 1 + c.below(600)]
                else:
                    data[at:at] = bytes(c.below(256) for _ in range(1 + c.below(16)))
            else:  # truncated
                del data[c.below(len(data)):]
        self.path.write_bytes(bytes(data))

    def bad_option_ok(self, kw: Dict[str, Any]) -> bool:
        return True  # a damaged label block may lose a marker's name


TARGETS = {
    "scene": SceneTarget, "urdf": UrdfTarget, "limbs": LimbsTarget, "plan": PlanFileTarget, "planner": PlannerTarget,
    "segments": SegmentsTarget, "demo-csv": DemoCsvTarget, "demo-bvh": DemoBvhTarget, "demo-tsv": DemoTsvTarget, "demo-c3d": DemoC3dTarget,
}


# --- engines ----------------------------------------------------------------------------------


_armed_at = [-math.inf]


def with_watchdog(fn: Callable[[], None]) -> None:
    """Runs one input under the watchdog. Arming it costs a thread hand-off (~1.5 ms, as much
    as a fast loader's input), so it is re-armed at most once a second: an input still gets
    at least ``WATCHDOG_S`` - 1 s before it counts as a hang."""
    now = time.perf_counter()
    if now - _armed_at[0] > 1.0:
        faulthandler.dump_traceback_later(WATCHDOG_S, exit=True)
        _armed_at[0] = now
    fn()


def disarm_watchdog() -> None:
    faulthandler.cancel_dump_traceback_later()
    _armed_at[0] = -math.inf


#: --save-findings: where the input of each finding is copied (a file target's fuzzed file).
SAVE_DIR: Optional[Path] = None


def save_input(target: Target) -> None:
    path = getattr(target, "path", None)
    if SAVE_DIR is None or path is None or not Path(path).exists():
        return
    SAVE_DIR.mkdir(parents=True, exist_ok=True)
    kept = SAVE_DIR / f"{target.name}-{len(target.stats.findings)}{''.join(Path(path).suffixes)}"
    kept.write_bytes(Path(path).read_bytes())
    print(f"  input kept as {kept}", flush=True)


def run_random(target: Target, seed: int, examples: Optional[int], seconds: Optional[float], keep_going: bool) -> None:
    rng = random.Random(f"{target.name}:{seed}")
    c = RandomChooser(rng)
    end = None if seconds is None else time.perf_counter() + seconds
    started = last_report = time.perf_counter()
    while (examples is None or target.stats.inputs < examples) and (end is None or time.perf_counter() < end):
        if PROGRESS_S and time.perf_counter() - last_report > PROGRESS_S:
            last_report = time.perf_counter()
            print(f"  ... {target.stats.line()}; {last_report - started:.0f} s", flush=True)
        try:
            with_watchdog(lambda: target.one(c))
        except Finding as f:
            target.stats.findings.append(str(f))
            print(f"FINDING [{target.name}] {f}", flush=True)
            save_input(target)
            if VERBOSE and f.__cause__ is not None:
                traceback.print_exception(f.__cause__, file=sys.stdout)
            if not keep_going:
                break
    disarm_watchdog()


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
        try:
            prop()
        finally:
            disarm_watchdog()
    except Finding as f:  # Hypothesis re-raises the shrunk input's failure
        target.stats.findings.append(str(f))
        print(f"FINDING [{target.name}] {f}", flush=True)
        save_input(target)


def markdown(run: Dict[str, Any]) -> str:
    """A run's figures (its JSON) as the table of bench/results/fuzz-long.md."""
    rows = run["targets"]
    total_in = sum(r["inputs"] for r in rows)
    total_s = sum(r["seconds"] for r in rows)
    out = [
        "# Fuzzing: the long run", "",
        f"`python fuzz/run.py {run.get('argv', '')}`".replace("`python fuzz/run.py `", "(command: docs/fuzzing.md)"),
        "",
        f"Engine {run['engine']}, seed {run['seed']}; {total_in:,} inputs in {total_s:,.0f} s over {len(rows)} targets, "
        f"{sum(len(r['findings']) for r in rows)} findings.", "",
        "| target | inputs | loaded | refused (by error class) | slowest input | seconds | inputs/s | findings |",
        "|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        errs = ", ".join(f"{k} {v:,}" for k, v in sorted(r["errors"].items())) or "-"
        out.append(f"| {r['target']} | {r['inputs']:,} | {r['accepted']:,} | {errs} | {r['slowest_s'] * 1e3:,.1f} ms | "
                   f"{r['seconds']:,.0f} | {r['inputs'] / max(r['seconds'], 1e-9):,.0f} | {len(r['findings'])} |")
    kinds: Dict[str, int] = {}
    for r in rows:
        for f in r["findings"]:
            k = f"{r['target']}: " + re.sub(r"\d+(\.\d+)?", "N", f)[:160]
            kinds[k] = kinds.get(k, 0) + 1
    if kinds:
        out += ["", "Findings by kind (numbers replaced by N):", ""] + [f"- {v} × {k}" for k, v in sorted(kinds.items())]
    return "\n".join(out) + "\n"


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
    ap.add_argument("--save-findings", type=Path, default=None, help="copy each finding's input file into this directory")
    ap.add_argument("--progress", type=float, default=0.0, help="random engine: print the counts every this many seconds")
    ap.add_argument("--markdown", type=Path, default=None, help="write the figures as a markdown table here (with --json's figures)")
    ap.add_argument("--render", type=Path, default=None, help="only write --markdown from this run's JSON, and exit")
    ap.add_argument("--traceback", action="store_true", help="print each finding's traceback")
    a = ap.parse_args(argv)
    if a.render:
        text = markdown(json.loads(a.render.read_text()))
        (a.markdown.write_text(text) if a.markdown else sys.stdout.write(text))
        return 0
    command = " ".join(sys.argv[1:] if argv is None else argv)
    global VERBOSE, SAVE_DIR, PROGRESS_S
    VERBOSE, SAVE_DIR, PROGRESS_S = a.traceback, a.save_findings, a.progress
    # Warnings (numpy's overflows on 1e308, the C3D reader's notes on a damaged file) are not
    # the contract's business, and a million of them would bury the findings.
    warnings.simplefilter("ignore")
    # CI's counts: about a minute in all on a loaded two-core machine.
    ci_counts = {"scene": 8000, "urdf": 5000, "limbs": 5000, "plan": 2500, "planner": 300,
                 "segments": 1500, "demo-csv": 1500, "demo-bvh": 2000, "demo-tsv": 2000, "demo-c3d": 2500}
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
            run = {"engine": a.engine, "seed": a.seed, "argv": command, "targets": results}
            if a.json:  # after every target: a long run stopped early keeps the targets it finished
                a.json.write_text(json.dumps(run, indent=1))
            if a.markdown:
                a.markdown.write_text(markdown(run))
    total_findings = sum(len(r["findings"]) for r in results)
    print(f"fuzz: {sum(r['inputs'] for r in results)} inputs, {total_findings} findings, {time.perf_counter() - started:.0f} s (engine {a.engine}, seed {a.seed})")
    failed = sum(1 for r in results if r["findings"])
    print(f"fuzz: {len(results) - failed} passed, {failed} failed")  # targets; the closing line CI reads
    return 1 if total_findings else 0


if __name__ == "__main__":
    sys.exit(main())
