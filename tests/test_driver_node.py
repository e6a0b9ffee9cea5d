"""The scenario driver node live: plant_node + controller_node + driver_node from the install.

Lockstep (deterministic sim time): the driver's summary equals the offline ``mwm-sim run`` of the
same scenario bit for bit (fuel, time, distance, stops), in both drive modes. Real time: the
cycle completes and stops at its marks. The whole catalogue live takes about 20 minutes: it is
in ``src/mwm_cycles/benchmarks/bench_cycles.py --live``, not here.
"""

from __future__ import annotations

import json
from pathlib import Path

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
@pytest.mark.parametrize(("scenario", "mode"), [("kick_down", "optimal"), ("mode_b", "normal")])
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
