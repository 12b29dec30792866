"""Issue #19, the demonstration inputs: what the fuzz targets for segments files and
demonstration recordings (fuzz/run.py: segments, demo-csv, demo-bvh, demo-tsv, demo-c3d) found,
each now a :class:`multiskill.MultiskillError` naming the file and the field or line."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import imitation as im

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
SEGMENTS = EXAMPLES / "fig17_cup.segments.json"


def assert_names_file(e: BaseException, path: Path) -> None:
    assert isinstance(e, ms.ParseError), f"{type(e).__name__}: {e}"
    assert e.path == str(path) and str(e).startswith(f"{path}: "), str(e)
    assert e.field, str(e)


def _segments() -> dict:
    return json.loads(SEGMENTS.read_text())


def _moving(doc: dict) -> int:
    return next(i for i, s in enumerate(doc["segments"]) if s["type"] != "stationary")


# Each change breaks one field of a valid segments file; the error must name the file and
# that field (or, for text that is not the format at all, the line).
def _bad_segments():
    out = []
    for i in range(len(_segments()["segments"])):
        out += [
            (f"segments[{i}].start", lambda d, i=i: d["segments"][i]["start"].update(quaternion_wxyz=[2.0, 0.0, 0.0, 0.0])),
            (f"segments[{i}].end", lambda d, i=i: d["segments"][i]["end"].update(quaternion_wxyz=[0.0, 0.0, 0.0, 0.0])),
            (f"segments[{i}].type", lambda d, i=i: d["segments"][i].update(type="wobble")),
            (f"segments[{i}].t1", lambda d, i=i: d["segments"][i].update(t1=d["segments"][i]["t0"] - 1.0)),
        ]
    return out + [
        ("format", lambda d: d.update(format="other")),
        ("version", lambda d: d.update(version=7)),
    ]


def _write(tmp_path: Path, doc) -> Path:
    p = tmp_path / "bad.segments.json"
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


@pytest.fixture(scope="module")
def cup_scene():
    return ms.Scene.load(EXAMPLES / "fig17_cup.toml")


@pytest.mark.parametrize("field,change", _bad_segments())
def test_a_bad_segments_file_names_itself_and_the_field_in_every_reader(tmp_path, human, cup_scene, field, change):
    doc = _segments()
    change(doc)
    p = _write(tmp_path, doc)
    with ms.Memory(tmp_path / "m.sqlite") as mem:
        with pytest.raises(ms.ParseError) as e:
            mem.add_demonstration(p, "cup")
    assert_names_file(e.value, p)
    assert e.value.field == field and f": {field}: " in str(e.value)
    with pytest.raises(ms.ParseError) as e:
        ms.plan(human, cup_scene, demonstration=p, seed=0, time_limit=1)
    assert_names_file(e.value, p)
    assert e.value.field == field


@pytest.mark.parametrize("text", ["", "{", "null", "[]", '{"format": 5}', '{"format": "multiskill.segments", "version": 1}', "[" * 5000])
def test_a_segments_file_that_is_not_the_format_names_the_line(tmp_path, text):
    p = _write(tmp_path, text)
    with pytest.raises(ms.ParseError) as e:
        ms.memory.checked_segments(p)
    assert_names_file(e.value, p)
    assert re.fullmatch(r"line \d+|format|version|segments", e.value.field), e.value.field


def test_the_scenes_own_segments_file_is_read_with_its_name(tmp_path, human):
    # A relocation scene whose constraint names a damaged segments file: a ParseError naming
    # that file, not an InvalidArgumentError from the core.
    doc = _segments()
    k = _moving(doc)
    doc["segments"][k]["end"]["quaternion_wxyz"] = [0.0, 0.0, 0.0, 0.0]
    seg = tmp_path / "cup.segments.json"
    seg.write_text(json.dumps(doc))
    text = re.sub(r'demonstration\s*=\s*"[^"]*"', 'demonstration = "cup.segments.json"', (EXAMPLES / "fig17_cup.toml").read_text())
    (tmp_path / "cup.toml").write_text(text)
    scene = ms.Scene.load(tmp_path / "cup.toml")
    with pytest.raises(ms.ParseError) as e:
        ms.plan(human, scene, seed=0, time_limit=1)
    assert e.value.path == scene.relocation["demonstration"] and e.value.field == f"segments[{k}].end"
    seg.unlink()
    with pytest.raises(ms.FileError) as e:
        ms.plan(human, scene, seed=0, time_limit=1)
    assert e.value.path == scene.relocation["demonstration"]


def test_the_shipped_segments_still_plan_the_relocation(human, cup_scene):
    by_scene = ms.plan(human, cup_scene, seed=0, time_limit=20)
    by_path = ms.plan(human, cup_scene, demonstration=SEGMENTS, seed=0, time_limit=20)
    assert by_scene.solved and by_path.solved
    assert by_scene.relocation["demonstration"] == cup_scene.relocation["demonstration"]


@pytest.mark.parametrize("depth", [1000, 100000])
def test_segmentation_load_of_json_nested_too_deep_is_a_parse_error(tmp_path, depth):
    p = _write(tmp_path, "[" * depth + "]" * depth)
    with pytest.raises(ms.ParseError) as e:  # was RecursionError
        im.Segmentation.load(p)
    assert_names_file(e.value, p)


def test_segmentation_load_of_an_integer_of_five_thousand_digits_is_a_parse_error(tmp_path):
    doc = json.dumps(_segments()).replace('"t0": 0.0', '"t0": ' + "9" * 5000, 1)
    p = _write(tmp_path, doc)
    with pytest.raises(ms.ParseError) as e:  # was ValueError (Python's integer digits limit)
        im.Segmentation.load(p)
    assert_names_file(e.value, p)
    with ms.Memory(tmp_path / "m.sqlite") as mem, pytest.raises(ms.ParseError):
        mem.add_demonstration(p, "cup")


@pytest.mark.parametrize("bad", [[[0.0] * 3] * 100000, [[[[[[[[[[[0.0]]]]]]]]]]] * 3, "x" * 100000])
def test_a_huge_bad_value_gives_a_short_message(tmp_path, bad):
    doc = _segments()
    doc["segments"][0]["end"]["position"] = bad
    p = _write(tmp_path, doc)
    with pytest.raises(ms.ParseError) as e:
        im.Segmentation.load(p)
    assert e.value.field == "segments[0].end.position"
    assert len(str(e.value)) < 400 + len(str(p))


# --- recordings --------------------------------------------------------------------------------


def _csv(path: Path, times, positions=None) -> Path:
    n = len(times)
    positions = np.zeros((n, 3)) if positions is None else positions
    rows = ["time,x,y,z,qw,qx,qy,qz"] + [",".join(repr(float(v)) for v in (t, *p, 1, 0, 0, 0)) for t, p in zip(times, positions)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("last", [1e7, 1e300, 1.7976931348623157e308])
def test_a_recording_too_long_to_resample_names_the_time(tmp_path, last):
    # A mistyped time asked numpy for terabytes (MemoryError, ValueError, OverflowError).
    p = _csv(tmp_path / "long.csv", [0.0, 0.5, last])
    with pytest.raises(ms.ParseError) as e:
        ms.Demonstration.load(p)
    assert_names_file(e.value, p)
    assert e.value.field == "time"


def test_a_recording_from_minus_to_plus_the_largest_time_names_the_time(tmp_path):
    p = _csv(tmp_path / "span.csv", [-1.7976931348623157e308, 0.0, 1.7976931348623157e308])
    with pytest.raises(ms.ParseError) as e:  # the span overflows to inf
        ms.Demonstration.load(p)
    assert e.value.field == "time"


def test_the_sample_bound_is_the_documented_one(tmp_path):
    from multiskill.imitation.demonstration import MAX_DEMO_SAMPLES

    rate = 100.0
    inside = (MAX_DEMO_SAMPLES - 10) / rate
    d = ms.Demonstration.load(_csv(tmp_path / "in.csv", [0.0, inside]), rate_hz=rate)
    assert MAX_DEMO_SAMPLES - 20 < len(d) <= MAX_DEMO_SAMPLES
    with pytest.raises(ms.ParseError):
        ms.Demonstration.load(_csv(tmp_path / "out.csv", [0.0, (MAX_DEMO_SAMPLES + 10) / rate]), rate_hz=rate)


@pytest.mark.parametrize("rate", [10.0, 240.0, 10000.0])
@pytest.mark.parametrize("where", ["end", "middle"])
def test_rows_repeating_a_time_load_as_finite_samples(tmp_path, rate, where):
    # The long fuzz run (demo-tsv, 2026-12-24) found a recording whose last two rows had one
    # time and different poses: the held-run rule kept both, and the resampling at 10 kHz
    # divided 0 by 0 into a NaN last sample returned as loaded. In the middle, a repeated
    # time followed by a long hold (a tracker's pause) did the same.
    times = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    pos = np.array([[0.01 * k, 0.0, 0.0] for k in range(len(times))])
    if where == "end":
        times[-1] = times[-2]
    else:
        times[3] = times[2]  # rows 2 and 3 at one time, then a hold of 3 periods and more
        times[4:] = [t + 0.4 for t in times[4:]]
    d = ms.Demonstration.load(_csv(tmp_path / "repeated.csv", times, pos), rate_hz=rate)
    assert np.isfinite(d.positions).all() and np.isfinite(d.quaternions).all()
    assert np.all(np.diff(d._updates()[0]) > 0), "the rows kept have increasing times"


@pytest.mark.parametrize("x", [1001.0, -5e3, 1e300])
def test_a_position_beyond_the_length_range_names_its_sample(tmp_path, x):
    # 1e300 m made the interpolation overflow into a NaN pose that was returned as loaded.
    pos = np.zeros((4, 3))
    pos[2, 1] = x
    p = _csv(tmp_path / "far.csv", [0.0, 0.1, 0.2, 0.3], pos)
    with pytest.raises(ms.ParseError) as e:
        ms.Demonstration.load(p)
    assert_names_file(e.value, p)
    assert e.value.field == "sample 2.position"
    # the same file in millimetres is in range
    if abs(x) < 1e6:
        assert np.isfinite(ms.Demonstration.load(p, length_unit_m=0.001).positions).all()


@pytest.mark.parametrize("unit", [0, -1.0, float("nan"), float("inf"), "1", True])
def test_length_unit_out_of_range_is_named(tmp_path, unit):
    p = _csv(tmp_path / "a.csv", [0.0, 0.1, 0.2])
    with pytest.raises(ms.InvalidArgumentError, match="^length_unit_m: "):
        ms.Demonstration.load(p, length_unit_m=unit)


BVH_HEAD = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0", "  CHANNELS 3 Xposition Yposition Zposition", "}", "MOTION"]


def _bvh(tmp_path: Path, lines) -> Path:
    p = tmp_path / "a.bvh"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize(
    "lines,field",
    [
        (BVH_HEAD + ["Frames: -1", "Frame Time: 0.1", "0 0 0"], "Frames"),  # was ValueError (negative dimensions)
        (BVH_HEAD + ["Frames: 2", "Frame Time: inf", "0 0 0", "1 1 1"], "Frame Time"),
        (["HIERARCHY", "CHANNELS 3 Xposition Yposition Zposition", "ROOT Hips", "{", "}", "MOTION", "Frames: 1", "Frame Time: 0.1", "0 0 0"], "line 2.CHANNELS"),  # was IndexError
        (["HIERARCHY", "OFFSET 1 2 3", "ROOT Hips", "{", "}", "MOTION", "Frames: 1", "Frame Time: 0.1"], "line 2.OFFSET"),
        (["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0", "  CHANNELS 3 Xposition Yposition Zposition", "}", "MOTION", "Frames: 2", "Frame Time: 0.1", "0 0 0", "1 1 1"], "line 4.OFFSET"),  # was IndexError
    ],
)
def test_bvh_counts_and_structure_are_named(tmp_path, lines, field):
    p = _bvh(tmp_path, lines)
    with pytest.raises(ms.ParseError) as e:
        ms.Demonstration.load(p)
    assert_names_file(e.value, p)
    assert e.value.field == field


def test_a_good_bvh_still_loads(tmp_path):
    d = ms.Demonstration.load(_bvh(tmp_path, BVH_HEAD + ["Frames: 3", "Frame Time: 0.1", "0 0 0", "10 0 0", "20 0 0"]), length_unit_m=0.01)
    assert np.allclose(d.positions[-1], [0.2, 0, 0])


@pytest.mark.parametrize("freq", ["inf", "nan", "0", "-100"])
def test_qualisys_frequency_out_of_range_is_named(tmp_path, freq):
    lines = (REPO / "tests/data/demos/hand_embodiment/recording.tsv").read_text().splitlines()[:40]
    lines = [("FREQUENCY\t" + freq) if ln.startswith("FREQUENCY\t") else ln for ln in lines]
    p = tmp_path / "r.tsv"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ms.ParseError) as e:
        ms.Demonstration.load(p, markers=["hand_top", "hand_left", "hand_right"])
    assert_names_file(e.value, p)
    assert e.value.field == "FREQUENCY"
