"""Diagnostics from every node (issue 10): driver_node, recorder_node and can_bridge_node, each
started as a process, count the machine_state messages a probe sends them and report the number
in their 1 Hz DiagnosticArray (plant_node's and controller_node's are tested in
test_plant_node.py and test_controller_node.py)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.ros_probe import RELIABLE, RosProbe
from helpers.workspace import Workspace

from mwm_interfaces.msg import MachineState

NS = "/diag"
SENT = 25
# node: (package, ready line, diagnostics status name part, received key, lost key)
NODES = {
    "driver_node": (
        "mwm_cycles",
        "driver_node ready",
        ": scenario driver",
        "machine_state_received",
        "machine_state_lost",
    ),
    "recorder_node": (
        "mwm_bringup",
        "recorder_node ready",
        ": recorder",
        "machine_state_received",
        "machine_state_lost",
    ),
    "can_bridge_node": (
        "mwm_can_bridge",
        "J1939 bridge on",
        ": ros inputs",
        "machine_state.received",
        "machine_state.lost",
    ),
}


@pytest.fixture
def can_hub() -> Iterator[str]:
    from mwm_can_bridge.hub import CanHub

    with CanHub() as hub:
        yield hub.url


@pytest.mark.parametrize("node", list(NODES))
def test_node_reports_what_it_received(
    node: str,
    procs: ProcessGroup,
    workspace: Workspace,
    ros_env: dict[str, str],
    tmp_path: Path,
    can_hub: str,
) -> None:
    package, ready, status, received_key, lost_key = NODES[node]
    args = [str(workspace.executable(package, node)), "--ros-args", "-r", f"__ns:={NS}"]
    args += {
        "recorder_node": ["-p", f"output:={tmp_path / 'rec'}"],
        "can_bridge_node": ["-p", "interface:=remote", "-p", f"channel:={can_hub}"],
    }.get(node, [])
    proc = procs.spawn(args, name=node)
    proc.wait_for_line(ready, timeout=60)
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=NS) as probe:
        pub = probe.node.create_publisher(MachineState, "machine_state", RELIABLE)
        sent = 0

        def send() -> None:
            nonlocal sent
            sent += 1
            msg = MachineState()
            msg.sim_time = 0.01 * sent
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            pub.publish(msg)

        def counted() -> int:
            return int(probe.last_diag(status).get(received_key, "-1"))

        # discovery both ways (a best-effort reader drops what comes before it matched):
        # states until the node counts one, then its count settled over two reports
        probe.wait_for(lambda: counted() > 0, timeout=30, action=send, every=0.05)
        seen = len(probe.diags)
        probe.wait_for(lambda: len(probe.diags) >= seen + 2, timeout=30)
        before = counted()  # the warm-up states that arrived after matching
        for _ in range(SENT):
            send()
            probe.spin_for(0.01)
        try:  # one DiagnosticArray that counts all of them
            probe.wait_for(lambda: counted() == before + SENT, 30)
        except TimeoutError:
            pytest.fail(f"{node} did not count {before} + {SENT}: {probe.last_diag(status)}")
    diag = probe.last_diag(status)
    print(f"{node}: {diag}")
    assert int(diag[lost_key]) == 0
    assert diag["_level"] == "0"  # OK: nothing lost
    if node == "driver_node":
        assert int(diag["states"]) == before + SENT  # each a new machine time, stepped
        assert diag["machine_time_s"] == f"{0.01 * sent:.3f}"
    if node == "recorder_node":
        assert int(diag["chunks_written"]) >= 0 and int(diag["bytes_written"]) > 0
        assert float(diag["flush_period_s"]) == 0.5
