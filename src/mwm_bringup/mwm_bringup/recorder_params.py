"""recorder_node's parameters as one schema (plain Python, no ROS import); all start-up only."""

from __future__ import annotations

from mwm_common import messages
from mwm_common.schema import Param, Schema

NODE_NAME = "recorder_node"

TOPICS: dict[str, str] = {
    "machine_state": messages.MachineState.ros_type(),
    "actuator_command": messages.ActuatorCommand.ros_type(),
    "operator_input": messages.OperatorInput.ros_type(),
    "work_environment": messages.WorkEnvironment.ros_type(),
    "controller_status": messages.ControllerStatus.ros_type(),
    "diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "dtc": "diagnostic_msgs/msg/DiagnosticArray",  # the CAN bridge's active DTCs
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
