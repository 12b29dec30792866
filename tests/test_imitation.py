"""Demonstrations, calibration and segmentation (issue 15, parts 1-4, 7)."""

import json
import math
import os

import numpy as np
import pytest

import multiskill as ms
import multiskill.imitation as im
from multiskill.imitation import _rotations as rot
from multiskill.imitation import _fits, evaluation as ev
from multiskill.imitation.values import local_rates

DATA = os.path.join(os.path.dirname(__file__), "data", "demos")
POUR = os.path.join(DATA, "invariants-py", "pouring_segmentation.csv")
QUALISYS = os.path.join(DATA, "hand_embodiment", "recording.tsv")


def _write_csv(path, t, p, q_wxyz, order="wxyz", header=None):
    q = q_wxyz if order == "wxyz" else q_wxyz[:, [1, 2, 3, 0]]
    with open(path, "w") as f:
        if header:
            f.write(",".join(header) + "\n")
        for row in np.column_stack([t, p, q]):
            f.write(",".join(repr(float(x)) for x in row) + "\n")


# -- loaders --------------------------------------------------------------------------------

def test_csv_reads_the_kettle_pour_and_drops_the_trackers_repeated_rows():
    d = ms.Demonstration.load(POUR, quaternion="wxyz")
    raw = np.loadtxt(POUR, delimiter=",")
    same = np.all(raw[1:, 1:] == raw[:-1, 1:], axis=1)
    assert d.raw_rows == len(raw)
    # every repeat is dropped but where a value is held much longer than the tracker's period
    assert int(same.sum()) - 10 <= d.repeated_rows <= int(same.sum())
    assert d.rate_hz == 60.0 and np.allclose(np.diff(d.times), 1 / 60)
    assert np.allclose(np.linalg.norm(d.quaternions, axis=1), 1)
    # the resampled poses pass through the recorded ones (first row: no interpolation)
    assert np.allclose(d.positions[0], raw[0, 1:4])


def test_a_real_hold_survives_dropping_repeats():
    # a quantised tracker at rest repeats one value for a second: that is a hold, not a gap
    t = np.arange(0, 3, 1 / 60)
    upd = np.floor(t * 30) / 30  # 30 Hz updates, rows at 60 Hz
    x = np.where(upd < 1, upd, np.where(upd < 2, 1.0, upd - 1.0)) * 0.3
    p = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    q = np.tile([1.0, 0, 0, 0], (len(t), 1))
    d = im.Demonstration.from_samples(t, p, q)
    held = (d.times > 1.05) & (d.times < 1.95)
    assert np.allclose(d.positions[held, 0], 0.3)


def test_csv_quaternion_order_auto_needs_a_cue_and_says_so(tmp_path):
    rng = np.random.default_rng(1)
    t = np.arange(50) / 60
    u = np.linspace(0, 10, 50)
    q = rot.from_rotvec(np.column_stack([2.5 * np.sin(u), 2.5 * np.cos(1.3 * u), 2.0 * np.sin(0.7 * u)]))
    q = np.where(q[:, :1] < 0, -q, q)  # a tracker that keeps the scalar non-negative
    p = rng.normal(size=(50, 3))
    for order in ("wxyz", "xyzw"):
        f = tmp_path / f"{order}.csv"
        _write_csv(f, t, p, q, order)
        d = im.Demonstration.load(f)
        assert np.allclose(np.abs(np.sum(d.quaternions * q, axis=1)), 1, atol=1e-6), order
    with pytest.raises(ms.ParseError, match="quaternion='wxyz' or 'xyzw'") as e:
        im.Demonstration.load(POUR)
    assert e.value.field == "quaternion" and e.value.path == POUR
    f = tmp_path / "named.csv"
    _write_csv(f, t, p, q, "xyzw", header=["time", "x", "y", "z", "qx", "qy", "qz", "qw"])
    d = im.Demonstration.load(f)
    assert np.allclose(np.abs(np.sum(d.quaternions * q, axis=1)), 1, atol=1e-6)


