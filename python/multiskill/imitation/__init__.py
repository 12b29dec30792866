"""Constraints learned from demonstrations (paper §4.3, DESIGN §9; docs/imitation.md).

    >>> import multiskill as ms
    >>> demo = ms.Demonstration.load("pour.csv")            # doctest: +SKIP
    >>> seg = ms.imitation.segment(demo)                    # doctest: +SKIP
    >>> seg.save("segments.json")                           # doctest: +SKIP
"""

from .calibration import Calibration, CalibrationError, calibrate, default_calibration
from .demonstration import DEFAULT_RATE_HZ, Demonstration
from .segmentation import FORMAT, TYPES, VERSION, Segment, Segmentation, segment
from .synthetic import GENERATED_TYPES, SyntheticDemo, synthetic, template_motion
from .values import InstantValues, instantaneous_values

__all__ = [
    "Demonstration", "DEFAULT_RATE_HZ",
    "Calibration", "CalibrationError", "calibrate", "default_calibration",
    "Segment", "Segmentation", "segment", "TYPES", "FORMAT", "VERSION",
    "synthetic", "SyntheticDemo", "GENERATED_TYPES", "template_motion",
    "InstantValues", "instantaneous_values",
]
