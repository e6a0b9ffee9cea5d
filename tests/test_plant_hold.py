"""plant_node in real time: a lost commander ends with the machine held on a 25 % grade (the park
brake), and an emergency stop with an over-range brake request applies the maximum brake."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

from mwm_interfaces.msg import WorkEnvironment

pytestmark = pytest.mark.ros_graph

GRADE_25 = math.atan(0.25)  # 0.2450 rad
RPM = math.pi / 30.0
# [s] machine time held: the live wiring (watchdog -> park brake); the 60 s hold of the physics
# is src/mwm_plant/test/test_park_brake.py (offline, exact). Creep without the brake: 14 mm/s.
HOLD_S = 10.0


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[RosProbe]:
    p = RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/h1")
    yield p
    p.close()


def test_killed_commander_leaves_the_machine_held_on_25_percent(
    procs: ProcessGroup, workspace: Workspace, probe: RosProbe
) -> None:
    """Drive up the grade for 3 s, then stop publishing as a killed controller or bridge does:
    after the 0.1 s watchdog the pump returns to neutral and the park brake engages (0.5 s);
    from then on the machine does not move by 1 cm in 10 s of machine time (the 60 s hold of the
    physics itself: src/mwm_plant/test/test_park_brake.py). Without the park
    brake it crept back 0.14 m in 10 s (issue 11)."""
    spawn_node(
        procs,
        workspace,
        "mwm_plant",
        "plant_node",
        "/h1",
        {"command_timeout_s": 0.1, "environment.slope_rad": GRADE_25},
    )
    probe.wait_for(lambda: len(probe.states) > 5 and probe.pub_cmd.get_subscription_count() > 0)
    assert probe.states[-1].slope == pytest.approx(GRADE_25)
    assert probe.states[-1].park_brake_applied  # no commander yet: applied
    drive = dict(
        pump_current_a=0.75,
        engine_speed_request=2000 * RPM,
        gear_request=1,
        park_brake_release=True,
    )
    probe.spin_for(3.0, action=lambda: probe.publish_command(**drive))
    moving = probe.states[-1]
    assert moving.velocity > 0.3 and not moving.park_brake_applied
    t_loss = moving.sim_time
    # stopped and held: 2 s after the loss (watchdog + pump to neutral + engage time)
    probe.wait_for(lambda: probe.states[-1].sim_time > t_loss + 2.0, timeout=10)
    held = probe.states[-1]
    assert held.park_brake_applied and held.park_brake_torque == pytest.approx(20000.0)
    assert held.pump_displacement_ratio == pytest.approx(0.0, abs=1e-3)
    probe.wait_for(lambda: probe.states[-1].sim_time > held.sim_time + HOLD_S, timeout=HOLD_S + 15)
    after = [s for s in probe.states if s.sim_time >= held.sim_time]
    drift = max(abs(s.position - held.position) for s in after)
    print(f"held at {held.position:.4f} m; largest drift over {HOLD_S:g} s: {drift * 1e3:.4f} mm")
    assert after[-1].sim_time - held.sim_time >= HOLD_S
    assert drift < 0.01
    d = probe.last_diag()
    assert d["command_timeout"] == "True" and d["park_brake_applied"] == "True"


def test_emergency_stop_over_range_brake_applies_the_maximum(
    procs: ProcessGroup, workspace: Workspace, probe: RosProbe
) -> None:
    """HCMD1 0 mA + HCMD2 25 kN m (above the 20 kN m limit) used to be rejected as a whole
    (0 N m). Now the brake torques saturate at 20 kN m, the rest of the command applies, the
    machine stops, and diagnostics count the saturation per field."""
    spawn_node(procs, workspace, "mwm_plant", "plant_node", "/h1", {"command_timeout_s": 0.5})
    probe.wait_for(lambda: len(probe.states) > 5 and probe.pub_cmd.get_subscription_count() > 0)
    drive = dict(
        pump_current_a=0.8,
        engine_speed_request=2000 * RPM,
        gear_request=1,
        park_brake_release=True,
    )
    probe.spin_for(4.0, action=lambda: probe.publish_command(**drive))
    assert probe.states[-1].velocity > 0.8
    estop = dict(brake_torque_front=25000.0, brake_torque_rear=25000.0, park_brake_release=True)
    probe.spin_for(0.2, action=lambda: probe.publish_command(**estop))
    assert max(s.front_brake_torque for s in probe.states[-15:]) == pytest.approx(20000.0)
    probe.spin_for(1.5, action=lambda: probe.publish_command(**estop))
    st = probe.states[-1]
    assert abs(st.velocity) < 1e-3
    assert not st.park_brake_applied  # the service brakes alone stopped it
    d = probe.last_diag()
    assert int(d["clamped.brake_torque_front"]) > 10 and int(d["clamped.brake_torque_rear"]) > 10
    assert d["rejected_commands"] == "0"
    assert int(d["actuator_command.received"]) > 400 and d["actuator_command.lost"] == "0"
    # the environment (0.45 rad, 14 t) on the topic: rejected, counted, not applied
    env = WorkEnvironment(slope=0.45, surface="field_path_dry", payload_mass=14000.0)
    env.rolling_resistance = -1.0
    probe.wait_for(lambda: probe.pub_env.get_subscription_count() > 0)
    probe.pub_env.publish(env)
    probe.wait_for(lambda: probe.last_diag().get("rejected_environment") == "1", timeout=5)
    st = probe.states[-1]
    assert st.slope == 0.0 and st.payload_mass == 0.0
    assert "work_environment" in probe.last_diag()["_message"]
