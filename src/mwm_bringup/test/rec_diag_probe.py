"""Test probe for tests/test_rec_crash.py: prints the recorder's diagnostics.

    python rec_diag_probe.py --ns /rec

Prints ``MATCHED`` once the recorder's diagnostics publisher is seen, then for each recorder
status ``DIAG <level> <values as JSON>``.
"""

from __future__ import annotations

import argparse
import json
import sys

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from probe_util import run_until_interrupted, wait_matched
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
    if not wait_matched(node, sub.get_publisher_count):
        return 1
    return run_until_interrupted(node)


if __name__ == "__main__":
    sys.exit(main())
