"""Test publisher for the recorder tests (tests/test_rec_*.py): plays the graph's topics.

    python rec_publisher.py --ns /rec [--flood N]

Default: machine_state, actuator_command, operator_input, work_environment and controller_status
at 100 Hz and diagnostics at 1 Hz, for ever, once the recorder's subscription to machine_state
has matched (prints ``MATCHED``). Each machine_state carries its number k as ``sim_time`` =
k * 0.01 s and ``fuel_used`` = k * 1e-6 m3, and the wall-clock time of its publication
(``time.time()``) as its header stamp, so a test can tell what was published before a moment.

``--flood N``: a pause, one machine_state, a pause, N machine_states as fast as rclpy publishes them
(publisher depth 10: DDS drops what the recorder does not take in time), a pause, one more;
prints ``FLOODED <total>`` with the number published.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from probe_util import run_until_interrupted, wait_matched
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from mwm_interfaces.msg import (
    ActuatorCommand,
    ControllerStatus,
    MachineState,
    OperatorInput,
    WorkEnvironment,
)


class Pub(Node):
    def __init__(self, ns: str, depth: int) -> None:
        super().__init__("rec_publisher", namespace=ns)
        qos = QoSProfile(depth=depth, reliability=QoSReliabilityPolicy.RELIABLE)
        self.state = self.create_publisher(MachineState, "machine_state", qos)
        self.others = [
            (self.create_publisher(t, name, 10), t)
            for name, t in (
                ("actuator_command", ActuatorCommand),
                ("operator_input", OperatorInput),
                ("work_environment", WorkEnvironment),
                ("controller_status", ControllerStatus),
            )
        ]
        self.diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.k = 0

    def publish_state(self) -> None:
        m = MachineState()
        m.sim_time = self.k * 0.01
        m.fuel_used = self.k * 1e-6
        m.distance = self.k * 0.01
        m.velocity = 1.0
        m.gear = 1
        now = time.time_ns()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(now, 1_000_000_000)
        self.state.publish(m)
        self.k += 1

    def tick(self) -> None:
        self.publish_state()
        for pub, t in self.others:
            pub.publish(t())
        if self.k % 100 == 1:
            arr = DiagnosticArray(status=[DiagnosticStatus(name="rec_publisher", message="ok")])
            self.diag.publish(arr)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/")
    ap.add_argument("--flood", type=int, default=0)
    a = ap.parse_args()
    rclpy.init()
    node = Pub(a.ns, depth=10 if a.flood else 100)
    if not wait_matched(node, node.state.get_subscription_count):
        return 1

    def run() -> None:
        if a.flood:
            time.sleep(1.0)  # the recorder's side of the match, too
            node.publish_state()
            time.sleep(0.5)
            for _ in range(a.flood):
                node.publish_state()
            time.sleep(1.0)
            node.publish_state()
            print(f"FLOODED {node.k}", flush=True)
            while True:
                time.sleep(1.0)
        node.create_timer(0.01, node.tick)
        rclpy.spin(node)

    return run_until_interrupted(node, run)


if __name__ == "__main__":
    sys.exit(main())
