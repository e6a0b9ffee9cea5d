"""What the recorder tests' helper scripts (rec_publisher.py, rec_diag_probe.py) share: wait for
the other side of a topic, then run until Ctrl-C / SIGINT."""

from __future__ import annotations

import time
from collections.abc import Callable

import rclpy
from rclpy.node import Node


def wait_matched(node: Node, count: Callable[[], int], timeout: float = 30.0) -> bool:
    """Spin ``node`` until ``count()`` (a publisher's or subscription's match count) is
    non-zero; prints MATCHED, or NOT MATCHED after ``timeout`` s (then False)."""
    deadline = time.monotonic() + timeout
    while count() == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print("NOT MATCHED", flush=True)
            return False
    print("MATCHED", flush=True)
    return True


def run_until_interrupted(node: Node, body: Callable[[], None] | None = None) -> int:
    """``body()`` (default: spin ``node``) until Ctrl-C; then the node and rclpy are shut
    down. Returns the exit code 0."""
    try:
        (body or (lambda: rclpy.spin(node)))()
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
