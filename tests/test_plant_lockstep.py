"""plant_node's lockstep clock with nobody answering: it asks again every lockstep_retry_s and
goes on without the answer after lockstep_timeout_s (mwm_common.lockstep.PlantClock in the node;
its timings are unit-tested in src/mwm_common/test/test_lockstep.py)."""

from __future__ import annotations

import statistics
from collections import Counter

import pytest
from helpers.lockstep import key_of
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph


def test_unanswered_ticks_are_asked_again_then_timed_out(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/lt"
    params = {
        "lockstep": True,
        "lockstep_min_subscribers": 1,
        "lockstep_timeout_s": 0.2,
        "lockstep_retry_s": 0.05,
    }
    spawn_node(procs, workspace, "mwm_plant", "plant_node", ns, params)
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:  # a command publisher too
        probe.wait_for(lambda: len({key_of(s) for s in probe.states}) >= 8, timeout=30)

        def timed_out() -> bool:
            d = probe.last_diag()
            return bool(d) and int(d["lockstep_timeouts"]) >= 7

        probe.wait_for(timed_out, timeout=10)
        d = probe.last_diag()
        copies = Counter(key_of(s) for s in probe.states)
    keys = sorted(copies)
    assert keys[:8] == [k * 10_000_000 for k in range(8)]  # one tick per timeout, none skipped
    # each tick: published, asked again after 0.05 s, 0.10 s, 0.15 s, timed out after 0.2 s
    assert 3 <= statistics.median(copies[k] for k in keys[:7]) <= 5
    assert d["commands_received"] == "0" and d["command_timeout"] == "True"
