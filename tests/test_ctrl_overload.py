"""Overload made visible (issue 11, finding 9): a flood of messages into controller_node and
driver_node; the messages lost in DDS queues before the callbacks are counted from the
publication sequence numbers and reported in diagnostics (received + lost = sent), with a WARN.

Before each flood the probe sends slowly until the node has booked a message and its count stands
still (the subscription has matched on both sides); after it, one more message after a pause
(so that a loss at the end is seen). All from one publisher: the counts are then exact.
"""

from __future__ import annotations

import time
from typing import Any

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace
from rclpy.qos import QoSProfile, QoSReliabilityPolicy, qos_profile_sensor_data

from mwm_interfaces.msg import MachineState, OperatorInput
from mwm_plant.physics import Plant
from mwm_plant.plant_node import state_to_msg

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(180)]
FLOOD = 20_000


def _booked(d: dict[str, str], topic: str) -> int:
    return int(d.get(f"{topic}_received", "0")) + int(d.get(f"{topic}_lost", "0"))


def _settle(probe: RosProbe, pub: Any, msg: Any, diag: str, topic: str, tick: Any) -> int:
    """Publish ``msg`` slowly until the node has booked one (the subscription matched on its
    side too), then wait until its count stands still; returns received + lost so far."""
    probe.wait_for(
        lambda: _booked(probe.last_diag(diag), topic) > 0,
        timeout=20,
        action=lambda: (pub.publish(msg), tick()),
        every=0.05,
    )
    n0 = len(probe.diags)
    probe.wait_for(lambda: len(probe.diags) >= n0 + 2, timeout=10, action=tick, every=0.05)
    return _booked(probe.last_diag(diag), topic)


def _flood(probe: RosProbe, pub: Any, msg: Any, n: int) -> float:
    """n messages as fast as rclpy publishes, one more after a pause (so that a loss at the
    end is seen); returns the flood's rate [1/s]."""
    t0 = time.perf_counter()
    for _ in range(n):
        pub.publish(msg)
    rate = n / (time.perf_counter() - t0)
    probe.spin_for(0.5)
    pub.publish(msg)
    return rate


def _state_msg() -> MachineState:
    return state_to_msg(Plant().state(), MachineState())


def test_controller_counts_lost_operator_inputs(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/flc"
    spawn_node(
        procs, workspace, "mwm_hst_controller", "controller_node", ns, {"state_timeout_s": 30.0}
    )
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        pub_state = probe.node.create_publisher(
            MachineState, "machine_state", qos_profile_sensor_data
        )
        pub_op = probe.pub_op  # the topic's only publisher: the counts are exact
        probe.wait_for(
            lambda: pub_op.get_subscription_count() > 0 and pub_state.get_subscription_count() > 0,
            timeout=20,
        )
        state = _state_msg()
        op = OperatorInput(direction=1, accelerator_pedal=0.5)

        def tick() -> None:  # the plant's state, so that the controller is not stale
            pub_state.publish(state)

        base = _settle(probe, pub_op, op, "HST controller", "operator_input", tick)
        rate = _flood(probe, pub_op, op, FLOOD)
        sent = base + FLOOD + 1

        def counted() -> bool:
            return _booked(probe.last_diag("HST controller"), "operator_input") == sent

        try:
            probe.wait_for(counted, timeout=20, action=tick, every=0.05)
        except TimeoutError:
            d = probe.last_diag("HST controller")
            raise AssertionError(f"sent {sent}, diagnostics {d}") from None
        d = probe.last_diag("HST controller")
        warned = probe.diags_saying("HST controller", "messages lost")
    lost = int(d["operator_input_lost"])
    print(f"controller: flood {FLOOD} at {rate:.0f}/s, received {sent - lost}, lost {lost}")
    assert lost > 0
    assert warned and warned[-1]["_level"] == "1"
    assert f"operator_input {lost}" in warned[-1]["_message"]
    assert int(d["machine_state_lost"]) == 0


def test_driver_counts_lost_states_and_reports_diagnostics(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/fld"
    spawn_node(procs, workspace, "mwm_cycles", "driver_node", ns, {"scenario": "mode_b"})
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        qos = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
        pub_state = probe.node.create_publisher(MachineState, "machine_state", qos)
        probe.wait_for(lambda: pub_state.get_subscription_count() > 0, timeout=20)
        probe.wait_for(lambda: bool(probe.last_diag("scenario driver")), timeout=10)
        first = probe.last_diag("scenario driver")
        assert first["_level"] == "0" and first["states"] == "0"
        assert first["scenario"] == "mode_b" and first["drive_mode"] == "normal"
        # the same machine state over and over: the driver steps once, the rest are repeats
        msg = _state_msg()
        base = _settle(probe, pub_state, msg, "scenario driver", "machine_state", lambda: None)
        rate = _flood(probe, pub_state, msg, FLOOD)
        sent = base + FLOOD + 1

        def counted() -> bool:
            return _booked(probe.last_diag("scenario driver"), "machine_state") == sent

        try:
            probe.wait_for(counted, timeout=20)
        except TimeoutError:
            raise AssertionError(
                f"sent {sent}, diagnostics {probe.last_diag('scenario driver')}"
            ) from None
        d = probe.last_diag("scenario driver")
        warned = probe.diags_saying("scenario driver", "messages lost")
    lost = int(d["machine_state_lost"])
    print(f"driver: flood {FLOOD} at {rate:.0f}/s, received {sent - lost}, lost {lost}")
    assert d["states"] == "1"
    assert int(d["repeated_states"]) == sent - lost - 1
    assert lost > 0
    assert warned and warned[-1]["_level"] == "1"
    assert f"machine_state {lost}" in warned[-1]["_message"]
