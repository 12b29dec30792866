"""Thresholds of the segmentation from three template motions (paper §4.3.3).

The paper removes outliers with dist_k > h·dist_min, dist_min the smallest squared distance
to the median: that minimum is 0 whenever a value equals the median (an odd count of
values always has one), so every other value would be an outlier. A robust scale is used
instead: a value is an outlier if it exceeds median + h·1.4826·MAD (the median absolute
deviation, scaled to a Gaussian's σ), h = 3. Each threshold is then the highest value left,
as in the paper.
"""

from __future__ import annotations

import json
import math
import os
import reprlib
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Dict, Optional

import numpy as np

from ..errors import FileError, InvalidArgumentError, ParseError
from . import _fits
from . import _rotations as rot
from .demonstration import Demonstration
from .values import instantaneous_values, local_rates, smooth_poses

__all__ = ["Calibration", "CalibrationError", "calibrate", "default_calibration", "robust_max", "moving_rate", "OUTLIER_WEIGHT"]

OUTLIER_WEIGHT = 3.0  # h: outliers beyond median + h·MAD-σ
DEFAULT_WINDOW_S = 0.2  # local fit window: ~5 Hz, the band of deliberate hand motion
# A template motion must stand out of the other templates' noise ceiling by this factor in
# its values (values are squared rates: a factor 4 is twice the speed).
SEPARATION = 4.0
_DEFAULT_FILE = os.path.join(os.path.dirname(__file__), "default_calibration.json")


class CalibrationError(InvalidArgumentError):
    """Template motions that cannot give usable thresholds. ``.template`` names which."""

    template: Optional[str] = None

    def __init__(self, message: str, template: Optional[str] = None) -> None:
        super().__init__(message)
        self.template = template

    def __reduce__(self):
        return (type(self), (str(self), self.template))


def robust_max(values: np.ndarray, h: float = OUTLIER_WEIGHT) -> float:
    """The highest value after removing outliers above median + h·1.4826·MAD."""
    v = np.asarray(values, float)
    med = float(np.median(v))
    mad = 1.4826 * float(np.median(np.abs(v - med)))
    kept = v[v <= med + h * mad] if mad > 0 else v[v <= med]
    return float(kept.max())


def _longest_run(mask: np.ndarray) -> int:
    best = run = 0
    for m in mask:
        run = run + 1 if m else 0
        best = max(best, run)
    return best


def _short(x: Any) -> str:
    """A value for an error message: a few levels and elements of it (a hostile file's value
    may be a list of a million elements, or nested a thousand deep)."""
    return reprlib.repr(x)


