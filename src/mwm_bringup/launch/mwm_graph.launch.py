"""ros2 launch mwm_bringup mwm_graph.launch.py [scenario:=mode_b] [drive_mode:=optimal] ...

The emulator's node graph for one machine: plant_node, controller_node (or the CAN bridge in
ECU mode with controller:=can), the scenario driver and the recorder. The node list and every
parameter come from mwm_bringup.graph, the same description `mwm-graph` starts as processes.

Arguments: namespace, scenario ('none' or '' = no driver), drive_mode (normal | optimal | '' =
scenario's), lockstep (true: deterministic sim time; false: real time), compose (true: plant,
controller and driver in one process, lockstep only: mwm_bringup.compose), controller (node |
can | loop; can and loop need lockstep:=false), plant_params, controller_params, can_params
(parameter files), record (rosbag2 folder, '' = off), summary_file, can_interface, can_channel,
can_bitrate (the bridges' bus; '' = --can-params file, else python-can's configuration, else the
bridge's defaults: mwm_bringup.canbus), can_hub_port (start the user-space CAN hub on this port
and point the bridges at it; 0 = no hub, -1 = a free port), foxglove (true: the Foxglove
WebSocket server, mwm_foxglove's foxglove_node) and foxglove_port (default 8765), desk (true: the
live control desk, mwm_desk; real time and no scenario: lockstep:=false scenario:=none) and
desk_port (default 8080). In a namespace every node's /clock is remapped to <namespace>/clock, so
that lockstep machines in two namespaces of one domain keep their own clocks. With a scenario,
the launch shuts down when the driver exits; it also shuts down when any other node exits (a
crash, a bad parameter or a CAN bus that does not open ends the run instead of leaving it
hanging).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from mwm_bringup.canbus import resolve_can_bus
from mwm_bringup.graph import (
    COMPOSED,
    DESK_PORT,
    FOXGLOVE_PORT,
    GraphConfig,
    LockstepRefused,
    desk_port_problem,
    foxglove_port_problem,
    graph_nodes,
    remappings,
    scenario_problem,
)
from mwm_bringup.machine_check import graph_mismatches

ARGS = {
    "namespace": ("", "namespace of this machine's nodes, e.g. /machine2"),
    "scenario": ("mode_b", "scenario name or file; 'none' (or '') = no driver"),
    "drive_mode": ("", "normal | optimal | '' (as the scenario says)"),
    "lockstep": ("true", "true: deterministic sim-time lockstep; false: real time"),
    "compose": (
        "false",
        "true: plant, controller and driver in one process with one executor (lockstep only)",
    ),
    "controller": (
        "node",
        "node: controller_node; can: CAN bridge, an ECU on the bus drives; loop: controller_node "
        "as an ECU on the bus (can and loop: lockstep:=false)",
    ),
    "plant_params": ("", "plant parameter file ('' = packaged defaults)"),
    "controller_params": ("", "controller parameter file ('' = packaged defaults)"),
    "can_params": ("", "CAN bridge parameter file ('' = packaged defaults)"),
    "record": ("", "rosbag2 folder to record into ('' = no recording)"),
    "summary_file": ("", "the driver writes its summary JSON here"),
    "can_interface": ("", "python-can interface of the bridges ('' = mwm_bringup.canbus)"),
    "can_channel": ("", "CAN channel of the bridges ('' = resolved)"),
    "can_bitrate": ("0", "bit rate of the bridges [bit/s] (0 = resolved)"),
    "can_hub_port": ("0", "start the user-space CAN hub on this port (0 = none, -1 = a free port)"),
    # --- Foxglove live view (mwm_foxglove) ---
    "foxglove": ("false", "true: serve every topic to Foxglove / Lichtblick (foxglove_node)"),
    "foxglove_port": (str(FOXGLOVE_PORT), "the Foxglove server's port (0 = a free one)"),
    # --- the live control desk (mwm_desk) ---
    "desk": ("false", "true: serve the live control desk (needs lockstep:=false scenario:=none)"),
    "desk_port": (str(DESK_PORT), "the desk's TCP port (http://127.0.0.1:PORT/)"),
}

LOCKSTEP_REFUSAL = (
    "controller:={c} puts an ECU on the CAN bus, which runs in real time only: add lockstep:=false"
)


def _port(text, problem_of, what):
    try:
        port = int(text)
    except ValueError:
        port = None
    problem = problem_of(text if port is None else port, what)
    if problem:
        raise RuntimeError(problem)
    return port


def _nodes(context, *_args, **_kwargs):
    v = {k: LaunchConfiguration(k).perform(context) for k in ARGS}
    try:
        cfg = GraphConfig(
            namespace=v["namespace"],
            scenario=v["scenario"],
            drive_mode=v["drive_mode"],
            lockstep=v["lockstep"].lower() in ("true", "1", "yes"),
            controller=v["controller"],
            plant_params=v["plant_params"],
            controller_params=v["controller_params"],
            can_params=v["can_params"],
            record=v["record"],
            summary_file=v["summary_file"],
            compose=v["compose"].lower() in ("true", "1", "yes"),
            foxglove=v["foxglove"].lower() in ("true", "1", "yes"),
            foxglove_port=_port(v["foxglove_port"], foxglove_port_problem, "foxglove_port:="),
            desk=v["desk"].lower() in ("true", "1", "yes"),
            desk_port=_port(v["desk_port"], desk_port_problem, "desk_port:="),
        )
    except LockstepRefused:
        raise RuntimeError(LOCKSTEP_REFUSAL.format(c=v["controller"])) from None
    problem = scenario_problem(cfg.scenario) if cfg.driver else None
    if problem:  # before any node starts, naming the shipped scenarios
        raise RuntimeError(problem.replace("--scenario:", "scenario:="))
    mismatches = graph_mismatches(cfg)
    if mismatches:  # the plant and the controller describe different machines
        raise RuntimeError(mismatches[0])
    if cfg.on_bus:
        from mwm_can_bridge.hub import free_port

        port = int(v["can_hub_port"] or 0)
        port = free_port() if port < 0 else port
        bus = resolve_can_bus(
            v["can_interface"], v["can_channel"], int(v["can_bitrate"] or 0), port, cfg.can_params
        )
        print(f"[mwm_graph.launch] {bus.text()}", flush=True)
        cfg = bus.configure(cfg, port)
    actions = []
    for spec in graph_nodes(cfg):
        # the composed process gives each of its nodes its name and namespace itself: no
        # process-wide --ros-args after them
        one = spec.name != COMPOSED
        node = Node(
            package=spec.package,
            executable=spec.executable,
            name=spec.name if one else None,
            namespace=(cfg.namespace or None) if one else None,
            parameters=[*spec.param_files, spec.parameters] if spec.ros else None,
            remappings=[*remappings(cfg.namespace), *spec.remaps] if spec.ros else None,
            arguments=list(spec.args) or None,
            output="screen",
        )
        actions.append(node)
        # the driver's exit ends the run; any other node's exit (a crash, a bad parameter) too,
        # as in mwm-graph: a graph without its plant or controller must not run on silently
        finisher = spec.name == "driver_node" or (spec.name == COMPOSED and cfg.driver)
        reason = "scenario done" if finisher else f"{spec.name} exited"
        actions.append(
            RegisterEventHandler(
                OnProcessExit(
                    target_action=node,
                    on_exit=[EmitEvent(event=Shutdown(reason=reason))],
                )
            )
        )
    return actions


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=d, description=doc) for k, (d, doc) in ARGS.items()]
        + [OpaqueFunction(function=_nodes)]
    )
