"""`composition`: the nodes of one machine in ONE process, spun by one executor.

    ros2 run mwm_bringup composition [--executor events|single]
        --node mwm_plant/plant_node --ros-args -p lockstep:=true ...
        --node mwm_hst_controller/controller_node --ros-args -p lockstep:=true ...
        --node mwm_cycles/driver_node --ros-args -p scenario:=mode_b ...

What ``ros2 component`` does for C++ nodes, for the Python node classes of this project:
each ``--node PACKAGE/EXECUTABLE`` builds that executable's node class (`COMPONENTS`) with the
ROS arguments that follow it as its own (``cli_args``: remappings, ``-p``, ``--params-file``;
the process's global arguments do not apply), in the order given, and one executor spins them
all. The nodes are the same classes ``ros2 run`` starts alone, with the same parameters, topics
and lockstep contract, so a lockstep run gives the same machine to the last bit; the messages
between them stay in the process (Fast DDS delivers within a participant without a transport)
and no process waits for another to be scheduled. ``mwm-graph --compose`` starts the plant,
controller and driver of a lockstep graph this way (``mwm_bringup.graph``).

``--executor events`` (default): rclpy's EventsExecutor (``rclpy.experimental``), which
dispatches from C++ instead of rebuilding a wait set in Python for every callback. It passes no
message info to a callback, so the nodes' loss counters (``mwm_common.node_main.counting``)
count received messages only here; ``--executor single``: rclpy's SingleThreadedExecutor,
loss counting as in separate processes.

With a driver among the nodes the process runs until the driver's cycle is done and exits
with the driver's code (``driver_node.spin``); without, until a node ends it (plant_node's
``lockstep_duration_s``) or a stop signal. Errors as every node: a bad parameter of any node is
one line ``composition: <node>: <what>`` and exit code 2, before any node spins.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from mwm_common.errors import UserError

NAME = "composition"
EXECUTORS = ("events", "single")
# PACKAGE/EXECUTABLE -> the module and class of its node
COMPONENTS: dict[str, tuple[str, str]] = {
    "mwm_plant/plant_node": ("mwm_plant.plant_node", "PlantNode"),
    "mwm_hst_controller/controller_node": ("mwm_hst_controller.controller_node", "ControllerNode"),
    "mwm_cycles/driver_node": ("mwm_cycles.driver_node", "DriverNode"),
}
USAGE = (
    "usage: composition [--executor events|single] --node PACKAGE/EXECUTABLE [--ros-args ...] "
    "[--node ...]"
)


@dataclass(frozen=True)
class Component:
    target: str  # PACKAGE/EXECUTABLE
    args: tuple[str, ...]  # its own ROS arguments (from --ros-args on)

    @property
    def node_name(self) -> str:
        """Its node's name: a ``-r __node:=NAME`` among its arguments, else the executable."""
        a = self.args
        for i in range(len(a) - 1):
            if a[i] == "-r" and a[i + 1].startswith("__node:="):
                return a[i + 1].split(":=", 1)[1]
        return self.target.split("/", 1)[1]


def parse(argv: list[str]) -> tuple[str, list[Component]]:
    """``[--executor E] --node T [ARGS...] ...`` -> (executor, components); UserError naming
    the argument and what is allowed."""
    executor = EXECUTORS[0]
    i = 0
    while i < len(argv) and argv[i] != "--node":
        if argv[i] == "--executor" and i + 1 < len(argv):
            executor = argv[i + 1]
            if executor not in EXECUTORS:
                raise UserError(f"--executor {executor!r}: must be one of {', '.join(EXECUTORS)}")
            i += 2
            continue
        raise UserError(f"unexpected argument {argv[i]!r}; {USAGE}")
    comps: list[Component] = []
    while i < len(argv):
        if i + 1 >= len(argv) or argv[i + 1].startswith("-"):
            raise UserError(f"--node needs PACKAGE/EXECUTABLE; {USAGE}")
        target = argv[i + 1]
        if target not in COMPONENTS:
            raise UserError(
                f"--node {target!r}: not a composable node; known: {', '.join(COMPONENTS)}"
            )
        j = i + 2
        while j < len(argv) and argv[j] != "--node":
            j += 1
        args = tuple(argv[i + 2 : j])
        if args and args[0] != "--ros-args":
            raise UserError(f"--node {target}: its arguments must start with --ros-args")
        comps.append(Component(target, args))
        i = j
    if not comps:
        raise UserError(f"no --node given; {USAGE}")
    names = [c.node_name for c in comps]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UserError(f"node name {twice[0]!r} given twice (-r __node:=NAME to rename one)")
    return executor, comps


