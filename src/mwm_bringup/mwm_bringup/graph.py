"""The emulator's node graph as data: one description for the launch file and for `mwm-graph`.

``graph_nodes(GraphConfig(...))`` returns the nodes of one machine (plant, controller or CAN
bridge, scenario driver, recorder, the user-space CAN hub with ``can_hub``, the Foxglove
WebSocket server with ``foxglove``) with their
parameters and, in a namespace, the remapping of
``/clock`` to the namespace's own clock (``remappings``); ``launch/mwm_graph.launch.py`` turns
them into launch_ros ``Node`` actions for ``ros2 launch``, and :mod:`mwm_bringup.run` starts the
very same list as processes where ros2launch is not installed. No ROS import here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from mwm_common.schema import Param
from mwm_foxglove.params import SCHEMA as FOXGLOVE_SCHEMA

DRIVE_MODES = ("normal", "optimal")
CONTROLLERS = ("node", "can", "loop")
NO_SCENARIO = ("", "none")  # no driver: '' (as before) or 'none' (ros2launch rejects '')
HUB_NODE = "can_hub"
# compose: plant, controller and driver in one process (mwm_bringup.compose), under this name
COMPOSED = "composition"
COMPOSED_NODES = ("plant_node", "controller_node", "driver_node")
# --controller loop: controller_node's command goes to this topic, a bridge in mirror mode puts
# it on the bus (TSC1/HCMD1/HCMD2/TC1) and the bridge in ECU mode turns it back into the
# plant's actuator_command
LOOP_COMMAND_TOPIC = "ecu/actuator_command"
# the mirror bridge emulates no engine, transmission or cab of its own: other addresses and
# NAMEs than the ECU-mode bridge's, so that the two never contend for an address
LOOP_MIRROR_PARAMETERS: dict[str, Any] = {
    "mode": "mirror",
    "engine_address": 0x80,
    "transmission_address": 0x83,
    "cab_address": -1,
    "engine_name": "0x000000000001A080",
    "transmission_name": "0x000003000001A083",
    "forward_operator_input": False,
}


# --- Foxglove live view: foxglove_node's port parameter, its default and range (one place) ---
FOXGLOVE_NODE = FOXGLOVE_SCHEMA.node_name
FOXGLOVE_PORT: int = FOXGLOVE_SCHEMA["foxglove_port"].default


def _port_problem(param: Param, port: Any, what: str) -> str:
    """'' when ``port`` is a value of the port parameter ``param``, else one line naming
    ``what`` (an option, or the launch file's ``KEY:=``) and what is allowed."""
    try:
        param.check(port)
    except ValueError:
        sep = "" if what.endswith("=") else " "  # the launch file's foxglove_port:=N
        return f"{what}{sep}{port!r}: must be {param.allowed()} ({param.doc})"
    return ""


def foxglove_port_problem(port: Any, what: str = "foxglove_port") -> str:
    """'' when ``port`` is a port foxglove_node takes, else one line naming ``what``."""
    return _port_problem(FOXGLOVE_SCHEMA["foxglove_port"], port, what)


# --- the live control desk (mwm_desk) ---
# desk_node's name and its desk_port parameter: mwm_desk depends on mwm_bringup (health), so
# they cannot be read from its schema here; src/mwm_desk/test/test_graph_desk.py keeps them
# equal to mwm_desk.params
DESK_NODE = "desk_node"
DESK_PORT_PARAM = Param("desk_port", 8080, "the desk's TCP port", "", 1, 65535)
DESK_PORT: int = DESK_PORT_PARAM.default


def desk_port_problem(port: Any, what: str = "desk_port") -> str:
    """'' when ``port`` is a port desk_node takes, else one line naming ``what``."""
    return _port_problem(DESK_PORT_PARAM, port, what)


DESK_LOCKSTEP = (
    "the desk drives the machine in real time (a person cannot follow the lockstep's machine "
    "time): add --real-time (lockstep:=false)"
)
DESK_DRIVER = (
    "the desk replaces the scenario driver (both would command operator_input): drop the "
    "scenario (--scenario none, scenario:=none)"
)

_NS_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def namespace_problem(namespace: str, what: str = "namespace") -> str:
    """'' when ``namespace`` is a ROS namespace a graph can run in ('' or '/': the root), else
    one line naming it and the rule: absolute, '/'-separated names of letters, digits and '_'
    (not starting with a digit), no '//', no trailing '/'. mwm-graph, mwm-fault and the launch
    file check it before a node starts (rcl would refuse it in every node, or rclpy with a
    traceback)."""
    if namespace in ("", "/"):
        return ""
    tokens = namespace.split("/")
    if tokens[0] == "" and namespace[1:] and all(_NS_TOKEN.fullmatch(t) for t in tokens[1:]):
        return ""
    rule = (
        "must be '/' and names of letters, digits and '_' (not starting with a digit) joined by "
        "'/', e.g. /m2 or /site1/m2"
    )
    fixed = "/" + "/".join(t for t in tokens if t)
    if fixed != namespace and all(_NS_TOKEN.fullmatch(t) for t in fixed[1:].split("/")):
        first = "must start with '/'" if tokens[0] else "no '//' and no trailing '/'"
        return f"{what} {namespace!r}: {first}: did you mean {fixed!r}?"
    return f"{what} {namespace!r}: {rule}"


class LockstepRefused(ValueError):
    """An ECU on the bus (controller can / loop) with the deterministic lockstep."""


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    parameters: dict[str, Any] = field(default_factory=dict)
    param_files: tuple[str, ...] = ()  # ROS parameter files (--params-file), before parameters
    remaps: tuple[tuple[str, str], ...] = ()  # topic remappings of this node only
    args: tuple[str, ...] = ()  # plain arguments of a process that is no ROS node (the hub)
    ros: bool = True  # False: not a ROS node (no --ros-args)

    def ros_args(self, namespace: str) -> list[str]:
        """Command-line arguments of ``ros2 run package executable`` for this node."""
        if not self.ros:
            return list(self.args)
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        if namespace:
            args += ["-r", f"__ns:={namespace}"]
        for src, dst in [*remappings(namespace), *self.remaps]:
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
    if isinstance(v, str) and v:
        import yaml

        try:
            plain = isinstance(yaml.safe_load(v), str)
        except yaml.YAMLError:
            plain = False
        if not plain:  # '0x1A080' would reach the node as an integer, 'true' as a bool
            return "'" + v.replace("'", "''") + "'"
    return str(v)


@dataclass(frozen=True)
class GraphConfig:
    """What to run. Empty strings mean "the packaged default"."""

    namespace: str = ""
    scenario: str = "mode_b"  # '' or 'none' = no driver (operator input from elsewhere)
    drive_mode: str = ""  # '' = as the scenario says; else normal | optimal
    lockstep: bool = True  # deterministic sim time, as fast as the graph allows
    # node: controller_node; can: CAN bridge in ECU mode (an ECU on the bus drives); loop:
    # controller_node as an ECU on the bus (mirror bridge -> bus -> ECU-mode bridge)
    controller: str = "node"
    plant_params: str = ""
    controller_params: str = ""
    can_params: str = ""
    record: str = ""  # rosbag2 folder to record to; '' = no recording
    summary_file: str = ""  # the driver writes its summary JSON here
    # the bridges' bus (mwm_bringup.canbus.resolve_can_bus fills them in); ''/0 = the
    # bridge's own parameter (its file, else its default)
    can_interface: str = ""
    can_channel: str = ""
    can_bitrate: int = 0
    can_hub_port: int = 0  # > 0: start the user-space CAN hub on this loopback port
    # lockstep only: plant, controller and driver in one process with one executor
    compose: bool = False
    # --- Foxglove live view (mwm_foxglove): a WebSocket server node in its own process ---
    foxglove: bool = False
    foxglove_port: int = FOXGLOVE_PORT
    # --- the live control desk (mwm_desk): a web page that commands the machine ---
    desk: bool = False
    desk_port: int = DESK_PORT

    def __post_init__(self) -> None:
        problem = namespace_problem(self.namespace)
        if problem:
            raise ValueError(problem)
        problem = foxglove_port_problem(self.foxglove_port)
        if problem:
            raise ValueError(problem)
        problem = desk_port_problem(self.desk_port)
        if problem:
            raise ValueError(problem)
        if self.drive_mode not in ("", *DRIVE_MODES):
            raise ValueError(f"drive_mode must be normal or optimal, got {self.drive_mode!r}")
        if self.controller not in CONTROLLERS:
            raise ValueError(
                f"controller must be one of {', '.join(CONTROLLERS)}, got {self.controller!r}"
            )
        if self.on_bus and self.lockstep:
            raise LockstepRefused(
                f"controller {self.controller} (an ECU on the CAN bus) runs in real time only"
            )
        if self.desk and self.lockstep:
            raise ValueError(DESK_LOCKSTEP)
        if self.desk and self.driver:
            raise ValueError(DESK_DRIVER)
        if self.compose and not self.lockstep:
            raise ValueError(
                "compose runs the lockstep only (one process, one executor); in real time each "
                "node runs in its own process"
            )

    @property
    def on_bus(self) -> bool:
        """A CAN bridge in the graph (an ECU, or the built-in controller as one, on the bus)."""
        return self.controller in ("can", "loop")

    @property
    def driver(self) -> bool:
        """A scenario driver in the graph ('' and 'none' mean none)."""
        return self.scenario not in NO_SCENARIO


def bus_parameters(cfg: GraphConfig) -> dict[str, Any]:
    """The bridges' interface / channel / bitrate parameters set by the graph (after their
    parameter file, so they win)."""
    out: dict[str, Any] = {}
    if cfg.can_interface:
        out["interface"] = cfg.can_interface
    if cfg.can_channel:
        out["channel"] = cfg.can_channel
    if cfg.can_bitrate:
        out["bitrate"] = cfg.can_bitrate
    return out


def scenario_problem(name: str) -> str | None:
    """The one-line problem with a scenario name or file (None: it loads), checked before any
    node starts: ``--scenario: no scenario 'x' (a path, or one of: ...); 'none' runs without
    a driver``."""
    from mwm_cycles.cycles.scenario import ScenarioError, load_scenario

    try:
        load_scenario(name)
    except (ScenarioError, OSError, ValueError) as exc:
        return f"--scenario: {' '.join(str(exc).split())}; 'none' runs without a driver"
    return None


def hub_url(port: int) -> str:
    """The python-can 'remote' channel of the hub on ``port``."""
    return f"ws://127.0.0.1:{port}/"


def graph_nodes(cfg: GraphConfig) -> list[NodeSpec]:
    sim = {"use_sim_time": True} if cfg.lockstep else {}
    subscribers = 1 + (1 if cfg.driver else 0) + (1 if cfg.record else 0)
    plant: dict[str, Any] = {"lockstep": cfg.lockstep}
    if cfg.lockstep:
        plant.update(lockstep_min_subscribers=subscribers, lockstep_wait_environment=cfg.driver)
    if cfg.plant_params:
        plant["params_file"] = cfg.plant_params
    nodes = []
    if cfg.can_hub_port:
        args = ("--port", str(cfg.can_hub_port))
        nodes.append(NodeSpec("mwm_can_bridge", "can_hub", HUB_NODE, args=args, ros=False))
    nodes.append(NodeSpec("mwm_plant", "plant_node", "plant_node", plant))
    if cfg.controller in ("node", "loop"):
        ctl: dict[str, Any] = {
            **sim,
            "lockstep": cfg.lockstep,
            "lockstep_wait_operator": cfg.driver,
        }
        if cfg.controller_params:
            ctl["params_file"] = cfg.controller_params
        remaps = (("actuator_command", LOOP_COMMAND_TOPIC),) if cfg.controller == "loop" else ()
        nodes.append(
            NodeSpec("mwm_hst_controller", "controller_node", "controller_node", ctl, remaps=remaps)
        )
    if cfg.on_bus:
        files = (cfg.can_params,) if cfg.can_params else ()
        bus = bus_parameters(cfg)
        nodes.append(
            NodeSpec(
                "mwm_can_bridge",
                "can_bridge_node",
                "can_bridge_node",
                {"mode": "ecu", **bus},
                files,
            )
        )
        if cfg.controller == "loop":
            nodes.append(
                NodeSpec(
                    "mwm_can_bridge",
                    "can_bridge_node",
                    "can_bridge_mirror",
                    {**LOOP_MIRROR_PARAMETERS, **bus},
                    files,
                    remaps=(("actuator_command", LOOP_COMMAND_TOPIC),),
                )
            )
    if cfg.driver:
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
    if cfg.foxglove:  # Foxglove live view: its own process, never the plant's
        fox = {"foxglove_port": cfg.foxglove_port}
        nodes.append(NodeSpec("mwm_foxglove", FOXGLOVE_NODE, FOXGLOVE_NODE, fox))
    if cfg.desk:
        desk: dict[str, Any] = {"desk_port": cfg.desk_port}
        if cfg.plant_params:
            desk["plant_params"] = cfg.plant_params
        nodes.append(NodeSpec("mwm_desk", DESK_NODE, DESK_NODE, desk))
    return composed(nodes, cfg.namespace) if cfg.compose else nodes


def composed(nodes: list[NodeSpec], namespace: str) -> list[NodeSpec]:
    """The plant, controller and driver of ``nodes`` as one `COMPOSED` process
    (``mwm_bringup/composition --node PKG/EXE --ros-args ...``, each with its own arguments),
    in the place of the plant; the other nodes as they are."""
    inner = [s for s in nodes if s.name in COMPOSED_NODES]
    args: list[str] = []
    for s in inner:
        args += ["--node", f"{s.package}/{s.executable}", *s.ros_args(namespace)]
    spec = NodeSpec("mwm_bringup", COMPOSED, COMPOSED, args=tuple(args), ros=False)
    out = [s for s in nodes if s.name not in COMPOSED_NODES]
    at = next((i for i, s in enumerate(nodes) if s.name == "plant_node"), 0)
    out.insert(min(at, len(out)), spec)
    return out
