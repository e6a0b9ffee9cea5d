"""`mwm_common.diagnostics.Status` to ``diagnostic_msgs/DiagnosticArray`` and out (rclpy)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from .diagnostics import Status


def diagnostic_array(statuses: Iterable[Status], stamp: Any) -> DiagnosticArray:
    """The array of ``statuses`` stamped ``stamp`` (a builtin_interfaces/Time)."""
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    for s in statuses:
        arr.status.append(
            DiagnosticStatus(
                level=bytes([s.level]),
                name=s.name,
                message=s.message,
                hardware_id=s.hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in s.values.items()],
            )
        )
    return arr


def publish_diagnostics(node: Node, publisher: Any, statuses: Iterable[Status]) -> bool:
    """Publish ``statuses`` now; nothing (False) once the node's context is shut down (a timer
    that fires while a signal stops the node must not fail)."""
    if not node.context.ok():
        return False
    try:
        publisher.publish(diagnostic_array(statuses, node.get_clock().now().to_msg()))
    except RuntimeError:  # RCLError: the context went down between the check and the publish
        if node.context.ok():
            raise
        return False
    return True
