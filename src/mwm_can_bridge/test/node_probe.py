"""Probe for tests/test_can_bridge_node.py: publishes actuator_command (mirror mode input) and
machine_state for a while (``DONE <commands published>``), optionally a burst of ``--flood``
commands at once (``FLOODED <commands published in all>``), and prints the diagnostics it
receives as ``DIAG <json>`` lines.

    python node_probe.py --ns /x --seconds 2
"""

from __future__ import annotations

import argparse
import json
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile

from mwm_interfaces.msg import ActuatorCommand, MachineState


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--flood", type=int, default=0, help="then publish this many commands at once")
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("can_bridge_probe", namespace=args.ns)
    pub_cmd = node.create_publisher(ActuatorCommand, "actuator_command", QoSProfile(depth=10))
    pub_state = node.create_publisher(MachineState, "machine_state", QoSProfile(depth=10))

    def on_diag(msg: DiagnosticArray) -> None:
        out = {
            s.name: {
                "level": s.level[0] if isinstance(s.level, bytes) else int(s.level),
                "message": s.message,
                "values": {kv.key: kv.value for kv in s.values},
            }
            for s in msg.status
        }
        print("DIAG " + json.dumps(out), flush=True)

    node.create_subscription(DiagnosticArray, "diagnostics", on_diag, QoSProfile(depth=10))
    end = time.monotonic() + 20
    while time.monotonic() < end and pub_cmd.get_subscription_count() == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("MATCHED", flush=True)
    end = time.monotonic() + args.seconds
    published = 0
    cmd = ActuatorCommand()
    cmd.pump_current_a = 0.65
    cmd.motor_current = 0.45
    cmd.engine_speed_request = 1800 * 3.141592653589793 / 30
    cmd.gear_request = 2
    while time.monotonic() < end:
        published += 1
        pub_cmd.publish(cmd)
        st = MachineState()
        st.engine_speed = 1500 * 3.141592653589793 / 30
        pub_state.publish(st)
        rclpy.spin_once(node, timeout_sec=0.01)
    print(f"DONE {published}", flush=True)
    if args.flood:
        for _ in range(args.flood):  # the same command: the last HCMD1 on the bus stays it
            pub_cmd.publish(cmd)
        published += args.flood
        print(f"FLOODED {published}", flush=True)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
