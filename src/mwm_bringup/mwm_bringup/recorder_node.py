"""recorder_node: record the graph's topics into a rosbag2 folder (MCAP storage).

A stand-in for ``ros2 bag record`` where rosbag2 is not installed: it subscribes with
``raw=True`` (the serialised CDR bytes, as rosbag2 stores them) and writes them with the
``rosbags`` library. The folder (metadata.yaml + .mcap) is what ``ros2 bag info`` / ``play`` and
rosbags read. Reliable QoS with a deep queue, so at the graph's rates nothing is dropped; the
counts per topic are logged at the end and written to ``<output>/record_counts.json``.

Parameters: output (folder, must not exist), topics (relative names; default: the graph's).
"""

from __future__ import annotations

import json
import sys
import threading
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer

from .bagio import typestore

TOPICS: dict[str, str] = {
    "machine_state": "mwm_interfaces/msg/MachineState",
    "actuator_command": "mwm_interfaces/msg/ActuatorCommand",
    "operator_input": "mwm_interfaces/msg/OperatorInput",
    "work_environment": "mwm_interfaces/msg/WorkEnvironment",
    "controller_status": "mwm_interfaces/msg/ControllerStatus",
    "diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/clock": "rosgraph_msgs/msg/Clock",
}


def _ros_type(msgtype: str) -> Any:
    pkg, _, name = msgtype.split("/")
    mod = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(mod, name)


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder_node")
        self.declare_parameter(
            "output",
            "",
            ParameterDescriptor(
                description="rosbag2 folder to create (must not exist)", read_only=True
            ),
        )
        self.declare_parameter(
            "topics",
            list(TOPICS),
            ParameterDescriptor(
                description="topics to record (relative names resolve in the node's namespace)",
                read_only=True,
            ),
        )
        out = str(self.get_parameter("output").value)
        if not out:
            raise ValueError("parameter 'output' is required")
        self.path = Path(out)
        if self.path.exists():
            raise ValueError(f"{self.path} exists; rosbag2 needs a new folder")
        topics = list(self.get_parameter("topics").value)
        unknown = [t for t in topics if t not in TOPICS]
        if unknown:
            raise ValueError(f"unknown topics {unknown}; known: {sorted(TOPICS)}")
        self.get_logger().info(f"param output = {out!r}")
        self.get_logger().info(f"param topics = {topics!r}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.ts = typestore()
        self.writer = Writer(self.path, version=8, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.lock = threading.Lock()
        self.counts: dict[str, int] = {}
        qos = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
        for rel in topics:
            msgtype = TOPICS[rel]
            sub = self.create_subscription(
                _ros_type(msgtype), rel, lambda m, r=rel: None, qos, raw=True
            )
            name = sub.topic_name
            conn = self.writer.add_connection(name, msgtype, typestore=self.ts)
            self.counts[name] = 0
            self._bind(sub, conn, name)
        self.get_logger().info(f"recorder_node ready: recording {len(topics)} topics to {out}")

    def _bind(self, sub: Any, conn: Any, name: str) -> None:
        def cb(raw: bytes) -> None:
            t = self.get_clock().now().nanoseconds
            with self.lock:
                self.writer.write(conn, t, raw)
                self.counts[name] += 1

        sub.callback = cb

    def close(self) -> None:
        with self.lock:
            self.writer.close()
        (self.path / "record_counts.json").write_text(json.dumps(self.counts, indent=1))
        self.get_logger().info(f"recorded: {self.counts}")


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node: RecorderNode | None = None
    code = 0
    try:
        node = RecorderNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f"recorder_node: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
