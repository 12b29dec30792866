"""Make the shipped default calibration: ``python -m multiskill.imitation._make_default``.

Templates: the synthetic tracker of multiskill.imitation.synthetic (2 mm per coordinate,
1° per rotation-vector component, sample-and-hold at 20-40 Hz written at 60 Hz), 3 s each,
seed 0: a stationary hold, a back-and-forth rotation about one axis through the hand, a
back-and-forth translation along one line. Synthetic rather than recorded because no
recording here has labelled template motions, and the benchmark's noise is then the noise
the thresholds are made for (a quieter real tracker only gains margin).
"""

import os

from .calibration import _DEFAULT_FILE, calibrate
from .synthetic import template_motion


def make(seed: int = 0):
    return calibrate(template_motion("stationary", seed), template_motion("rotation", seed + 1), template_motion("translation", seed + 2),
                     origin=f"synthetic templates (multiskill.imitation._make_default, seed {seed}): 2 mm, 1° noise, sample-and-hold 20-40 Hz")


if __name__ == "__main__":
    cal = make()
    cal.save(_DEFAULT_FILE)
    print(f"wrote {os.path.relpath(_DEFAULT_FILE)}: {cal.to_dict()}")