def node_class(target: str) -> Any:
    module, cls = COMPONENTS[target]
    return getattr(importlib.import_module(module), cls)


def main(args: list[str] | None = None) -> int:
    from mwm_common.node_main import (
        check_declared,
        one_line,
        params_file_errors,
        run_nodes,
        set_message_info,
        stopping,
    )

    argv = list(sys.argv[1:] if args is None else args)
    if "-h" in argv[:1] or "--help" in argv[:1]:
        print(__doc__.split("\n\n", 2)[1].strip("\n") + "\n\n" + USAGE)
        return 0
    try:
        executor_name, comps = parse(argv)
    except UserError as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    problem = params_file_errors(["", *argv])
    if problem is not None:
        print(f"{NAME}: {problem}", file=sys.stderr)
        return 2
    set_message_info(executor_name != "events")
    classes = [node_class(c.target) for c in comps]  # imported before rclpy.init

    def make_nodes() -> Iterator[Any]:
        from rclpy.exceptions import ParameterException

        for comp, cls in zip(comps, classes, strict=True):
            try:
                node = cls(cli_args=list(comp.args), use_global_arguments=False)
                check_declared(node)
            except (UserError, ValueError, OSError, ParameterException) as exc:
                # the node's own one-line error, naming the node of the process it is about
                raise UserError(f"{comp.node_name}: {one_line(exc)}") from None
            yield node

    def spin(nodes: list[Any]) -> None:
        import rclpy

        if executor_name == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor()
        else:
            executor = rclpy.executors.SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        from mwm_cycles.driver_node import DriverNode
        from mwm_cycles.driver_node import spin as spin_driver
        from mwm_plant.plant_node import PlantNode

        driver = next((n for n in nodes if isinstance(n, DriverNode)), None)
        plants = [n for n in nodes if isinstance(n, PlantNode)]
        try:
            if driver is not None:
                try:
                    spin_driver(driver, executor)
                except SystemExit:
                    if not driver.finished:  # the plant's lockstep_duration_s ended it first
                        print(
                            f"{NAME}: plant_node ended the lockstep (lockstep_duration_s) before "
                            "the driver's cycle was done",
                            file=sys.stderr,
                        )
                        raise SystemExit(1) from None
                    raise
            else:
                for plant in plants:  # its lockstep_duration_s ends the loop below, exit 0
                    plant.exit_when_done = False
                # not executor.spin(): the EventsExecutor's spin does not end when a signal
                # shuts the context down; spin_once returns at least every 0.1 s
                while not stopping() and not (plants and all(p.clock.done for p in plants)):
                    executor.spin_once(timeout_sec=0.1)
        finally:
            executor.shutdown()

    # rclpy.init gets no node argument: each node has its own (cli_args); no rclpy signal
    # handlers: a signal is booked, the spin loops end on it and the nodes are destroyed before
    # the context goes down (rclpy's handlers shut it down under the EventsExecutor, which
    # then runs a pending callback on it and logs that callback's error)
    return run_nodes(NAME, make_nodes, [NAME], spin, ros_signals=False)


if __name__ == "__main__":
    sys.exit(main())
