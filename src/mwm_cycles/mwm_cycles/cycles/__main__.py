"""`python -m mwm_cycles.cycles ...` = `mwm-sim ...`."""

import sys

from .cli import main

if __name__ == "__main__":  # guard: the process pool (spawn) imports this module again
    sys.exit(main())
