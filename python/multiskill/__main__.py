"""``python -m multiskill``: the command line (see :mod:`multiskill.cli`)."""

import sys

from .cli import main

sys.exit(main())
