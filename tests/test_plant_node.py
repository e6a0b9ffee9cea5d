"""The real plant_node process: real-time stepping, watchdog, bad commands, namespaces, reset,
lockstep against the offline library."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator

import pytest
from helpers.lockstep import StampedAnswers
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe, diag_values
from helpers.workspace import Workspace
from std_srvs.srv import Trigger

from mwm_plant.physics import Plant

pytestmark = pytest.mark.ros_graph


def start_plant(procs: ProcessGroup, workspace: Workspace, ns: str, *params: str) -> None:
    spawn_node(
        procs, workspace, "mwm_plant", "plant_node", ns, dict(p.split(":=", 1) for p in params)
    )


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[RosProbe]:
    p = RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/m1")
    yield p
    p.close()


def test_real_time_drive_watchdog_and_bad_commands(
    procs: ProcessGroup, workspace: Workspace, probe: RosProbe
) -> None:
    start_plant(procs, workspace, "/m1", "command_timeout_s:=0.1")
    drive = dict(
        pump_current_a=0.7,
        engine_speed_request=2000 * math.pi / 30,
        gear_request=1,
        park_brake_release=True,
    )
    probe.wait_for(lambda: len(probe.states) > 5 and probe.pub_cmd.get_subscription_count() > 0)
    n0, w0 = len(probe.states), time.monotonic()
    s0 = probe.states[-1].sim_time
    probe.spin_for(4.0, action=lambda: probe.publish_command(**drive))
    st = probe.states[-1]
    # machine time follows wall time (real-time factor 1)
    rtf = (st.sim_time - s0) / (time.monotonic() - w0)
    assert 0.9 < rtf < 1.1
    assert len(probe.states) - n0 > 300  # 100 Hz
    assert st.pump_displacement_ratio == pytest.approx((0.7 - 0.35) / 0.47, abs=0.01)
    assert st.velocity > 0.5 and not st.engine_stalled
    # NaN commands are rejected and counted, the last good one is kept; an out-of-range field
    # is saturated (issue 11: D8 current 2 A -> its 0.75 A maximum) and counted per field
    bad = dict(drive, pump_current_a=float("nan"))
    probe.spin_for(0.05, action=lambda: probe.publish_command(**bad))
    probe.spin_for(0.05, action=lambda: probe.publish_command(**dict(drive, motor_current=2.0)))
    probe.spin_for(1.2, action=lambda: probe.publish_command(**drive))
    d = probe.last_diag()
    assert int(d["rejected_commands"]) >= 2
    assert int(d["clamped.motor_current"]) >= 1 and d["clamped.pump_current_a"] == "0"
    warned = [diag_values(a, "plant").get("_message", "") for a in probe.diags]
    assert any("actuator_command" in m and "rejected" in m for m in warned)
    assert probe.states[-1].pump_displacement_ratio == pytest.approx(0.745, abs=0.01)
    assert d["command_timeout"] == "False"
    # commands stop: within the 0.1 s timeout the currents fall to zero -> pump to neutral
    t_stop = probe.states[-1].sim_time
    probe.spin_for(3.0)
    sts = [s for s in probe.states if s.sim_time > t_stop]
    assert sts[-1].pump_displacement_ratio == pytest.approx(0.0, abs=1e-3)
    # the pump starts returning within timeout + one tick (servo rate limit 2/s)
    decreasing = [s for s in sts if s.pump_displacement_ratio < 0.74]
    assert decreasing and decreasing[0].sim_time - t_stop < 0.1 + 0.05
    assert abs(sts[-1].velocity) < 0.05  # the machine comes to rest (HST blocks the motor)
    probe.spin_for(1.1)
    assert probe.last_diag()["command_timeout"] == "True"


def test_two_machines_side_by_side_and_reset(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    start_plant(procs, workspace, "/m1")
    start_plant(procs, workspace, "/m2")
    dom = int(ros_env["ROS_DOMAIN_ID"])
    with RosProbe(dom, ns="/m1", name="p1") as p1, RosProbe(dom, ns="/m2", name="p2") as p2:
        both = lambda: (p1.spin_for(0.01), p2.spin_for(0.01))  # noqa: E731
        end = time.monotonic() + 30
        while not (p1.states and p2.states and p1.pub_cmd.get_subscription_count()):
            both()
            assert time.monotonic() < end
        drive = dict(
            pump_current_a=0.8, engine_speed_request=2200 * math.pi / 30, park_brake_release=True
        )
        for _ in range(300):
            p1.publish_command(**drive)
            both()
        assert p1.states[-1].velocity > 0.5
        assert p2.states[-1].velocity == 0.0 and p2.states[-1].position == 0.0
        cli = p1.node.create_client(Trigger, "plant_node/reset")
        assert cli.wait_for_service(timeout_sec=10)
        # node-private (~/reset): /m1/plant_node/reset, not /reset or /m1/reset
        services = {name for name, _ in p1.node.get_service_names_and_types()}
        assert {"/m1/plant_node/reset", "/m2/plant_node/reset"} <= services
        assert not {"/reset", "/m1/reset", "/m2/reset"} & services
        fut = cli.call_async(Trigger.Request())
        p1.executor.spin_until_future_complete(fut, timeout_sec=10)
        assert fut.result() is not None and fut.result().success
        p1.spin_for(0.5)
        assert p1.states[-1].position == pytest.approx(0.0, abs=1e-9)
        assert p1.states[-1].sim_time < 1.0
        # place machine 2 on a slope with a payload at run time; a bad surface is refused
        res = p2.set_params(
            "plant_node", {"environment.slope_rad": 0.1, "environment.payload_kg": 400.0}
        )
        assert all(r.successful for r in res)
        res = p2.set_params("plant_node", {"environment.surface": "lava"})
        assert not res[0].successful and "lava" in res[0].reason
        res = p2.set_params("plant_node", {"actuators.pcor_start_pressure_bar": 450.0})
        assert not res[0].successful
        # outside the machine's envelope (issue 11): refused with the reason, nothing applied
        res = p2.set_params("plant_node", {"environment.payload_kg": 14000.0})
        assert not res[0].successful and "maximum payload 2500 kg" in res[0].reason
        res = p2.set_params("plant_node", {"environment.surface": "ice"})
        assert not res[0].successful and "cannot stand on ice" in res[0].reason
        res = p2.set_params("plant_node", {"engine.max_power_kw": 80})  # an integer: accepted
        assert res[0].successful
        p2.spin_for(0.5)
        assert p2.states[-1].slope == pytest.approx(0.1)
        assert p2.states[-1].total_mass == pytest.approx(7400.0)
        assert p1.states[-1].slope == 0.0


def test_lockstep_equals_offline_library(
    procs: ProcessGroup, workspace: Workspace, probe: RosProbe
) -> None:
    """The probe answers each state with a command stamped like it; the result must equal the
    library run with the same command sequence, bit for bit."""
    start_plant(procs, workspace, "/m1", "lockstep:=true", "lockstep_retry_s:=0.5")

    def schedule(k: int) -> dict:  # command for tick k (t = k * 10 ms)
        release = dict(park_brake_release=True)
        if k < 200:
            return dict(pump_current_a=0.8, engine_speed_request=2000 * math.pi / 30, **release)
        if k < 300:
            return dict(pump_current_a=0.3, engine_speed_request=2000 * math.pi / 30, **release)
        return dict(
            pump_current_a=0.0,
            engine_speed_request=1000 * math.pi / 30,
            brake_torque_front=3000.0,
            brake_torque_rear=3000.0,
            park_brake_release=k < 350,  # applied for the last 0.5 s: live == offline still
        )

    # a repeated state (retry) gets the same answer again
    answer = StampedAnswers(probe, lambda k: probe.command(**schedule(k)), probe.pub_cmd.publish)
    probe.wait_for(lambda: len(answer.sent) >= 400, timeout=120, action=answer, every=0.001)
    by_t = {}
    for s in probe.states:
        by_t.setdefault(round(s.sim_time * 100), s)
    # offline
    pl = Plant()
    for k in range(399):
        pl.set_command(
            **{
                **dict(
                    pump_current_a=0.0,
                    pump_current_b=0.0,
                    motor_current=0.0,
                    brake_torque_front=0.0,
                    brake_torque_rear=0.0,
                    gear_request=0,
                ),
                **schedule(k),
            }
        )
        pl.advance(0.01)
    live = by_t[399]
    off = pl.state()
    assert live.sim_time == pytest.approx(off["sim_time"], abs=1e-9)
    assert live.position == off["position"] and live.velocity == off["velocity"]
    assert live.fuel_used == off["fuel_used"]
    assert off["position"] > 1.0