def test_csv_errors_name_file_row_column_and_field(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("0,0,0,0,1,0,0,0\n0.1,0,0,zero,1,0,0,0\n")
    with pytest.raises(ms.ParseError, match=r"bad.csv: row 2, column 4 \(column 4\): 'zero' is not a number"):
        im.Demonstration.load(f, quaternion="wxyz")
    f.write_text("0,0,0,0,1,0,0,0\n0.1,0,0,0,2,0,0,0\n")
    with pytest.raises(ms.ParseError, match="row 2: columns 5-8 are not a unit quaternion"):
        im.Demonstration.load(f, quaternion="wxyz")
    f.write_text("0,0,0,0,1,0,0,0\n0.1,0,0,1,0,0,0\n")
    with pytest.raises(ms.ParseError, match="row 2: 7 columns, expected 8"):
        im.Demonstration.load(f, quaternion="wxyz")
    with pytest.raises(ms.FileError):
        im.Demonstration.load(tmp_path / "missing.csv")
    with pytest.raises(ms.InvalidArgumentError, match="unknown demonstration format"):
        im.Demonstration.load(f, format="xls")


def test_bvh_forward_pass_agrees_with_bvhio(tmp_path):
    bvhio = pytest.importorskip("bvhio")
    rng = np.random.default_rng(3)
    frames = 20
    text = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0", "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
            "  JOINT Arm", "  {", "    OFFSET 10 20 5", "    CHANNELS 3 Zrotation Xrotation Yrotation",
            "    JOINT Hand", "    {", "      OFFSET 0 30 0", "      CHANNELS 3 Zrotation Xrotation Yrotation",
            "      End Site", "      {", "        OFFSET 0 5 0", "      }", "    }", "  }", "}", "MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    motion = np.column_stack([rng.uniform(-50, 50, (frames, 3)), rng.uniform(-90, 90, (frames, 9))])
    text += [" ".join(f"{x:.6f}" for x in row) for row in motion]
    f = tmp_path / "arm.bvh"
    f.write_text("\n".join(text) + "\n")
    d = im.Demonstration.load(f, joint="Hand", length_unit_m=1.0, rate_hz=30.0)
    root = bvhio.readAsHierarchy(str(f))
    hand = root.filter("Hand")[0]
    for k in range(0, frames, 5):
        root.loadPose(k)
        pos = np.array(hand.PositionWorld)
        assert np.allclose(d.positions[k], pos, atol=1e-3), k
        qw = hand.RotationWorld  # glm quaternion (w, x, y, z)
        q = np.array([qw.w, qw.x, qw.y, qw.z])
        assert abs(abs(float(q @ d.quaternions[k])) - 1) < 1e-5, k


def test_bvh_errors_name_the_joint_and_line(tmp_path):
    f = tmp_path / "a.bvh"
    f.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Wrong\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n")
    with pytest.raises(ms.ParseError, match="line 5: CHANNELS"):
        im.Demonstration.load(f)
    f.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n1 1 1\n")
    with pytest.raises(ms.InvalidArgumentError, match="no joint named 'Hand'"):
        im.Demonstration.load(f, joint="Hand")


def test_c3d_markers_make_a_rigid_frame(tmp_path):
    c3d = pytest.importorskip("c3d")
    rng = np.random.default_rng(4)
    n = 60
    angle = np.linspace(0, 1.0, n)
    body = np.array([[0, 0, 0], [100.0, 0, 0], [0, 80.0, 0]])  # mm
    w = c3d.Writer(point_rate=100.0)
    w.set_point_labels(["a", "b", "c"])
    origin = np.array([500.0, 200.0, 900.0])
    for k in range(n):
        r = rot.to_matrix(rot.from_rotvec(np.array([0, 0, angle[k]])))
        pts = body @ r.T + origin + np.array([k * 2.0, 0, 0])
        frame = np.zeros((3, 5), dtype=np.float32)
        frame[:, :3] = pts
        if k == 30:
            frame[1, 3] = -1  # a marker not seen
        w.add_frames([(frame, np.zeros((0, 0), dtype=np.float32))])
    f = tmp_path / "m.c3d"
    with open(f, "wb") as h:
        w.write(h)
    d = im.Demonstration.load(f, markers=["a", "b", "c"], rate_hz=100.0)
    assert d.missing_rows == 1
    # the frame turns about z by the markers' angle
    turn = rot.to_rotvec(rot.multiply(d.quaternions, rot.conjugate(d.quaternions[0])[None]))
    assert np.allclose(turn[:, 2], angle[: len(turn)], atol=1e-3)
    with pytest.raises(ms.InvalidArgumentError, match="no marker named 'z'"):
        im.Demonstration.load(f, markers=["a", "b", "z"])


HOLDS = ("stationary",)
TRANSLATIONS = ("translation", "translation_line", "translation_plane")
TURNS = ("rotation", "rotation_axis", "free")  # turning, in place or while translating


def test_qualisys_pillow_is_stationary_end_to_end_and_hand_holds_translates_and_turns():
    pillow = im.Demonstration.load(QUALISYS, markers=["pillow_top", "pillow_left", "pillow_right"])
    assert pillow.duration > 59
    seg = im.segment(pillow)
    assert [s.type for s in seg.segments] == ["stationary"]
    hand = im.Demonstration.load(QUALISYS, markers=["hand_top", "hand_left", "hand_right"])
    hseg = im.segment(hand)
    shares = hseg.shares()
    print("hand shares:", {k: round(v, 3) for k, v in shares.items()})
    assert abs(sum(shares.values()) - 1) < 1e-9
    for kinds in (HOLDS, TRANSLATIONS, TURNS):
        assert sum(shares.get(k, 0) for k in kinds) > 0.05, kinds
    # from the recording itself: the rates over the segmentation's window, per kind of segment
    window = im.default_calibration().window_s * hseg.time_scale
    v, w = local_rates(hand, window)
    speed, turn = np.linalg.norm(v, axis=1), np.linalg.norm(w, axis=1)
    labels = hseg.labels(hand.times)

    def median(x, kinds):
        return float(np.median(x[np.isin(labels, kinds)]))
    # the hand turns where it is said to turn: faster than in its holds and its translations,
    # and far faster than the pillow (a body at rest in the same capture) ever seems to
    _, pillow_w = local_rates(pillow, window)
    assert median(turn, TURNS) > max(median(turn, HOLDS), median(turn, TRANSLATIONS))
    assert median(turn, TURNS) > im.calibration.SEPARATION * float(np.median(np.linalg.norm(pillow_w, axis=1)))
    # and it moves in its translations, faster than in its holds
    assert median(speed, TRANSLATIONS) > im.calibration.SEPARATION * median(speed, HOLDS)


def test_qualisys_missing_markers_are_gaps(tmp_path):
    lines = open(QUALISYS).read().splitlines()
    head, rows = lines[:11], lines[11:111]
    cells = rows[50].split("\t")
    cells[2:5] = ["0.000"] * 3  # hand_top missing in one row
    rows[50] = "\t".join(cells)
    f = tmp_path / "gap.tsv"
    f.write_text("\n".join(head + rows) + "\n")
    d = im.Demonstration.load(f, markers=["hand_top", "hand_left", "hand_right"])
    assert d.missing_rows == 1 and np.isfinite(d.positions).all()
    cells[5] = "x"
    rows[50] = "\t".join(cells)
    f.write_text("\n".join(head + rows) + "\n")
    with pytest.raises(ms.ParseError, match=r"row 62, column 6 \(hand_left X\)"):
        im.Demonstration.load(f, markers=["hand_top", "hand_left", "hand_right"])


# -- calibration ------------------------------------------------------------------------------

def test_default_calibration_is_the_documented_script():
    from multiskill.imitation._make_default import make
    assert make().to_dict() == pytest.approx(im.default_calibration().to_dict())


def test_calibration_from_bad_templates_is_a_clear_error():
    good = dict(stationary=im.template_motion("stationary", 5), rotation=im.template_motion("rotation", 6), translation=im.template_motion("translation", 7))
    im.calibrate(**good)
    with pytest.raises(im.CalibrationError) as e:  # templates swapped: inconsistent
        im.calibrate(stationary=good["stationary"], rotation=good["translation"], translation=good["rotation"])
    assert e.value.template in ("rotation", "translation")
    with pytest.raises(im.CalibrationError, match="noise|stationary"):  # a "stationary" template that moves
        im.calibrate(stationary=good["translation"], rotation=good["rotation"], translation=good["translation"])
    noisy = {k: im.template_motion(k, 8, noise_m=0.05, noise_deg=20.0) for k in ("stationary", "rotation", "translation")}
    with pytest.raises(im.CalibrationError, match="too noisy|not"):
        im.calibrate(**noisy)


# -- segmentation against synthetic truth --------------------------------------------------------

def _scores(seeds):
    acc, tp, pp, tt = [], 0, 0, 0
    geo = {"axis_deg": [], "line_m": [], "plane_m": []}
    for s in seeds:
        sd = im.synthetic(s)
        seg = im.segment(sd.demonstration)
        acc.append(ev.frame_accuracy(seg, sd))
        a, b, c = ev.boundary_matches(seg, sd)
        tp, pp, tt = tp + a, pp + b, tt + c
        for k, v in ev.geometry_errors(seg, sd).items():
            geo[k] += v
    return np.array(acc), tp, pp, tt, geo


def test_segmentation_against_synthetic_truth():
    acc, tp, pp, tt, geo = _scores(range(500, 530))
    f1 = 2 * tp / (pp + tt)
    # bench/imitation.py measures these over 500 demonstrations; here 30, the same targets
    # for the frames and the geometry (every patterned segment found), a little below for the
    # boundaries (their share of 30 demos is noisy)
    assert np.mean(acc) >= 0.95 and sum(a >= 0.9 for a in acc) >= 26
    assert f1 >= 0.8
    assert min(len(v) for v in geo.values()) >= 20
    assert max(geo["axis_deg"]) <= 3.0 and max(geo["line_m"]) <= 0.005 and max(geo["plane_m"]) <= 0.005


# the invariance demonstrations: generated, none of them the benchmark's (seeds 0-99)
INVARIANCE_SEEDS = range(700, 730)


def _played(sd, k=1.0, hz=60.0):
    """The demonstration's recorded rows with their times scaled by k (k < 1: faster; the
    tracker's rate scales with them), resampled at hz."""
    return im.Demonstration.from_samples(sd.raw_times * k, sd.raw_positions, sd.raw_quaternions, rate_hz=hz)


def _disagreements(variants):
    """Per variant (name, k, hz): the demonstrations (seed, off-boundary agreement, the two
    type sequences) whose labels at corresponding times differ off the boundaries, or whose
    type sequences differ; and the largest gap between corresponding boundaries (s, in the
    original's time)."""
    bad = {v: [] for v in variants}
    gap = {v: 0.0 for v in variants}
    for s in INVARIANCE_SEEDS:
        sd = im.synthetic(s)
        seg = im.segment(sd.demonstration)
        t = sd.demonstration.times
        for name, k, hz in variants:
            other = im.segment(_played(sd, k, hz))
            r = ev.invariance(seg, other, t, t * k)
            differs = r["off_boundaries"] < 1.0 or r["same_types"] < 1.0
            if differs:
                bad[(name, k, hz)].append((s, round(r["off_boundaries"], 4), [x.type for x in seg.segments], [x.type for x in other.segments]))
            # the time scale found is the one applied: a fixed point reached from the
            # recording's own start, k times the original's for the same rows k times slower
            # (but where that is beyond the range of time scales, which it is clipped to)
            clipped = other.time_scale in im.segmentation.TIME_SCALE_RANGE
            assert abs(other.time_scale / (k * seg.time_scale) - 1) < 1e-6 or clipped, (s, name)
            if len(seg.boundaries()) and not clipped and not differs:
                gap[(name, k, hz)] = max(gap[(name, k, hz)], float(np.max(np.abs(other.boundaries() / k - seg.boundaries()))))
    return bad, gap


def test_labels_unchanged_under_time_scaling_and_resampling():
    # the same recorded rows played 2x faster, 2x slower and 1.5x slower, and resampled at 30
    # and 120 Hz: every label more than one sample from a boundary is the same, and so is the
    # sequence of types, in every one of the demonstrations (the method samples the recording
    # at instants of its own time, so the segments' times only scale)
    variants = [("2x faster", 0.5, 60.0), ("2x slower", 2.0, 60.0), ("1.5x slower", 1.5, 60.0), ("30 Hz", 1.0, 30.0), ("120 Hz", 1.0, 120.0)]
    bad, gap = _disagreements(variants)
    print({v[0]: len(b) for v, b in bad.items()}, {v[0]: g for v, g in gap.items()})
    assert all(not b for b in bad.values()), {v[0]: b for v, b in bad.items() if b}
    # and the boundaries themselves are where the original's are, in its time
    assert max(gap.values()) < 1e-6, gap


def test_the_method_samples_a_recording_from_its_updates():
    sd = im.synthetic(5)
    d = sd.demonstration
    # at its own rate, the grid is the demonstration's uniform samples
    g = d.on_grid(d.rate_hz)
    assert len(g) == len(d) and np.allclose(g.positions, d.positions) and np.allclose(g.quaternions, d.quaternions)
    # at another rate, the samples interpolate the updates, not the 60 Hz samples: the same as
    # resampling the recorded rows at that rate directly
    for hz in (30.0, 97.0, 120.0):
        direct = _played(sd, 1.0, hz)
        g = d.on_grid(hz)
        assert len(g) == len(direct) and np.allclose(g.positions, direct.positions, atol=1e-12)
    # the rate is the recording's: the same rows resampled at 30 Hz have the same updates
    assert _played(sd, 1.0, 30.0).updates_per_s == d.updates_per_s
    assert _played(sd, 2.0).updates_per_s == pytest.approx(d.updates_per_s / 2, rel=1e-12)
    # a rigid transform moves the updates with the samples
    r = rot.random_rotation(np.random.default_rng(1))
    m = d.transformed(r, [0.3, -0.2, 0.1])
    assert np.allclose(m.on_grid(97.0).positions, d.on_grid(97.0).positions @ rot.to_matrix(r).T + [0.3, -0.2, 0.1])


def test_a_calibration_without_a_pace_keeps_the_templates_time_scale(tmp_path):
    d = im.default_calibration().to_dict()
    del d["pace_rad_s"]  # a file made before the pace
    f = tmp_path / "old.json"
    f.write_text(json.dumps(d))
    old = im.Calibration.load(f)
    sd = im.synthetic(3)
    assert im.segment(sd.demonstration, old).time_scale == 1.0
    assert im.segment(sd.demonstration).time_scale != 1.0
    d["pace_rad_s"] = -1
    f.write_text(json.dumps(d))
    with pytest.raises(ms.ParseError, match="pace_rad_s"):
        im.Calibration.load(f)


def test_a_translation_that_turns_is_not_a_translation():
    # a line at 0.25 m/s that turns at 24 deg/s about a fixed axis, and the same line without
    # the turn, with 2 mm / 1 deg of noise: the turn is far above the tracker's noise, so it is
    # no translation's wobble (a noise-only translation template carries none; taken as a
    # ratio of its noise to its slowest motion, it let a translation carry about 27 deg/s)
    t = np.arange(0.0, 3.0, 1 / 60)
    s = np.clip((t - 0.5) / 2.0, 0, 1)
    mid = (t > 1.0) & (t < 2.0)
    for seed in range(5):
        rng = np.random.default_rng(seed)
        p = np.array([0.2, 0.1, 1.0]) + np.outer(0.5 * s, [1.0, 0.0, 0.0]) + rng.normal(0, 0.002, (len(t), 3))
        noise = rot.from_rotvec(rng.normal(0, math.radians(1.0), (len(t), 3)))
        for turn, want in ((math.radians(48.0), {"free", "rotation_axis"}), (0.0, {"translation_line"})):
            q = rot.multiply(noise, rot.from_rotvec(np.outer(turn * s, [0.0, 0.0, 1.0])))
            labels = set(im.segment(im.Demonstration.from_samples(t, p, q)).labels(t[mid]))
            assert labels <= want, (seed, turn, labels)


def test_labels_invariant_under_rigid_transforms():
    rng = np.random.default_rng(0)
    agree_rigid = []
    for s in range(600, 610):
        sd = im.synthetic(s)
        seg = im.segment(sd.demonstration)
        moved = im.segment(sd.demonstration.transformed(rot.random_rotation(rng), rng.uniform(-2, 2, 3)))
        agree_rigid.append(ev.label_agreement(seg, moved, sd.demonstration.times, sd.demonstration.times))
    assert sum(a >= 0.99 for a in agree_rigid) >= 9


def test_segments_json_round_trip_and_errors(tmp_path):
    sd = im.synthetic(7)
    seg = im.segment(sd.demonstration)
    f = tmp_path / "s.json"
    seg.save(f)
    d = json.loads(f.read_text())
    assert d["format"] == "multiskill.segments" and d["version"] == 1 and d["rate_hz"] == 60.0
    for s in d["segments"]:
        assert set(s) == {"t0", "t1", "type", "start", "end", "geometry"}
        key = {"rotation_axis": "axis", "translation_line": "line", "translation_plane": "plane"}.get(s["type"])
        assert list(s["geometry"]) == ([key] if key else [])
    back = im.Segmentation.load(f)
    assert [s.type for s in back.segments] == [s.type for s in seg.segments]
    assert (back.labels(sd.demonstration.times) == seg.labels(sd.demonstration.times)).all()
    d["segments"][0]["type"] = "wobble"
    f.write_text(json.dumps(d))
    with pytest.raises(ms.ParseError, match=r"segments\[0\].type"):
        im.Segmentation.load(f)


def test_cli_demo_segment_writes_segments(tmp_path):
    from multiskill.cli import main
    out = tmp_path / "seg.json"
    assert main(["demo", "segment", POUR, "--quaternion", "wxyz", "--out", str(out)]) == 0
    seg = im.Segmentation.load(out)
    assert seg.source == "pouring_segmentation.csv" and len(seg.segments) >= 3
    assert main(["demo", "segment", str(tmp_path / "nope.csv"), "--out", str(out)]) == 2
    png = tmp_path / "fig.png"
    assert main(["demo", "show", POUR, "--quaternion", "wxyz", "--png", str(png)]) == 0
    assert png.stat().st_size > 10_000


# -- the real kettle pour (invariants-py): checks made from the recording itself -------------------

def _raw_rows(path):
    raw = np.loadtxt(path, delimiter=",")
    distinct = np.concatenate([[True], np.any(raw[1:, 1:] != raw[:-1, 1:], axis=1)])
    return raw[distinct]


def test_kettle_pour_lift_pour_return_and_holds():
    demo = im.Demonstration.load(POUR, quaternion="wxyz")
    seg = im.segment(demo)
    rows = _raw_rows(POUR)  # the tracker's real updates (repeats dropped)
    t, p = rows[:, 0] - rows[0, 0], rows[:, 1:4]
    q = rot.make_continuous(rows[:, 4:8])
    print("\n".join(f"{s.t0:6.2f} {s.t1:6.2f} {s.type}" for s in seg.segments))
    moving = [s for s in seg.segments if s.type != "stationary"]

    def turn(s):  # the orientation change over a segment, from the recorded updates
        m = (t >= s.t0) & (t <= s.t1)
        return float(np.linalg.norm(rot.to_rotvec(rot.multiply(q[m], rot.conjugate(q[m][0])[None])), axis=1).max())

    def travel(s):
        m = (t >= s.t0) & (t <= s.t1)
        return float(np.ptp(p[m], axis=0).max())

    # the recording starts and ends at rest, and the lift and the return are its first and
    # last motions: translations (the kettle carried upright) long against their wobble
    assert seg.segments[0].type == "stationary" and seg.segments[-1].type == "stationary"
    lift, ret = moving[0], moving[-1]
    for s in (lift, ret):
        assert s.type.startswith("translation"), s
        assert travel(s) > 0.1 and math.degrees(turn(s)) < 15
    # the pour: a rotation about one axis between them, turning far while the kettle stays
    # nearly in place; the axis fitted to the recorded orientations agrees with the reported one
    pours = [s for s in moving[1:-1] if s.type == "rotation_axis" and turn(s) > math.radians(30) and travel(s) < 0.1]
    assert pours, "no pour found"
    pour = pours[0]
    m = (t >= pour.t0) & (t <= pour.t1)
    u, _ = _fits.fit_axis(rot.to_rotvec(rot.multiply(q[m], rot.conjugate(q[m][0])[None])))
    d = pour.geometry["axis"]["direction"]
    print("pour axis", np.round(d, 3), "turn", round(math.degrees(abs(pour.geometry["axis"]["angle_rad"]))), "deg")
    assert math.degrees(math.acos(min(1.0, abs(float(u @ d))))) < 3
    # holds where the hand stops: each stationary segment holds real updates that stay within
    # a centimetre; and no stationary segment lies where the recorded updates move fast
    for s in seg.segments:
        m = (t >= s.t0) & (t <= s.t1)
        if s.type == "stationary":
            assert m.sum() >= 2 and np.ptp(p[m], axis=0).max() < 0.01, s
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)
    fast = t[:-1][speed > 0.2]
    assert not any(seg.labels(fast) == "stationary")
    assert sum(s.type == "stationary" for s in seg.segments) >= 3


def test_demo_viewer_shows_segments_geometry_and_attractors():
    pytest.importorskip("viser")
    from multiskill.viewer.demo import DemoViewer

    demo = im.Demonstration.load(POUR, quaternion="wxyz")
    seg = im.segment(demo)
    v = DemoViewer(demo, seg, port=None)
    try:
        assert v.url.startswith("http://127.0.0.1:")
        assert len(v.path_nodes) == len(seg.segments)
        assert len(v.attractor_nodes) == len(seg.segments) + 1
        assert len(v.geometry_nodes) == sum(1 for s in seg.segments if s.geometry)
        v.set_time(4.5)
        assert "rotation axis" in v.label.content
        assert np.allclose(v.hand.position, demo.positions[np.searchsorted(demo.times, 4.5)])
    finally:
        v.close()
