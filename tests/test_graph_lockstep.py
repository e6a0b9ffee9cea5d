"""plant_node and controller_node in lockstep: the live graph equals the offline library.

The probe plays the scenario driver of the lockstep contract: for every machine_state(t_k) it
publishes operator_input stamped t_k. The controller answers with actuator_command(t_k), the plant
advances. The same operator sequence through Plant + HstController in this process must give the
same machine, to the last bit.
"""

from __future__ import annotations

import pytest
from helpers.lockstep import StampedAnswers, offline_run, operator_input
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

from mwm_hst_controller.control import OperatorCommand

pytestmark = pytest.mark.ros_graph
TICKS = 600


def operator(k: int) -> OperatorCommand:
    if k < 300:
        return OperatorCommand(direction=1, accelerator_pedal=0.7)
    if k < 450:
        return OperatorCommand(direction=1, accelerator_pedal=0.2, brake_pedal=0.5)
    return OperatorCommand(direction=-1, accelerator_pedal=0.5)


def test_plant_and_controller_lockstep_equal_offline(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    ns = "/ls"
    spawn_node(
        procs,
        workspace,
        "mwm_plant",
        "plant_node",
        ns,
        {"lockstep": True, "lockstep_min_subscribers": 2},
    )
    spawn_node(
        procs,
        workspace,
        "mwm_hst_controller",
        "controller_node",
        ns,
        {"lockstep": True, "use_sim_time": True},
    )
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns=ns) as probe:
        drive = StampedAnswers(probe, lambda k: operator_input(operator(k)), probe.pub_op.publish)
        probe.wait_for(lambda: len(drive.sent) > TICKS, timeout=180, action=drive, every=0.001)
        live = {round(s.sim_time * 100): s for s in probe.states}

    off = offline_run(operator, TICKS)
    s = live[TICKS]
    assert off["position"] > 2.0  # it drove, braked and reversed
    assert s.sim_time == pytest.approx(off["sim_time"], abs=1e-9)
    assert (s.position, s.velocity, s.fuel_used, s.engine_speed) == (
        off["position"],
        off["velocity"],
        off["fuel_used"],
        off["engine_speed"],
    )
