"""The fuzz harness (fuzz/run.py, docs/fuzzing.md) itself: its contract check flags what it
must, its mutations are reproducible, and each target runs."""

from __future__ import annotations

import importlib.util
import json
import random
import sys
from pathlib import Path

import pytest

import multiskill as ms

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def fuzz():
    spec = importlib.util.spec_from_file_location("fuzz_run", REPO / "fuzz" / "run.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_run"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_the_contract_check_flags_raw_exceptions_and_unnamed_files(fuzz, tmp_path):
    p = tmp_path / "x.toml"
    good = ms.ParseError(f"{p}: obstacle[0].size: must be > 0", path=str(p), field="obstacle[0].size")
    fuzz.check_file_error(good, p)
    for bad in [
        KeyError("rrt_edges"),
        ms.ParseError("obstacle[0].size: must be > 0", path=None, field="obstacle[0].size"),
        ms.ParseError(f"{tmp_path / 'other.toml'}: a: b", path=str(tmp_path / "other.toml"), field="a"),
        ms.InvalidArgumentError("text: not valid Unicode"),
    ]:
        with pytest.raises(fuzz.Finding):
            fuzz.check_file_error(bad, p)
    # The other file loaded with it may be the one named (a URDF joint its limb map names).
    other = tmp_path / "h.limbs.toml"
    fuzz.check_file_error(ms.ParseError(f"{other}: limbs.left_arm.joints[0]: no joint", path=str(other), field="limbs.left_arm.joints[0]"), p, other)


def test_mutations_are_reproducible_and_change_the_text(fuzz):
    text = (REPO / "examples" / "table_reach.toml").read_text()
    keys = fuzz.corpus_keys([text])
    runs = [[fuzz.mutate(text, fuzz.RandomChooser(random.Random(s)), keys) for s in range(50)] for _ in range(2)]
    assert runs[0] == runs[1]
    assert sum(m != text for m in runs[0]) >= 45


@pytest.mark.parametrize("target", ["scene", "urdf", "limbs", "plan", "planner", "segments", "demo-csv", "demo-bvh", "demo-tsv", "demo-c3d"])
def test_each_target_runs_and_keeps_the_contract(fuzz, tmp_path, target):
    t = fuzz.TARGETS[target](tmp_path)
    fuzz.run_random(t, seed=7, examples=20 if target == "planner" else 200, seconds=None, keep_going=True)
    assert t.stats.findings == []
    # Both outcomes occur: the mutations are neither all harmless nor all fatal.
    assert 0 < t.stats.accepted < t.stats.inputs


def test_json_mutations_are_reproducible_and_change_the_document(fuzz):
    doc = json.loads((REPO / "examples" / "fig17_cup.segments.json").read_text())
    runs = [[json.dumps(fuzz.mutate_json(doc, fuzz.RandomChooser(random.Random(s)))) for s in range(50)] for _ in range(2)]
    assert runs[0] == runs[1]
    assert sum(m != json.dumps(doc) for m in runs[0]) >= 45


def test_the_c3d_mutations_keep_within_the_file(fuzz, tmp_path):
    t = fuzz.TARGETS["demo-c3d"](tmp_path)
    c = fuzz.RandomChooser(random.Random(3))
    sizes = set()
    for _ in range(300):  # truncation to nothing included: no IndexError in the harness
        t.write(c)
        sizes.add(t.path.stat().st_size)
    assert len(sizes) > 10
