"""The scenario driver node live: plant_node + controller_node + driver_node from the install.

Lockstep (deterministic sim time): the driver's summary equals the offline ``mwm-sim run`` of the
same scenario bit for bit (fuel, time, distance, stops), in both drive modes. Real time: the
cycle completes and stops at its marks. The whole catalogue live takes about 20 minutes: it is
in ``src/mwm_cycles/benchmarks/bench_cycles.py --live``, not here.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario

KEYS = ("fuel_l", "cycle_time_s", "distance_m", "max_speed_m_s", "max_stop_error_m", "stops")


def start_graph(
    procs: ProcessGroup,
    ws: Workspace,
    scenario: str,
    mode: str,
    summary: Path,
    *,
    lockstep: bool,
    ns: str = "/cyc",
) -> int:
    ros = ["--ros-args", "-r", f"__ns:={ns}"]
    sim = ["-p", "use_sim_time:=true"] if lockstep else []
    ls = "true" if lockstep else "false"
    plant = [str(ws.executable("mwm_plant", "plant_node")), *ros, "-p", f"lockstep:={ls}"]
    if lockstep:
        plant += ["-p", "lockstep_min_subscribers:=2", "-p", "lockstep_wait_environment:=true"]
    procs.spawn(plant, name="plant").wait_for_line("plant_node ready", timeout=60)
    ctl = [str(ws.executable("mwm_hst_controller", "controller_node")), *ros, *sim]
    ctl += ["-p", f"lockstep:={ls}"]
    if lockstep:
        ctl += ["-p", "lockstep_wait_operator:=true"]
    procs.spawn(ctl, name="controller").wait_for_line("controller_node ready", timeout=60)
    drv = [str(ws.executable("mwm_cycles", "driver_node")), *ros, *sim]
    drv += ["-p", f"scenario:={scenario}", "-p", f"drive_mode:={mode}", "-p", f"lockstep:={ls}"]
    drv += ["-p", f"summary_file:={summary}"]
    driver = procs.spawn(drv, name="driver")
    driver.wait_for_line("driver_node ready", timeout=60)
    return driver.wait(timeout=240)


@pytest.mark.ros_graph
@pytest.mark.timeout(300)
# normal mode forward and reverse; the optimal mode live: tests/test_graph_cycle.py (Mode B)
@pytest.mark.parametrize(("scenario", "mode"), [("tinker_fwd_rev", "normal")])
def test_lockstep_equals_offline(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path, scenario: str, mode: str
) -> None:
    summary = tmp_path / "summary.json"
    code = start_graph(procs, workspace, scenario, mode, summary, lockstep=True)
    assert code == 0
    live = json.loads(summary.read_text())
    off = run_scenario(load_scenario(scenario), mode).summary
    assert live["status"] == "completed"
    assert live["live"]["lockstep"] is True
    for k in KEYS:
        assert live[k] == off[k], k
    assert live["energy_kj"] == off["energy_kj"]


FAULTY = """extends: kick_down
name: kick_down_faulty
time_limit_s: 20
segments:
  - {name: idle, duration_s: 0.5, direction: neutral}
  - {name: kick-down, duration_s: 3, pedal: 1.0, ramp_s: 0.1, gear: 1, stop: true}
faults:
  - {fault: d8.short, from_s: 2, to_s: 3}
  - {fault: leakage.factor, value: 200, from_m: 1}
  - {fault: engine_speed.noise, value: 5, when: {signal: velocity, above: 0.5}}
