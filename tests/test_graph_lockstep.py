"""plant_node and controller_node in lockstep: the live graph equals the offline library.

The probe plays the scenario driver of the lockstep contract: for every machine_state(t_k) it
publishes operator_input stamped t_k. The controller answers with actuator_command(t_k), the plant
advances. The same operator sequence through Plant + HstController in this process must give the
same machine, to the last bit.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

from mwm_common.ros_messages import to_msg
from mwm_hst_controller.control import HstController, OperatorCommand, PlantFeedback
from mwm_interfaces.msg import OperatorInput
from mwm_plant.physics import Plant

pytestmark = pytest.mark.ros_graph
TICKS = 600


def operator(k: int) -> OperatorCommand:
    if k < 300:
        return OperatorCommand(direction=1, accelerator_pedal=0.7)
    if k < 450:
        return OperatorCommand(direction=1, accelerator_pedal=0.2, brake_pedal=0.5)
    return OperatorCommand(direction=-1, accelerator_pedal=0.5)


def t_of(k: int) -> float:
    return round(k * 0.01 * 1e9) * 1e-9  # the stamp of tick k, as the nodes see it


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
        sent: dict[int, OperatorInput] = {}
        seen: list = []

        def drive() -> None:
            for s in probe.states[len(seen) :]:
                seen.append(s)
                key = s.header.stamp.sec * 10**9 + s.header.stamp.nanosec
                if key not in sent:  # the operator input of this tick, stamped with it
                    sent[key] = to_msg(replace(operator(round(key / 1e7)), stamp_ns=key))
                probe.pub_op.publish(sent[key])

        probe.wait_for(lambda: len(sent) > TICKS, timeout=180, action=drive, every=0.001)
        live = {round(s.sim_time * 100): s for s in probe.states}

    pl = Plant()
    ctl = HstController()
    for k in range(TICKS):
        st = pl.state()
        out = ctl.update(t_of(k), operator(k), PlantFeedback.from_state(st))
        pl.set_command(**out.command_kwargs())
        pl.advance(0.01)
    off = pl.state()
    s = live[TICKS]
    assert off["position"] > 2.0  # it drove, braked and reversed
    assert s.sim_time == pytest.approx(off["sim_time"], abs=1e-9)
    assert (s.position, s.velocity, s.fuel_used, s.engine_speed) == (
        off["position"],
        off["velocity"],
        off["fuel_used"],
        off["engine_speed"],
    )
