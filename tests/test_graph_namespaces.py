"""Two lockstep machines in two namespaces on one DDS domain, each with its own clock.

`mwm-graph --namespace /m1` and `--namespace /m2` (plant_node and controller_node in lockstep,
no driver: the controller answers every state) remap /clock to /m1/clock and /m2/clock for every
node. Machine 2 starts when machine 1 is 2 s ahead: each plant publishes its own clock, nothing
is published on /clock, and each controller's sim-time clock (rclpy's TimeSource, the stamps of
its controller_status) follows its own plant, not the other one.
"""

from __future__ import annotations

import sys
from typing import Any

import pytest
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from rosgraph_msgs.msg import Clock

from mwm_common.lockstep import ns_of, ns_to_seconds
from mwm_interfaces.msg import ControllerStatus

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(180)]
AHEAD = 2.0  # [s] machine time of machine 1 when machine 2 starts


def start_machine(procs: ProcessGroup, ns: str) -> Any:
    args = [sys.executable, "-m", "mwm_bringup.run", "--scenario", "", "--namespace", ns]
    return procs.spawn([*args, "--duration", "150"], name=f"mwm-graph{ns}")


def test_two_namespaces_two_clocks(procs: ProcessGroup, ros_env: dict[str, str]) -> None:
    clocks: dict[str, list[float]] = {"/clock": [], "/m1/clock": [], "/m2/clock": []}
    status: dict[str, list[float]] = {"/m1": [], "/m2": []}
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"])) as probe:
        for topic, seen in clocks.items():
            probe.node.create_subscription(
                Clock, topic, lambda m, s=seen: s.append(ns_to_seconds(ns_of(m.clock))), 100
            )
        for ns, seen in status.items():
            probe.node.create_subscription(
                ControllerStatus,
                f"{ns}/controller_status",
                lambda m, s=seen: s.append(ns_to_seconds(ns_of(m.header.stamp))),
                100,
            )
        m1 = start_machine(procs, "/m1")
        probe.wait_for(lambda: clocks["/m1/clock"] and clocks["/m1/clock"][-1] >= AHEAD, 90)
        m2 = start_machine(procs, "/m2")
        # both of machine 2's topics: under load the probe may match one long before the other
        probe.wait_for(
            lambda: status["/m2"] and status["/m2"][-1] >= 1.0 and clocks["/m2/clock"], 90
        )
        m1_at_m2 = list(status["/m1"])
        probe.spin_for(0.5)
        assert m1.running and m2.running, m1.output + m2.output

    assert clocks["/clock"] == []  # nothing on the global clock

    def rising(ts: list[float]) -> bool:
        return all(b >= a for a, b in zip(ts, ts[1:], strict=False))

    # each plant's own clock (the probe may match a lockstep plant only seconds after its start,
    # so the first value it sees need not be 0): rising, and machine 2 behind machine 1
    for topic in ("/m1/clock", "/m2/clock"):
        assert clocks[topic] and rising(clocks[topic]), topic
    assert clocks["/m2/clock"][-1] < clocks["/m1/clock"][-1] - 0.5
    # machine 2 began at 0 while machine 1 was ahead: its controller follows its own plant, and
    # neither controller's clock ever jumps to the other machine's time
    assert AHEAD <= m1_at_m2[-1] and status["/m2"][0] + 1.0 < m1_at_m2[-1]
    assert rising(status["/m1"]) and rising(status["/m2"])
    assert status["/m1"][-1] > status["/m2"][-1] + 0.5
