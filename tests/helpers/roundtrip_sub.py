"""Subscriber half of the interfaces round-trip test (run as a separate process).

    python roundtrip_sub.py --types mwm_interfaces/MachineState,... --timeout 30

Subscribes to ``/mwm_test/roundtrip/<Type>`` for each type and prints, for the first message of
each, one line ``RECEIVED <json>`` with ``{"type": ..., "data": msg_values.to_plain(msg)}``.
Prints ``ALL_RECEIVED`` and exits 0 once every type arrived; exits 1 after --timeout seconds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
from msg_values import message_class, to_plain
from rclpy.node import Node


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--types", required=True, help="comma-separated pkg/Type names")
    parser.add_argument("--timeout", type=float, default=30.0)
    args = parser.parse_args()
    types = [t for t in args.types.split(",") if t]

    rclpy.init()
    node = Node("mwm_roundtrip_sub")
    received: dict[str, Any] = {}

    def make_callback(type_name: str) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            if type_name not in received:
                received[type_name] = msg
                line = json.dumps({"type": type_name, "data": to_plain(msg)})
                print(f"RECEIVED {line}", flush=True)

        return callback

    try:
        subs = []
        for type_name in types:
            cls = message_class(type_name)
            topic = f"/mwm_test/roundtrip/{cls.__name__}"
            subs.append(node.create_subscription(cls, topic, make_callback(type_name), 10))
        print("SUBSCRIBED", flush=True)
        end = time.monotonic() + args.timeout
        while len(received) < len(types):
            if time.monotonic() > end:
                missing = sorted(set(types) - set(received))
                print(f"TIMEOUT missing {missing}", flush=True)
                return 1
            rclpy.spin_once(node, timeout_sec=0.1)
        print("ALL_RECEIVED", flush=True)
        return 0
    except KeyboardInterrupt:
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
