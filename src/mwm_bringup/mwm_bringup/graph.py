"""The emulator's node graph as data: one description for the launch file and for `mwm-graph`.

``graph_nodes(GraphConfig(...))`` returns the nodes of one machine (plant, controller or CAN
bridge, scenario driver, recorder) with their parameters and, in a namespace, the remapping of
``/clock`` to the namespace's own clock (``remappings``); ``launch/mwm_graph.launch.py`` turns
them into launch_ros ``Node`` actions for ``ros2 launch``, and :mod:`mwm_bringup.run` starts the
very same list as processes where ros2launch is not installed. No ROS import here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

DRIVE_MODES = ("normal", "optimal")


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    parameters: dict[str, Any] = field(default_factory=dict)
    param_files: tuple[str, ...] = ()  # ROS parameter files (--params-file), before parameters

    def ros_args(self, namespace: str) -> list[str]:
        """Command-line arguments of ``ros2 run package executable`` for this node."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        if namespace:
            args += ["-r", f"__ns:={namespace}"]
        for src, dst in remappings(namespace):
            args += ["-r", f"{src}:={dst}"]
        for f in self.param_files:
            args += ["--params-file", f]
        for k, v in self.parameters.items():
            args += ["-p", f"{k}:={_param_literal(v)}"]
        return args


def clock_topic(namespace: str) -> str:
    """The clock of one machine's graph: ``/clock`` at the root, ``<namespace>/clock`` in a
    namespace, so that lockstep machines in two namespaces of one domain keep their own clocks
    (plant_node publishes it, every node with use_sim_time follows it)."""
    return f"{namespace.rstrip('/')}/clock" if namespace.strip("/") else "/clock"


def remappings(namespace: str) -> list[tuple[str, str]]:
    """Topic remappings of every node of a graph in ``namespace`` (the launch file's and
    mwm-graph's): ``/clock`` to the namespace's clock. rclpy's TimeSource subscribes ``/clock``
    through the node, so the remapping moves the sim-time clock of the node as well."""
    clock = clock_topic(namespace)
    return [] if clock == "/clock" else [("/clock", clock)]


def _param_literal(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


@dataclass(frozen=True)
class GraphConfig:
    """What to run. Empty strings mean "the packaged default"."""

    namespace: str = ""
    scenario: str = "mode_b"  # '' = no driver (operator input from elsewhere)
    drive_mode: str = ""  # '' = as the scenario says; else normal | optimal
    lockstep: bool = True  # deterministic sim time, as fast as the graph allows
    controller: str = "node"  # node | can (CAN bridge in ECU mode: an ECU on the bus drives)
    plant_params: str = ""
    controller_params: str = ""
    can_params: str = ""
    record: str = ""  # rosbag2 folder to record to; '' = no recording
    summary_file: str = ""  # the driver writes its summary JSON here

    def __post_init__(self) -> None:
        if self.drive_mode not in ("", *DRIVE_MODES):
            raise ValueError(f"drive_mode must be normal or optimal, got {self.drive_mode!r}")
        if self.controller not in ("node", "can"):
            raise ValueError(f"controller must be 'node' or 'can', got {self.controller!r}")
        if self.controller == "can" and self.lockstep:
            raise ValueError("the CAN bridge runs in real time only: use lockstep=false")


def graph_nodes(cfg: GraphConfig) -> list[NodeSpec]:
    sim = {"use_sim_time": True} if cfg.lockstep else {}
    subscribers = 1 + (1 if cfg.scenario else 0) + (1 if cfg.record else 0)
    plant: dict[str, Any] = {"lockstep": cfg.lockstep}
    if cfg.lockstep:
        plant.update(
            lockstep_min_subscribers=subscribers, lockstep_wait_environment=bool(cfg.scenario)
        )
    if cfg.plant_params:
        plant["params_file"] = cfg.plant_params
    nodes = [NodeSpec("mwm_plant", "plant_node", "plant_node", plant)]
    if cfg.controller == "node":
        ctl: dict[str, Any] = {
            **sim,
            "lockstep": cfg.lockstep,
            "lockstep_wait_operator": bool(cfg.scenario),
        }
        if cfg.controller_params:
            ctl["params_file"] = cfg.controller_params
        nodes.append(NodeSpec("mwm_hst_controller", "controller_node", "controller_node", ctl))
    else:
        files = (cfg.can_params,) if cfg.can_params else ()
        nodes.append(
            NodeSpec("mwm_can_bridge", "can_bridge_node", "can_bridge_node", {"mode": "ecu"}, files)
        )
    if cfg.scenario:
        drv: dict[str, Any] = {**sim, "scenario": cfg.scenario, "lockstep": cfg.lockstep}
        if cfg.drive_mode:
            drv["drive_mode"] = cfg.drive_mode
        if cfg.summary_file:
            drv["summary_file"] = cfg.summary_file
        nodes.append(NodeSpec("mwm_cycles", "driver_node", "driver_node", drv))
    if cfg.record:
        nodes.append(
            NodeSpec("mwm_bringup", "recorder_node", "recorder_node", {**sim, "output": cfg.record})
        )
    return nodes