def read_json(path: str) -> Any:
    """A JSON file's content; a FileError or ParseError naming the file otherwise."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise FileError(f"{path}: cannot read ({e.strerror or e})", path) from None
    except (ValueError, RecursionError) as e:  # not JSON, not UTF-8, an integer of 5000 digits, nested too deep
        raise ParseError(f"{path}: not JSON ({e})", path, "json") from None


@dataclass
class Calibration:
    """The thresholds (values per unit time; see multiskill.imitation.values).

    ``length_scale_m``: L, metres per radian. ``tau_s``, ``tau_r``, ``tau_t``: stationary,
    rotational, translational thresholds (rad²/s²). ``tau_rfit`` (rad) and ``tau_tfit`` (m):
    axis and line fit tolerances. ``rbuf_s``, ``tbuf_s``: outlier buffers (seconds).
    ``rot_per_trans``: the largest (ρ − τ_r)/τ of the translation template while it moves (how
    much rotation beyond the noise a translation may carry, per unit of it; 0 for a template
    whose rotation is only noise); ``trans_per_rot``: likewise (τ − τ_t)/ρ of the
    rotation template. ``tau_r_fine``, ``tau_t_fine``: τ_r and τ_t for half the window (made and
    read, no longer used: holds are not grown). ``window_s``: the local fit window. ``pace_rad_s``: the templates' pace, the
    median rate (rad/s, translations in units of L) of their moving frames: a demonstration's
    own pace against it is its time scale (``at_time_scale``); 0 in files made before it,
    and then no time scale is applied. ``update_hz``: the templates' tracker updates per second
    (the ceilings are the noise of a rate, which falls with the updates a window holds); 0 when
    unknown. ``origin``: how it was made.
    """

    length_scale_m: float
    tau_s: float
    tau_r: float
    tau_t: float
    tau_rfit: float
    tau_tfit: float
    rbuf_s: float
    tbuf_s: float
    rot_per_trans: float = 0.0
    trans_per_rot: float = 0.0
    tau_r_fine: float = 0.0
    tau_t_fine: float = 0.0
    window_s: float = DEFAULT_WINDOW_S
    pace_rad_s: float = 0.0
    update_hz: float = 0.0
    origin: str = ""

    def at_time_scale(self, scale: float, update_hz: Optional[float] = None) -> "Calibration":
        """The calibration for motions ``scale`` times slower than the templates, tracked at
        ``update_hz``. Windows and buffers are times (× scale). A value's ceiling is the larger
        of two: the templates' stillness at that pace (values are squared rates: ÷ scale²), and
        the templates' tracker noise over the scaled window at the demonstration's updates (a
        rate's variance goes as 1 / (updates per second × window³): × (the templates'
        update_hz / update_hz) / scale³), so that a rate counts as motion only above both the
        stillness the templates showed and the noise of fewer updates than they had. Both
        follow a recording played k times slower (its tracker k times slower too) exactly:
        ÷ k², as its values do. Without ``update_hz`` (or the templates' in the file), the
        first alone. L, the fit tolerances and the ratios have no time in them."""
        k = float(scale)
        noise = 1.0 / k ** 2
        if update_hz and self.update_hz > 0:
            noise = max(noise, (self.update_hz / float(update_hz)) / k ** 3)
        return replace(self, tau_s=self.tau_s * noise, tau_r=self.tau_r * noise, tau_t=self.tau_t * noise,
                       tau_r_fine=self.tau_r_fine * noise, tau_t_fine=self.tau_t_fine * noise,
                       rbuf_s=self.rbuf_s * k, tbuf_s=self.tbuf_s * k, window_s=self.window_s * k)

    @property
    def basic_buffer_s(self) -> float:
        return max(self.rbuf_s, self.tbuf_s)

    def to_dict(self) -> Dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Dict[str, Any], where: str = "calibration") -> "Calibration":
        if not isinstance(d, dict):
            raise ParseError(f"{where}: a calibration is a JSON object", None, "calibration")
        out = {}
        for name in ("length_scale_m", "tau_s", "tau_r", "tau_t", "tau_rfit", "tau_tfit", "rbuf_s", "tbuf_s", "rot_per_trans", "trans_per_rot", "tau_r_fine", "tau_t_fine", "window_s"):
            if name not in d:
                raise ParseError(f"{where}: missing field {name!r}", None, name)
            x = d[name]
            may_be_zero = name in ("rot_per_trans", "trans_per_rot")  # templates with no wobble
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0 or (x == 0 and not may_be_zero):
                raise ParseError(f"{where}: {name} must be a {'non-negative' if may_be_zero else 'positive'} number, got {_short(x)}", None, name)
            out[name] = float(x)
        for name in ("pace_rad_s", "update_hz"):  # optional: files made before them have none
            x = d.get(name, 0.0)
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0:
                raise ParseError(f"{where}: {name} must be a non-negative number, got {_short(x)}", None, name)
            out[name] = float(x)
        out["origin"] = str(d.get("origin", ""))
        return cls(**out)

    def save(self, path) -> None:
        with open(path, "w", encoding="utf-8") as f:
            json.dump(self.to_dict(), f, indent=2)
            f.write("\n")

    @classmethod
    def load(cls, path) -> "Calibration":
        path = os.fspath(path)
        d = read_json(path)
        if isinstance(d, dict) and isinstance(d.get("calibration"), dict):  # a segments file
            d = d["calibration"]
        try:
            return cls.from_dict(d, path)
        except ParseError as e:
            raise ParseError(str(e), path, e.field) from None


def calibrate(stationary: Demonstration, rotation: Demonstration, translation: Demonstration,
              window_s: float = DEFAULT_WINDOW_S, h: float = OUTLIER_WEIGHT, origin: str = "") -> Calibration:
    """Thresholds from a stationary template, a rotation about one axis without translation,
    and a translation along one line without rotation. Raises :class:`CalibrationError`
    when a template is too short, too noisy or not the motion it should be."""
    for name, d in (("stationary", stationary), ("rotation", rotation), ("translation", translation)):
        if not isinstance(d, Demonstration):
            raise InvalidArgumentError(f"calibrate: {name}= must be a Demonstration, got {type(d).__name__}")
        if d.duration < 4 * window_s:
            raise CalibrationError(f"calibrate: the {name} template lasts {d.duration:.2f} s; at least {4 * window_s:.2f} s is needed", name)
    # L from the templates' typical rates: a metre at the translation template's speed counts
    # as much as a radian at the rotation template's angular speed.
    v_tr, _ = local_rates(translation, window_s)
    _, w_rot = local_rates(rotation, window_s)
    speed = float(np.median(np.linalg.norm(v_tr, axis=1)))
    turn = float(np.median(np.linalg.norm(w_rot, axis=1)))
    if not speed > 0:
        raise CalibrationError("calibrate: the translation template does not move", "translation")
    if not turn > 0:
        raise CalibrationError("calibrate: the rotation template does not turn", "rotation")
    L = speed / turn
    vs = instantaneous_values(stationary, L, window_s)
    vr = instantaneous_values(rotation, L, window_s)
    vt = instantaneous_values(translation, L, window_s)
    tau_s = robust_max(vs.stationary, h)
    tau_t = robust_max(vr.translational, h)
    tau_r = robust_max(vt.rotational, h)
    # each motion must stand out of the noise the others set the thresholds from
    if np.median(vr.rotational) < SEPARATION * max(tau_r, tau_s):
        raise CalibrationError(
            f"calibrate: the rotation template turns at a median {math.degrees(turn):.1f}°/s, within the noise of the others "
            f"(its rotational value {np.median(vr.rotational):.3g} < {SEPARATION:g}× the threshold {max(tau_r, tau_s):.3g}): "
            "too noisy, or it does not rotate", "rotation")
    if np.median(vt.translational) < SEPARATION * max(tau_t, tau_s):
        raise CalibrationError(
            f"calibrate: the translation template moves at a median {speed * 1000:.0f} mm/s, within the noise of the others "
            f"(its translational value {np.median(vt.translational):.3g} < {SEPARATION:g}× the threshold {max(tau_t, tau_s):.3g}): "
            "too noisy, or it does not translate", "translation")
    if np.median(vs.stationary) * SEPARATION > min(np.median(vr.stationary), np.median(vt.stationary)):
        raise CalibrationError("calibrate: the stationary template moves as much as the motion templates: it is not stationary", "stationary")
    if np.median(vr.translational) > tau_t or np.median(vr.translational) * SEPARATION > np.median(vt.translational):
        raise CalibrationError("calibrate: the rotation template translates (its hand position is not held)", "rotation")
    if np.median(vt.rotational) * SEPARATION > np.median(vr.rotational):
        raise CalibrationError("calibrate: the translation template rotates (its orientation is not held)", "translation")
    # how much of the other motion each motion carries, relative to itself (per unit of it,
    # so a faster or slower motion carries as much): from the moving frames of the templates
    moving_t = vt.translational > SEPARATION * tau_t
    moving_r = vr.rotational > SEPARATION * tau_r
    # (beyond the noise ceiling: a template's other motion that is only the tracker's noise
    # grows with nothing, and a ratio of noise to a slow stretch of the motion would let a
    # fast motion carry a real rotation or translation as "wobble")
    rot_per_trans = robust_max(np.maximum(vt.rotational[moving_t] - tau_r, 0.0) / vt.translational[moving_t], h)
    trans_per_rot = robust_max(np.maximum(vr.translational[moving_r] - tau_t, 0.0) / vr.rotational[moving_r], h)
    # fit tolerances: the rotation about one axis and the line, outliers removed
    _, rq = smooth_poses(rotation, window_s)
    tp, _ = smooth_poses(translation, window_s)
    rv = rot.to_rotvec(rot.multiply(rq, rot.conjugate(rq[0])[None, :]))
    total_angle = float(np.linalg.norm(rv, axis=1).max())
    if total_angle < math.radians(20):
        raise CalibrationError(f"calibrate: the rotation template turns {math.degrees(total_angle):.1f}° in all; at least 20° is needed to fit an axis", "rotation")
    _, rres = _fits.fit_axis(rv)
    tau_rfit = robust_max(rres, h)
    _, tdir, tres = _fits.fit_line(tp)
    tau_tfit = robust_max(tres, h)
    extent = float(np.ptp(tp @ tdir))
    if tau_tfit * 10 > extent:
        raise CalibrationError(f"calibrate: the translation template is not a line: points {tau_tfit * 1000:.1f} mm off its fitted line over {extent * 1000:.0f} mm", "translation")
    if tau_rfit * 10 > total_angle:
        raise CalibrationError(f"calibrate: the rotation template is not about one axis: {math.degrees(tau_rfit):.1f}° off its fitted axis over {math.degrees(total_angle):.0f}°", "rotation")
    # buffers: the longest run of consecutive outliers in the templates,
    f = rotation.rate_hz
    sbuf = max(_longest_run(vt.rotational > tau_r), _longest_run(vr.translational > tau_t), _longest_run(vs.stationary > tau_s))
    # at least the fit window: one aberrant sample moves every value whose window holds it
    rbuf = max(max(_longest_run(rres > tau_rfit), sbuf) / f, window_s)
    tbuf = max(max(_longest_run(tres > tau_tfit), sbuf) / translation.rate_hz, window_s)
    # the same ceilings for half the window: a hold's ends are placed with them
    tau_t_fine = robust_max(instantaneous_values(rotation, L, window_s / 2).translational, h)
    tau_r_fine = robust_max(instantaneous_values(translation, L, window_s / 2).rotational, h)
    # the templates' pace: the median rate of their moving frames, both templates pooled (by
    # L's definition the two motions have the same median rate)
    pace = float(np.median(np.concatenate([moving_rate(vr, tau_s), moving_rate(vt, tau_s)])))
    return Calibration(L, tau_s, tau_r, tau_t, tau_rfit, tau_tfit, rbuf, tbuf, rot_per_trans, trans_per_rot,
                       tau_r_fine, tau_t_fine, window_s, pace_rad_s=pace,
                       update_hz=float(np.median([d.update_hz for d in (stationary, rotation, translation)])), origin=origin)


def moving_rate(values, tau_s: float) -> np.ndarray:
    """The rate (rad/s; a translation in units of L) of the frames that clearly move: a
    stationary value SEPARATION times above its noise ceiling. σ = 2(ω² + (v/L)²)."""
    s = values.stationary
    return np.sqrt(0.5 * s[s > SEPARATION * tau_s])


def default_calibration() -> Calibration:
    """The shipped calibration (made by ``python -m multiskill.imitation._make_default``
    from synthetic templates with the tracker noise of the benchmark: docs/imitation.md)."""
    return Calibration.load(_DEFAULT_FILE)
