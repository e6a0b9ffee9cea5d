"""`python -m mwm_cycles.cycles ...` = `mwm-sim ...`."""

import sys

from .cli import main

sys.exit(main())
