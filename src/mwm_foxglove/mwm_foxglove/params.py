"""foxglove_node's parameters as one schema (plain Python, no ROS import); all start-up only.

The node declares :data:`SCHEMA` with ``mwm_common.ros_params.declare``; the README table is
generated from it (``python ros2_ws/gen_docs.py --write``; a test fails when it drifts).
"""

from __future__ import annotations

from mwm_common.schema import Param, Schema

NODE_NAME = "foxglove_node"
DEFAULT_PORT = 8765  # Foxglove's default WebSocket port
DEFAULT_HOST = "127.0.0.1"

# the topics a Foxglove client may publish on (relative names, resolved in the node's
# namespace), with their types: the operator's controls and the environment; every other
# client channel is refused and counted
CLIENT_TOPICS: dict[str, str] = {
    "operator_input": "mwm_interfaces/msg/OperatorInput",
    "work_environment": "mwm_interfaces/msg/WorkEnvironment",
}

SCHEMA = Schema(
    NODE_NAME,
    (
        Param(
            "foxglove_host",
            DEFAULT_HOST,
            "address the WebSocket server binds; 0.0.0.0 = every interface (no authentication)",
            read_only=True,
        ),
        Param(
            "foxglove_port",
            DEFAULT_PORT,
            "TCP port of the WebSocket server; 0 = a free port (logged)",
            "",
            0,
            65535,
            read_only=True,
        ),
        Param(
            "discovery_period",
            1.0,
            "between looks at the graph's topics (new topics become channels)",
            "s",
            0.1,
            60.0,
            read_only=True,
        ),
        Param(
            "message_backlog_size",
            1024,
            "messages queued per client; when full the oldest is dropped",
            "",
            16,
            1000000,
            read_only=True,
        ),
        Param(
            "executor",
            "events",
            "rclpy executor: events = EventsExecutor (C++ dispatch, about half the CPU; losses "
            "on the way not counted), single = SingleThreadedExecutor (counts them)",
            choices=("events", "single"),
            read_only=True,
        ),
        Param(
            "diagnostics_period",
            1.0,
            "between diagnostics messages",
            "s",
            0.05,
            60.0,
            read_only=True,
        ),
    ),
    title="foxglove_node: the graph's topics on a Foxglove WebSocket server",
)


def help_text() -> str:
    return SCHEMA.help_text(
        "usage: ros2 run mwm_foxglove foxglove_node [--ros-args -p KEY:=VALUE ...]"
    )
