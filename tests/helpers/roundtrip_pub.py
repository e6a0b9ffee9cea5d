"""Publisher half of the interfaces round-trip test (run as a separate process).

    python roundtrip_pub.py --types mwm_interfaces/MachineState,... --seed 1

Publishes ``msg_values.sample(type, seed)`` of each type on ``/mwm_test/roundtrip/<Type>``.
It waits until every publisher has a subscriber (messages published before discovery matched are
lost), prints ``MATCHED``, then republishes all samples every --period seconds until it is
stopped (SIGINT/SIGTERM) or --duration passes.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from msg_values import message_class, sample
from rclpy.node import Node


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--types", required=True, help="comma-separated pkg/Type names")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--match-timeout", type=float, default=30.0)
    parser.add_argument("--period", type=float, default=0.2)
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args()
    types = [t for t in args.types.split(",") if t]

    rclpy.init()
    node = Node("mwm_roundtrip_pub")
    try:
        pubs = []
        for type_name in types:
            cls = message_class(type_name)
            topic = f"/mwm_test/roundtrip/{cls.__name__}"
            pubs.append((node.create_publisher(cls, topic, 10), sample(cls, args.seed)))
        t0 = time.monotonic()
        while any(p.get_subscription_count() == 0 for p, _ in pubs):
            if time.monotonic() - t0 > args.match_timeout:
                missing = [p.topic_name for p, _ in pubs if p.get_subscription_count() == 0]
                print(f"MATCH_TIMEOUT {missing}", flush=True)
                return 1
            time.sleep(0.02)
        print(f"MATCHED after {time.monotonic() - t0:.3f} s", flush=True)
        end = time.monotonic() + args.duration
        while time.monotonic() < end:
            for pub, msg in pubs:
                pub.publish(msg)
            rclpy.spin_once(node, timeout_sec=args.period)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
