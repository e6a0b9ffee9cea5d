"""`python -m mwm_cycles.cycles ...` = `mwm-sim ...`."""

import sys

from mwm_common.cli import run_tool

from .cli import main

if __name__ == "__main__":  # guard: the process pool (spawn) imports this module again
    sys.exit(run_tool("mwm-sim", main))
