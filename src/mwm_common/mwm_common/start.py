"""The executable of every console script: nodes and tools (no ROS here).

A package's setup.cfg names each executable twice: as ``mwm_common.start:main`` under
``console_scripts`` (what ``ros2 run PKG NAME`` and ``ros2 launch`` start is ``lib/PKG/NAME``)
and with its real function under ``mwm_common.nodes`` (a node) or ``mwm_common.tools`` (a
command-line tool)::

    [options.entry_points]
    console_scripts =
        plant_node = mwm_common.start:main
        mwm-hst-design = mwm_common.start:main
    mwm_common.nodes =
        plant_node = mwm_plant.plant_node:main
    mwm_common.tools =
        mwm-hst-design = mwm_plant.physics.design:main

`main` finds the entry point of the executable's name. For a node it installs the SIGINT/SIGTERM
handlers of `mwm_common.shutdown` before anything heavy is imported (rclpy, numpy, numba: up to
2 s), so that a signal from the first instant on is a clean stop. A tool runs through
`mwm_common.cli.run_tool`: a reader of its output that leaves (``| head``) ends it quietly, a
`UserError` is one line with exit 2, Ctrl-C no traceback. Both: no traceback when stdout's reader
left.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .shutdown import install_stop_handlers, restore_default_signals, stop_requested

NODES_GROUP = "mwm_common.nodes"
TOOLS_GROUP = "mwm_common.tools"


def main() -> int:
    install_stop_handlers()  # first: a node's SIGTERM from now on is a clean stop
    name = Path(sys.argv[0]).name
    from importlib.metadata import entry_points

    from .cli import run_tool

    tools = list(entry_points(group=TOOLS_GROUP, name=name))
    if tools:
        restore_default_signals()  # a tool: Ctrl-C interrupts it, SIGTERM ends it
        sig = stop_requested()
        if sig is not None:  # it came while the entry point was looked up
            return 128 + sig
        return run_tool(name, tools[0].load())
    found = list(entry_points(group=NODES_GROUP, name=name))
    if not found:
        print(
            f"{name}: not a node executable (no {NODES_GROUP} entry point) nor a tool "
            f"(no {TOOLS_GROUP} entry point)",
            file=sys.stderr,
        )
        return 2
    # for a node run_tool only keeps what it prints on stdout quiet when the reader left
    # (plant_node --help | head); its user errors and signals are run_node's; profiled with
    # MWM_PROFILE_DIR set (mwm_common.profiling), imports included
    from .profiling import run_profiled

    return run_profiled(name, lambda: run_tool(name, found[0].load()))