"""


@pytest.mark.ros_graph
@pytest.mark.timeout(300)
def test_scenario_faults_lockstep_equal_offline(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path
) -> None:
    """Faults by time (a coil), path (leakage) and trigger (engine speed sensor noise, which
    the controller reads): the live graph applies them at the same ticks as the offline run,
    equal to the last bit."""
    path = tmp_path / "kick_down_faulty.yaml"
    path.write_text(FAULTY, encoding="utf-8")
    summary = tmp_path / "summary.json"
    assert start_graph(procs, workspace, str(path), "optimal", summary, lockstep=True) == 0
    live = json.loads(summary.read_text())
    res = run_scenario(load_scenario(path), "optimal")
    off = res.summary
    assert live["status"] == "completed"
    assert set(res.columns["active_faults"]) >= {
        "engine_speed.noise=5;d8.short;leakage.factor=200",
        "engine_speed.noise=5;leakage.factor=200",
    }
    for k in KEYS:
        assert live[k] == off[k], k
    assert live["energy_kj"] == off["energy_kj"]
    # the faults cost distance: a leak of 200 x the rated one (from 1 m on) slows it down
    plain = FAULTY.split("faults:")[0]
    path.write_text(plain, encoding="utf-8")
    ok = run_scenario(load_scenario(path), "optimal").summary
    assert off["distance_m"] < 0.8 * ok["distance_m"]


@pytest.mark.ros_graph
@pytest.mark.timeout(120)
def test_answers_each_state_and_repeats_alike(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    """The contract seen from a fake plant: one work_environment and one operator_input per
    machine_state, stamped like it; the same stamp again gets the same answer; the
    environment follows the state (path 14 m of Mode B: the 2000 N loading force)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy

    from mwm_interfaces.msg import MachineState, OperatorInput, WorkEnvironment
    from mwm_plant.physics import Plant
    from mwm_plant.plant_node import state_to_msg

    drv = [str(workspace.executable("mwm_cycles", "driver_node")), "--ros-args"]
    drv += ["-r", "__ns:=/dup", "-p", "scenario:=mode_b", "-p", "lockstep:=true"]
    procs.spawn(drv, name="driver").wait_for_line("driver_node ready", timeout=60)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        node = Node("fake_plant", namespace="/dup", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        qos = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
        envs: list[WorkEnvironment] = []
        ops: list[OperatorInput] = []
        node.create_subscription(WorkEnvironment, "work_environment", envs.append, qos)
        node.create_subscription(OperatorInput, "operator_input", ops.append, qos)
        pub = node.create_publisher(MachineState, "machine_state", qos)

        def spin_until(cond: Any, timeout: float = 20.0) -> None:
            end = time.monotonic() + timeout
            while not cond():
                assert time.monotonic() < end, "timed out"
                ex.spin_once(timeout_sec=0.02)

        spin_until(
            lambda: (
                pub.get_subscription_count() > 0
                and node.count_publishers("/dup/operator_input") > 0
            )
        )
        time.sleep(0.3)  # the driver's publishers match our subscriptions
        ex.spin_once(timeout_sec=0.1)
        st = Plant().state()

        def send(k: int, distance: float) -> None:
            msg = state_to_msg(dict(st, distance=distance, sim_time=k * 0.01), MachineState())
            msg.header.stamp.sec, msg.header.stamp.nanosec = 0, k * 10_000_000
            pub.publish(msg)

        send(0, 0.0)
        spin_until(lambda: len(envs) >= 1 and len(ops) >= 1)
        send(0, 0.0)  # the same tick again
        spin_until(lambda: len(envs) >= 2 and len(ops) >= 2)
        send(1, 14.0)
        spin_until(lambda: len(envs) >= 3 and len(ops) >= 3)
        ex.spin_once(timeout_sec=0.3)
        assert len(envs) == 3 and len(ops) == 3  # exactly one of each per state
        assert [e.header.stamp.nanosec for e in envs] == [0, 0, 10_000_000]
        assert [o.header.stamp.nanosec for o in ops] == [0, 0, 10_000_000]
        assert envs[0] == envs[1] and ops[0] == ops[1]
        assert envs[0].surface == "field_path_dry" and envs[0].loading_force == 0.0
        assert ops[0].direction == 1 and ops[0].drive_mode == 0
        assert envs[2].loading_force == 2000.0 and envs[2].payload_mass == 0.0
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.ros_graph
@pytest.mark.timeout(300)
def test_real_time_completes(procs: ProcessGroup, workspace: Workspace, tmp_path: Path) -> None:
    summary = tmp_path / "summary.json"
    code = start_graph(procs, workspace, "kick_down", "normal", summary, lockstep=False)
    assert code == 0
    live = json.loads(summary.read_text())
    off = run_scenario(load_scenario("kick_down"), "normal").summary
    assert live["status"] == "completed" and live["live"]["lockstep"] is False
    # wall-clock timing: not bit for bit, but the same cycle
    assert live["distance_m"] == pytest.approx(off["distance_m"], rel=0.1)
    assert live["fuel_l"] == pytest.approx(off["fuel_l"], rel=0.1)
