"""Test probe for tests/test_rec_crash.py: prints the recorder's diagnostics.

    python rec_diag_probe.py --ns /rec

Prints ``MATCHED`` once the recorder's diagnostics publisher is seen, then for each recorder
status ``DIAG <level> <values as JSON>``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/")
    a = ap.parse_args()
    rclpy.init()
    node = Node("rec_diag_probe", namespace=a.ns)

    def on_diag(arr: DiagnosticArray) -> None:
        for st in arr.status:
            if st.name.endswith(": recorder"):
                level = (
                    st.level if isinstance(st.level, int) else int.from_bytes(st.level, "little")
                )
                values = {kv.key: kv.value for kv in st.values}
                print(f"DIAG {level} {json.dumps(values)}", flush=True)

    sub = node.create_subscription(DiagnosticArray, "diagnostics", on_diag, 10)
    deadline = time.monotonic() + 30.0
    while sub.get_publisher_count() == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            print("NOT MATCHED", flush=True)
            return 1
    print("MATCHED", flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
