"""Runtime fault injection through a real plant_node in lockstep: the ~/inject_fault service
(applied from the next tick, deterministic: equal to the offline Plant to the last bit), a bad
text refused with the reason and counted, the inject_fault topic (add, clear)."""

from __future__ import annotations

import math
from typing import Any

import pytest
from helpers.lockstep import key_of
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace
from std_msgs.msg import String

from mwm_interfaces.srv import InjectFault
from mwm_plant.physics import Plant

pytestmark = pytest.mark.ros_graph
K_FAULT = 200  # the fault is injected while the plant waits for the command of tick 200 (2 s)
DRIVE: dict[str, Any] = dict(
    pump_current_a=0.82,
    engine_speed_request=2400 * math.pi / 30,
    gear_request=1,
    park_brake_release=True,
)


class Commander:
    """Answers each machine_state(t_k) with the drive command stamped t_k, except the states
    from tick ``hold`` on while ``held`` is set (the plant waits and asks again)."""

    def __init__(self, probe: RosProbe) -> None:
        self.probe = probe
        self.answered: set[int] = set()
        self.hold: int | None = None
        self.seen = 0

    def __call__(self) -> None:
        states = self.probe.states
        while self.seen < len(states):
            s = states[self.seen]
            k = round(key_of(s) / 1e7)
            if self.hold is not None and k >= self.hold:
                return  # answered once released
            msg = self.probe.command(**DRIVE)
            msg.header.stamp = s.header.stamp
            self.probe.pub_cmd.publish(msg)
            self.answered.add(k)
            self.seen += 1


def call(probe: RosProbe, cli: Any, **fields: Any) -> Any:
    req = InjectFault.Request()
    for k, v in fields.items():
        setattr(req, k, v)
    fut = cli.call_async(req)
    probe.executor.spin_until_future_complete(fut, timeout_sec=10)
    assert fut.result() is not None
    return fut.result()


def state_at(probe: RosProbe, k: int) -> Any:
    return next(s for s in reversed(probe.states) if round(key_of(s) / 1e7) == k)


def test_inject_fault_service_and_topic_in_lockstep(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/flt"
    spawn_node(procs, workspace, "mwm_plant", "plant_node", ns, {"lockstep": True})
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        cli = probe.node.create_client(InjectFault, "plant_node/inject_fault")
        assert cli.wait_for_service(timeout_sec=10)
        pub_fault = probe.node.create_publisher(String, "inject_fault", 10)
        cmd = Commander(probe)
        cmd.hold = K_FAULT
        probe.wait_for(lambda: K_FAULT - 1 in cmd.answered, timeout=60, action=cmd, every=0.001)
        # a bad text: refused with the reason, nothing changed
        bad = call(probe, cli, faults="edc_a.open;edc_c.open")
        assert not bad.accepted and "unknown fault target 'edc_c'" in bad.message
        assert bad.active_faults == ""
        res = call(probe, cli, faults="edc_a.open", duration=0.5)
        assert res.accepted and res.active_faults == "edc_a.open"
        cmd.hold = None
        probe.wait_for(lambda: K_FAULT + 60 in cmd.answered, timeout=60, action=cmd, every=0.001)
        # the fault acts from tick 200 on and ends 0.5 s later, as in the offline Plant
        off = Plant()
        off.set_command(**DRIVE)
        off.advance(K_FAULT * 0.01)
        assert (
            state_at(probe, K_FAULT).pump_displacement_ratio
            == off.state()["pump_displacement_ratio"]
        )
        off.inject_faults("edc_a.open", 0.5)
        off.advance(0.2)
        live = state_at(probe, K_FAULT + 20)
        assert live.active_faults == "edc_a.open"
        assert live.pump_displacement_ratio == off.state()["pump_displacement_ratio"]
        assert live.pump_displacement_ratio == pytest.approx(0.6, abs=1e-4)  # 2 strokes/s
        off.advance(0.4)
        live = state_at(probe, K_FAULT + 60)
        assert live.active_faults == "" and live.sim_time == off.time
        assert (live.velocity, live.pressure_a) == (
            off.state()["velocity"],
            off.state()["pressure_a"],
        )
        # the topic: add, then clear all; a bad text is refused and counted
        pub_fault.publish(String(data="leakage.factor=5"))
        probe.wait_for(
            lambda: probe.states[-1].active_faults == "leakage.factor=5", action=cmd, every=0.001
        )
        pub_fault.publish(String(data="edc_b.shorted"))
        pub_fault.publish(String(data="clear"))
        probe.wait_for(lambda: probe.states[-1].active_faults == "", action=cmd, every=0.001)
        probe.wait_for(
            lambda: probe.last_diag().get("rejected_faults") == "2", action=cmd, timeout=5
        )
        d = probe.last_diag()
        assert d["fault_requests"] == "3" and d["runtime_faults"] == "none"
