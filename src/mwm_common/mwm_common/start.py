"""The executable of every node: the stop handlers first, then the node's module (no ROS here).

A node package's setup.cfg names each node's executable twice::

    [options.entry_points]
    console_scripts =
        plant_node = mwm_common.start:main
    mwm_common.nodes =
        plant_node = mwm_plant.plant_node:main

`main` installs the SIGINT/SIGTERM handlers of `mwm_common.shutdown` before anything heavy is
imported (rclpy, numpy, numba: up to 2 s), so that a signal from the first instant on is a
clean stop, then runs the ``mwm_common.nodes`` entry point of the executable's name (what
``ros2 run PKG NAME`` and ``ros2 launch`` start is ``lib/PKG/NAME``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .shutdown import install_stop_handlers

NODES_GROUP = "mwm_common.nodes"


def main() -> int:
    install_stop_handlers()
    from importlib.metadata import entry_points

    name = Path(sys.argv[0]).name
    found = list(entry_points(group=NODES_GROUP, name=name))
    if not found:
        print(f"{name}: not a node executable (no {NODES_GROUP} entry point)", file=sys.stderr)
        return 2
    code = found[0].load()()
    return code if isinstance(code, int) else 0
