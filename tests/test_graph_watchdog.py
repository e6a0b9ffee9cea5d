"""Kill the controller mid-run: the plant's watchdog takes the pump to neutral within its
timeout and the machine comes to rest (real-time graph: plant_node + controller_node)."""

from __future__ import annotations

import signal
import time

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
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
        op = OperatorInput(direction=1, accelerator_pedal=0.8)

        def drive() -> None:
            op.header.stamp = probe.node.get_clock().now().to_msg()
            probe.pub_op.publish(op)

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
        op = OperatorInput(direction=1, accelerator_pedal=0.8)

        def drive() -> None:
            op.header.stamp = probe.node.get_clock().now().to_msg()
            probe.pub_op.publish(op)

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
