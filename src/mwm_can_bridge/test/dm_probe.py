"""Probe for tests/test_can_dm_e2e.py: the plant's stand-in. Publishes machine_state at 50 Hz
(engine at 1500 1/min, 25 bar in both loop lines, machine time from 1000 s) whose
``active_faults`` is the content of ``--faults-file`` (re-read every tick), and prints every
message of the bridge's ``dtc`` topic as ``DTC <json>``. ``MATCHED`` once the bridge
subscribed; it runs until ``--seconds`` have passed.

    python dm_probe.py --ns /x --faults-file /tmp/f --seconds 20
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, qos_profile_sensor_data

from mwm_interfaces.msg import MachineState

T0_NS = 1000 * 10**9  # machine time of the first state [ns]
DT_NS = 20 * 10**6


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/")
    ap.add_argument("--faults-file", required=True)
    ap.add_argument("--seconds", type=float, default=20.0)
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("can_dm_probe", namespace=args.ns)
    pub = node.create_publisher(MachineState, "machine_state", qos_profile_sensor_data)

    def on_dtc(msg: DiagnosticArray) -> None:
        out = {
            "stamp_ns": msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
            "status": {
                s.name: {
                    "level": s.level[0] if isinstance(s.level, bytes) else int(s.level),
                    "message": s.message,
                    "hardware_id": s.hardware_id,
                    "values": {kv.key: kv.value for kv in s.values},
                }
                for s in msg.status
            },
        }
        print("DTC " + json.dumps(out), flush=True)

    node.create_subscription(DiagnosticArray, "dtc", on_dtc, QoSProfile(depth=10))
    faults = Path(args.faults_file)
    end = time.monotonic() + 20
    while time.monotonic() < end and pub.get_subscription_count() == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("MATCHED", flush=True)
    end = time.monotonic() + args.seconds
    k = 0
    next_t = time.monotonic()
    while time.monotonic() < end:
        st = MachineState()
        ns = T0_NS + k * DT_NS
        st.header.stamp.sec, st.header.stamp.nanosec = divmod(ns, 10**9)
        st.sim_time = k * DT_NS * 1e-9
        st.engine_speed = 1500 * math.pi / 30
        st.pressure_a = st.pressure_b = 25e5
        st.active_faults = faults.read_text().strip() if faults.exists() else ""
        pub.publish(st)
        k += 1
        next_t += DT_NS * 1e-9
        while time.monotonic() < next_t:
            rclpy.spin_once(node, timeout_sec=max(0.0, next_t - time.monotonic()))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
