"""Kill the controller mid-run: the plant's watchdog takes the pump to neutral within its
timeout and the machine comes to rest (real-time graph: plant_node + controller_node)."""

from __future__ import annotations

import signal
import time
from typing import Any

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe, spin_until
from helpers.workspace import Workspace

from mwm_interfaces.msg import OperatorInput

pytestmark = pytest.mark.ros_graph
TIMEOUT = 0.1


def test_killed_controller_pump_neutral_machine_at_rest(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/wd"
    spawn_node(procs, workspace, "mwm_plant", "plant_node", ns, {"command_timeout_s": TIMEOUT})
    ctl = spawn_node(procs, workspace, "mwm_hst_controller", "controller_node", ns)
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        drive = probe.operator_sender(OperatorInput(direction=1, accelerator_pedal=0.8))
        probe.wait_for(
            lambda: probe.states and probe.commands and probe.states[-1].velocity > 1.0,
            timeout=60,
            action=drive,
        )
        assert probe.states[-1].pump_displacement_ratio > 0.5
        ctl.popen.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        last_cmd = len(probe.commands)
        n0 = len(probe.states)
        probe.spin_for(6.0, action=drive)
        assert len(probe.commands) - last_cmd <= 1  # the controller is gone
        after = probe.states[n0:]
        # the first state after the kill that shows the watchdog: pump demand falling
        z0 = after[0].pump_displacement_ratio
        t_sim0 = after[0].sim_time
        falling = next(s for s in after if s.pump_displacement_ratio < z0 - 1e-3)
        assert falling.sim_time - t_sim0 <= TIMEOUT + 0.05
        assert after[-1].pump_displacement_ratio == pytest.approx(0.0, abs=1e-3)
        assert abs(after[-1].velocity) < 0.05
        assert time.monotonic() - t_kill < 10
        d = probe.last_diag()
        assert d["command_timeout"] == "True" and int(d["command_timeouts"]) >= 1


def test_silent_cab_neutral_and_hold(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    """The operator input stops (cab unplugged) while driving: after operator_timeout_s the
    controller goes to neutral, the machine stops and the hold brake holds it."""
    ns = "/cab"
    spawn_node(procs, workspace, "mwm_plant", "plant_node", ns)
    spawn_node(
        procs, workspace, "mwm_hst_controller", "controller_node", ns, {"operator_timeout_s": 0.5}
    )
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        drive = probe.operator_sender(OperatorInput(direction=1, accelerator_pedal=0.8))
        probe.wait_for(
            lambda: probe.states and probe.states[-1].velocity > 1.0, timeout=60, action=drive
        )
        t0 = probe.states[-1].sim_time
        probe.spin_for(6.0)  # no operator input any more
        after = [s for s in probe.states if s.sim_time > t0]
        still = [s for s in after if s.sim_time < t0 + 0.4]
        assert min(s.pump_displacement_ratio for s in still) > 0.5  # within the timeout: as before
        assert after[-1].pump_displacement_ratio == pytest.approx(0.0, abs=1e-3)
        assert abs(after[-1].velocity) < 0.01
        assert after[-1].front_brake_torque > 0.0  # the hold brake
        d = probe.last_diag("HST controller")
        assert d["operator_input_timeout"] == "True"


# --- every safe state holds the machine: 25 % grade, 10 s of machine time (issue 11, 1) ------
# (the wiring of each safe state; the 60 s hold of the physics: mwm_plant test_park_brake.py)

GRADE = 0.2450  # [rad] 25 % grade (atan 0.25)
HOLD_S = 10.0  # [s] machine time the machine must stay where it stopped
HOLD_TOL = 0.01  # [m]


def _hold_report(states: list[Any], t_from: float, full_torque: float) -> tuple[Any, float]:
    """The state at which the machine stopped after ``t_from`` (the park brake at its full
    holding torque and the machine at rest) and the largest distance from there over HOLD_S."""
    after = [s for s in states if s.sim_time > t_from]
    stop = next(
        s
        for s in after
        if s.park_brake_applied
        and s.park_brake_torque >= full_torque * (1 - 1e-9)
        and abs(s.velocity) < 1e-3
    )
    window = [s for s in after if stop.sim_time <= s.sim_time <= stop.sim_time + HOLD_S]
    assert window[-1].sim_time >= stop.sim_time + HOLD_S - 0.05, f"not {HOLD_S:g} s of machine time"
    return stop, max(abs(s.position - stop.position) for s in window)


@pytest.mark.timeout(240)
def test_safe_states_hold_the_machine_on_25_percent_grade(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    """Two machines on a 25 % grade at once (one graph each, run side by side to share the
    hold window): (a) /kill: the machine stands in neutral on the hold brake (creeping back:
    the hold torque is sized for 15 %), controller_node is killed (SIGKILL), the plant's
    watchdog applies the park brake; (b) /cab: the machine drives uphill, the operator input
    stops, after operator_timeout_s the controller commands neutral, hold brake and park brake.
    Each must stay within 1 cm of where it stopped for HOLD_S of machine time."""
    from mwm_plant.physics import load_params

    full = float(load_params()["wheels.park_brake_torque_nm"])
    env = {"environment.slope_rad": GRADE}
    spawn_node(procs, workspace, "mwm_plant", "plant_node", "/kill", env)
    ctl = spawn_node(procs, workspace, "mwm_hst_controller", "controller_node", "/kill")
    spawn_node(procs, workspace, "mwm_plant", "plant_node", "/cab", env)
    spawn_node(
        procs,
        workspace,
        "mwm_hst_controller",
        "controller_node",
        "/cab",
        {"operator_timeout_s": 0.5},
    )
    dom = int(ros_env["ROS_DOMAIN_ID"])
    with RosProbe(dom, ns="/kill") as a, RosProbe(dom, ns="/cab", name="probe_cab") as b:
        neutral = OperatorInput(direction=0)
        uphill = OperatorInput(direction=1, accelerator_pedal=0.8)
        cab_on = [True]

        def operate() -> None:
            now = a.node.get_clock().now().to_msg()
            neutral.header.stamp = now
            a.pub_op.publish(neutral)
            if cab_on[0]:
                uphill.header.stamp = now
                b.pub_op.publish(uphill)

        def creep_a() -> float:
            """(a)'s position change since t = 1 s (negative: rolled back)."""
            return a.states[-1].position - next(s for s in a.states if s.sim_time > 1.0).position

        # (a) stands in neutral, park brake released by the controller, and has crept back
        # measurably on the hold brake (its speed depends on how long it stood: wait for it);
        # (b) drives uphill
        spin_until(
            [a, b],
            lambda: (
                a.states
                and b.states
                and a.states[-1].sim_time > 2.0
                and not a.states[-1].park_brake_applied
                and creep_a() < -1e-4
                and b.states[-1].velocity > 0.5
            ),
            timeout=60,
            action=operate,
        )
        ctl.popen.send_signal(signal.SIGKILL)
        cab_on[0] = False
        t_a, t_b = a.states[-1].sim_time, b.states[-1].sim_time
        creep = creep_a()
        spin_until(
            [a, b],
            lambda: (
                a.states[-1].sim_time > t_a + HOLD_S + 3.0
                and b.states[-1].sim_time > t_b + HOLD_S + 3.0
            ),
            timeout=HOLD_S + 30,
            action=operate,  # (a): the input goes on, but nobody controls
        )
        diag_a = a.last_diag()
        diag_b = b.last_diag("HST controller")
    stop_a, moved_a = _hold_report(a.states, t_a, full)
    stop_b, moved_b = _hold_report(b.states, t_b, full)
    print(
        f"(a) controller killed at t = {t_a:.2f} s (crept {creep * 1000:.1f} mm back before): "
        f"held from t = {stop_a.sim_time:.2f} s, moved at most {moved_a * 1000:.3f} mm "
        f"in {HOLD_S:g} s; "
        f"(b) operator lost at t = {t_b:.2f} s: held from t = {stop_b.sim_time:.2f} s, "
        f"moved at most {moved_b * 1000:.3f} mm in {HOLD_S:g} s"
    )
    assert creep < -1e-4  # without the park brake it crept back on the hold brake
    assert stop_a.sim_time - t_a < 2.0 and stop_b.sim_time - t_b < 3.0
    assert moved_a <= HOLD_TOL and moved_b <= HOLD_TOL
    assert diag_a["command_timeout"] == "True" and diag_a["park_brake_applied"] == "True"
    assert diag_b["operator_input_timeout"] == "True" and diag_b["park_brake_release"] == "False"
    end_b = b.states[-1]  # neutral with the hold brake (besides the park brake)
    assert end_b.pump_displacement_ratio == pytest.approx(0.0, abs=1e-3)
    assert end_b.front_brake_torque > 0.0 and end_b.rear_brake_torque > 0.0
