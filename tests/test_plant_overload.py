"""Overload made visible at plant_node (issue 11, finding 9): a flood of actuator commands; the
messages lost in DDS queues before the callback are counted from the publication sequence
numbers (received + lost = sent, one publisher) and reported with a WARN."""

from __future__ import annotations

import math
import re
import time

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(180)]
FLOOD = 20_000
WARM = 5


def test_flood_of_commands_is_counted_and_warned(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    spawn_node(procs, workspace, "mwm_plant", "plant_node", "/flp")
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/flp") as probe:
        pub = probe.pub_cmd  # the topic's only publisher: the counts are exact
        probe.wait_for(lambda: pub.get_subscription_count() > 0 and len(probe.states) > 3)
        cmd = probe.command(
            pump_current_a=0.6, engine_speed_request=1500 * math.pi / 30, park_brake_release=True
        )
        for _ in range(WARM):
            pub.publish(cmd)
            probe.spin_for(0.05)
        t0 = time.perf_counter()
        for _ in range(FLOOD):
            pub.publish(cmd)
        rate = FLOOD / (time.perf_counter() - t0)
        probe.spin_for(0.5)
        pub.publish(cmd)
        sent = FLOOD + WARM + 1

        def counted() -> bool:
            d = probe.last_diag()
            return (
                bool(d)
                and int(d["actuator_command.received"]) + int(d["actuator_command.lost"]) == sent
            )

        probe.wait_for(counted, timeout=30)
        d = probe.last_diag()
        warned = probe.diags_saying("plant", "messages lost before the callbacks")
    lost = int(d["actuator_command.lost"])
    print(f"plant: flood {FLOOD} at {rate:.0f}/s, received {sent - lost}, lost {lost}")
    assert lost > 0
    assert warned and warned[-1]["_level"] == "1"
    # each 1 Hz report names the losses since the previous one: together, all of them
    per_report = [re.search(r"callbacks: (\d+) actuator_command", w["_message"]) for w in warned]
    assert sum(int(m.group(1)) for m in per_report if m) == lost
    assert d["work_environment.lost"] == "0" and d["rejected_commands"] == "0"
