"""The real controller_node process against a scripted plant/operator (helpers/controller_probe.py).

The node runs from ros2_ws/install (what `ros2 run mwm_hst_controller controller_node` starts) in
the namespace /mwm_test (all its names are relative), on a ROS_DOMAIN_ID of its own. The probe
publishes OperatorInput and MachineState and reports what came back; the currents are compared
with the plain-Python library given the same inputs.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from typing import Any

import pytest
from helpers.procs import DomainIdAllocator, ProcessGroup, ros_environment
from helpers.workspace import Workspace, require_sourced_workspace

from mwm_hst_controller.control import (
    RPM,
    ControllerParams,
    HstController,
    OperatorCommand,
    PlantFeedback,
)

NS = "/mwm_test"
STATE_TIMEOUT = 0.2


@pytest.fixture(scope="module")
def phases(workspace: Workspace, domain_ids: DomainIdAllocator) -> Iterator[dict[str, Any]]:
    require_sourced_workspace()
    domain_id = domain_ids.acquire()
    group = ProcessGroup(env=ros_environment(domain_id))
    try:
        node = group.spawn(
            [
                str(workspace.executable("mwm_hst_controller", "controller_node")),
                "--ros-args",
                "-r",
                f"__ns:={NS}",
                "-p",
                f"state_timeout_s:={STATE_TIMEOUT}",
            ],
            name="controller_node",
        )
        node.wait_for_line("controller_node ready", timeout=30)
        probe = group.spawn_python(workspace.helpers / "controller_probe.py", "--ns", NS)
        probe.wait_for_line("MATCHED", timeout=45)
        probe.wait_for_line("DONE", timeout=60)
        got: dict[str, Any] = {}
        for line in probe.lines:
            if line.startswith("RESULT "):
                item = json.loads(line[len("RESULT ") :])
                got[item["phase"]] = item
        got["node_output"] = node.output
        yield got
    except TimeoutError as exc:
        pytest.fail(
            f"controller node test did not complete: {exc}\n{group.report()}", pytrace=False
        )
    finally:
        group.stop_all()
        domain_ids.release(domain_id)


def library_output(rpm: float, params: ControllerParams | None = None) -> dict[str, float]:
    c = HstController(params or ControllerParams())
    op = OperatorCommand(drive_mode=0, direction=1, accelerator_pedal=1.0)
    out = c.update(0.0, op, PlantFeedback(engine_speed=rpm * RPM, velocity=1.0, gear=1))
    return out.command_kwargs()


def assert_cmd_matches(cmd: dict[str, Any], expected: dict[str, Any]) -> None:
    for key in ("pump_current_a", "pump_current_b", "motor_current", "engine_speed_request"):
        assert cmd[key] == pytest.approx(expected[key], abs=1e-9), key
    assert cmd["gear_request"] == expected["gear_request"]
    assert cmd["brake_torque_front"] == pytest.approx(expected["brake_torque_front"])
    assert cmd["brake_torque_rear"] == pytest.approx(expected["brake_torque_rear"])


@pytest.mark.ros_graph
def test_safe_before_first_machine_state(phases: dict[str, Any]) -> None:
    ph = phases["prestate"]
    cmd = ph["cmd"]
    assert cmd["pump_current_a"] == 0.0 and cmd["pump_current_b"] == 0.0
    assert cmd["motor_current"] == 0.0
    assert cmd["brake_torque_front"] == 3000.0 and cmd["brake_torque_rear"] == 3000.0
    assert cmd["engine_speed_request"] == pytest.approx(850.0 * RPM)
    assert ph["diag"]["level"] == 2 and "plant state stale" in ph["diag"]["message"]
    assert ph["status"]["plant_state_stale"] is True
    assert cmd["park_brake_release"] is False  # the spring applies the park brake


@pytest.mark.ros_graph
def test_currents_match_library(phases: dict[str, Any]) -> None:
    cmd = phases["drive"]["cmd"]
    assert_cmd_matches(cmd, library_output(1600.0))
    assert cmd["park_brake_release"] is True  # controlling: the park brake released
    assert cmd["pump_current_a"] == pytest.approx(0.820)
    assert cmd["motor_current"] == pytest.approx(0.320)
    cmd2 = phases["drive2000"]["cmd"]
    assert_cmd_matches(cmd2, library_output(2000.0))
    assert 0.320 < cmd2["motor_current"] < 0.594
    st = phases["drive"]["status"]
    assert st["plant_state_stale"] is False
    assert st["direction"] == 1 and st["drive_mode"] == 0
    assert st["duty_pump_a"] == pytest.approx(0.820 * 14.20 / 24.0)
    assert phases["drive"]["diag"]["level"] == 0


@pytest.mark.ros_graph
def test_nan_operator_input_rejected_output_unchanged(phases: dict[str, Any]) -> None:
    before = phases["drive2000"]
    after = phases["nan"]
    assert before["status"]["rejected_inputs"] == 0
    assert after["status"]["rejected_inputs"] >= 1
    assert after["cmd"] == before["cmd"]  # last good input kept
    assert int(after["diag"]["values"]["rejected_inputs"]) >= 1


@pytest.mark.ros_graph
def test_parameter_changes_validated(phases: dict[str, Any]) -> None:
    bad = phases["param_bad"]
    assert bad["result"]["successful"] is False
    assert "brake.inching_end" in bad["result"]["reason"]
    assert_cmd_matches(bad["cmd"], library_output(1600.0))
    ok = phases["param_ok"]
    assert ok["result"]["successful"] is True
    p = ControllerParams()
    p2 = dataclasses.replace(p, normal=dataclasses.replace(p.normal, n_ps_rpm=1500.0))
    assert_cmd_matches(ok["cmd"], library_output(1600.0, p2))
    assert ok["cmd"]["motor_current"] > 0.33  # secondary regulation already at 1600 rpm


@pytest.mark.ros_graph
def test_stale_plant_state_gives_safe_output(phases: dict[str, Any]) -> None:
    ph = phases["stale"]
    assert ph["safe_after"] is not None, "outputs never became safe"
    # the timeout plus one 10 ms tick, with slack for scheduling on a loaded VM
    assert ph["safe_after"] <= STATE_TIMEOUT + 0.15
    assert ph["safe_after"] >= STATE_TIMEOUT - 0.05  # not before the timeout either
    cmd = ph["cmd"]
    assert cmd["brake_torque_front"] == 3000.0
    assert cmd["park_brake_release"] is False
    assert ph["diag"]["level"] == 2 and ph["diag"]["message"] == "plant state stale"


@pytest.mark.ros_graph
def test_operator_timeout_neutral_hold_and_park_brake(phases: dict[str, Any]) -> None:
    lost = phases["op_lost"]
    cmd = lost["cmd"]
    assert cmd["park_brake_release"] is False
    assert cmd["pump_current_a"] == 0.0 and cmd["pump_current_b"] == 0.0
    assert cmd["brake_torque_front"] == 3000.0 and cmd["brake_torque_rear"] == 3000.0
    assert lost["diag"]["level"] == 1
    assert lost["diag"]["message"] == "operator input timeout: neutral, hold brake, park brake"
    assert lost["diag"]["values"]["park_brake_release"] == "False"
    back = phases["op_back"]
    assert back["cmd"]["park_brake_release"] is True
    assert back["diag"]["values"]["operator_input_timeout"] == "False"


@pytest.mark.ros_graph
def test_node_logs_its_parameters(phases: dict[str, Any]) -> None:
    out = phases["node_output"]
    assert "normal.n_ps_rpm: 1600.0" in out
    assert "params_file:" in out and "controller.yaml" in out
