"""recorder_node's parameters as one schema (plain Python, no ROS import); all start-up only."""

from __future__ import annotations

from mwm_common.schema import Param, Schema

NODE_NAME = "recorder_node"

TOPICS: dict[str, str] = {
    "machine_state": "mwm_interfaces/msg/MachineState",
    "actuator_command": "mwm_interfaces/msg/ActuatorCommand",
    "operator_input": "mwm_interfaces/msg/OperatorInput",
    "work_environment": "mwm_interfaces/msg/WorkEnvironment",
    "controller_status": "mwm_interfaces/msg/ControllerStatus",
    "diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/clock": "rosgraph_msgs/msg/Clock",
}
"""The topics the recorder knows (relative names resolve in the node's namespace): type."""

SCHEMA = Schema(
    NODE_NAME,
    (
        Param("output", "", "rosbag2 folder to create (required; must not exist)", read_only=True),
        Param(
            "flush_period_s",
            0.5,
            "longest time a chunk waits after its first message: what a crash may lose",
            "s",
            0.05,
            1.0,
            read_only=True,
        ),
        Param(
            "topics",
            tuple(TOPICS),
            "topics to record (relative names resolve in the node's namespace), from: "
            + ", ".join(TOPICS),
            read_only=True,
        ),
    ),
    title="recorder_node: records the graph's topics into a rosbag2 folder (MCAP), crash-safe",
)


def help_text() -> str:
    return SCHEMA.help_text(
        "usage: ros2 run mwm_bringup recorder_node --ros-args -p output:=FOLDER [-p KEY:=VALUE]"
    )
