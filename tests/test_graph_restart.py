"""A lockstep plant restart (issue 11, finding 4), with the real nodes.

plant_node, controller_node and driver_node run Mode B in lockstep; plant_node is killed
(SIGKILL) after t = 1 s and started again: the new plant begins at t = 0. The driver must end the
run with one clear line and exit code 1 (not wait for ever), and the controller must follow the
reset: the new run's t_k are computed afresh, never answered from the old run's cache (which
holds the last 50 ms before the kill). The probe then plays the driver of the new run; the live
machine after 2 s equals the offline library bit for bit.
"""

from __future__ import annotations

import re
import signal

import pytest
from helpers.lockstep import StampedAnswers, key_of, offline_run, operator_input
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

from mwm_hst_controller.control import OperatorCommand

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(240)]
KILL_AT = 1.0  # [s] machine time of the old run at the kill
TICKS = 200  # ticks of the new run compared with the offline library (2 s)


def operator(k: int) -> OperatorCommand:
    """The new run's operator: not Mode B's, so that an old cached command would show."""
    if k < 120:
        return OperatorCommand(direction=1, accelerator_pedal=0.9)
    return OperatorCommand(direction=1, accelerator_pedal=0.3, brake_pedal=0.2)


def test_plant_restart_ends_driver_and_controller_follows(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/rs"
    plant_args = {"lockstep": True, "lockstep_min_subscribers": 3}
    plant = spawn_node(
        procs,
        workspace,
        "mwm_plant",
        "plant_node",
        ns,
        {**plant_args, "lockstep_wait_environment": True},
    )
    sim = {"lockstep": True, "use_sim_time": True}
    ctl = spawn_node(procs, workspace, "mwm_hst_controller", "controller_node", ns, sim)
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        driver = spawn_node(
            procs, workspace, "mwm_cycles", "driver_node", ns, {**sim, "scenario": "mode_b"}
        )
        probe.wait_for(lambda: probe.states and probe.states[-1].sim_time >= KILL_AT, timeout=90)
        plant.popen.send_signal(signal.SIGKILL)
        plant.wait(timeout=10)
        n_old = len(probe.states)
        probe.spin_for(0.3)
        t_old = max(s.sim_time for s in probe.states)
        assert KILL_AT <= t_old < TICKS * 0.01 - 0.1  # the old cache lies inside the new run
        assert driver.running, driver.output  # the driver waits for the plant

        # the new plant: starts at t = 0; the probe (not the driver) gives its operator input
        spawn_node(procs, workspace, "mwm_plant", "plant_node", ns, plant_args)
        code = driver.wait(timeout=30)
        assert code == 1, driver.output
        aborted = [ln for ln in driver.lines if "run aborted" in ln]
        assert len(aborted) == 1 and "machine time went backwards" in aborted[0], driver.output
        m = re.search(r"from (\d+\.\d+) s to 0\.000 s", aborted[0])
        assert m is not None, aborted[0]
        assert t_old - 0.05 <= float(m.group(1)) <= t_old + 5e-4  # its last state before the kill

        drive = StampedAnswers(
            probe, lambda k: operator_input(operator(k)), probe.pub_op.publish, start=n_old
        )
        probe.wait_for(lambda: len(drive.sent) > TICKS, timeout=120, action=drive, every=0.001)
        live = {key_of(s): s for s in probe.states[n_old:]}
        probe.wait_for(lambda: bool(probe.last_diag("HST controller")), timeout=10)
        resets = int(probe.last_diag("HST controller")["plant_resets"])
    assert ctl.running, ctl.output

    off = offline_run(operator, TICKS)
    s = live[TICKS * 10_000_000]
    assert off["position"] > 1.0
    assert (s.position, s.velocity, s.fuel_used, s.engine_speed) == (
        off["position"],
        off["velocity"],
        off["fuel_used"],
        off["engine_speed"],
    )
    assert resets == 1
