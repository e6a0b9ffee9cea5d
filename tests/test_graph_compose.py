"""`mwm-graph --compose`: plant, controller and driver in one process with one executor
(`mwm_bringup.compose`). The lockstep through the composed nodes equals the offline library run
of the same scenario bit for bit, as the separate processes do (tests/test_driver_node.py); a
bad option or node parameter is one line and exit code 2, before any node spins."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

from mwm_bringup.graph import GraphConfig
from mwm_bringup.run import main as graph_main
from mwm_bringup.run import run_graph
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario

KEYS = ("fuel_l", "cycle_time_s", "distance_m", "max_speed_m_s", "max_stop_error_m", "stops")


@pytest.mark.ros_graph
@pytest.mark.timeout(200)
def test_composed_lockstep_equals_offline(
    ros_env: dict[str, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for k, v in ros_env.items():
        monkeypatch.setenv(k, v)
    summary = tmp_path / "summary.json"
    cfg = GraphConfig(
        namespace="/comp",
        scenario="tinker_fwd_rev",
        drive_mode="normal",
        compose=True,
        summary_file=str(summary),
    )
    logs = tmp_path / "logs"
    assert run_graph(cfg, timeout=150, log_dir=logs, quiet=True) == 0
    # one process for the three nodes: its log has all three, there is no other
    assert sorted(p.name for p in logs.iterdir()) == ["composition.log"]
    text = (logs / "composition.log").read_text()
    for node in ("plant_node", "controller_node", "driver_node"):
        assert f"[comp.{node}]: {node} ready" in text
    live = json.loads(summary.read_text())
    off = run_scenario(load_scenario("tinker_fwd_rev"), "normal").summary
    assert live["status"] == "completed" and live["live"]["lockstep"] is True
    assert off["distance_m"] > 5.0  # it drove forward and back
    for k in KEYS:
        assert live[k] == off[k], k
    assert live["energy_kj"] == off["energy_kj"]


def test_compose_with_real_time_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert graph_main(["--compose", "--real-time"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("mwm-graph: --compose runs the lockstep only") and "--real-time" in err


@pytest.mark.parametrize(
    ("args", "start"),
    [
        # a node's own parameter error, naming the node of the composed process
        (
            ["--node", "mwm_plant/plant_node", "--ros-args", "-p", "rate_hz:=0.0"],
            "composition: plant_node: rate_hz",
        ),
        (
            ["--node", "mwm_cycles/driver_node", "--ros-args", "-p", "scenario:=nowhere"],
            "composition: driver_node: scenario",
        ),
        (["--node", "mwm_plant/nope"], "composition: --node 'mwm_plant/nope': not a composable"),
        (["--executor", "fast"], "composition: --executor 'fast': must be one of events, single"),
        ([], "composition: no --node given"),
    ],
)
def test_composition_errors_are_one_line(
    workspace: Workspace, ros_env: dict[str, str], args: list[str], start: str
) -> None:
    exe = str(workspace.executable("mwm_bringup", "composition"))
    res = subprocess.run(
        [exe, *args], env=ros_env, capture_output=True, text=True, timeout=60, check=False
    )
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith(start), res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


@pytest.mark.ros_graph
@pytest.mark.timeout(60)
@pytest.mark.parametrize("end", ["SIGTERM", "duration"])
def test_composition_without_driver_ends_cleanly(
    procs: ProcessGroup, workspace: Workspace, end: str
) -> None:
    """Plant and controller composed, no driver: the lockstep ticks until a stop signal (the
    EventsExecutor's own spin would not end on it), or until plant_node's lockstep_duration_s;
    exit 0 within seconds, no exception through the executor."""
    exe = str(workspace.executable("mwm_bringup", "composition"))
    duration = ["-p", "lockstep_duration_s:=1.0"] if end == "duration" else []
    args = [exe, "--node", "mwm_plant/plant_node", "--ros-args", "-r", "__ns:=/sig"]
    args += ["-p", "lockstep:=true", *duration, "--node", "mwm_hst_controller/controller_node"]
    args += ["--ros-args", "-r", "__ns:=/sig", "-p", "lockstep:=true", "-p", "use_sim_time:=true"]
    args += ["-p", "lockstep_wait_operator:=false"]
    proc = procs.spawn(args, name="composition")
    proc.wait_for_line("starting at t = 0", timeout=40)
    if end == "SIGTERM":
        os.kill(proc.popen.pid, signal.SIGTERM)
    assert proc.wait(timeout=10) == 0, proc.output
    if end == "duration":
        assert "lockstep: 1.0 s done" in proc.output
    assert "Traceback" not in proc.output and "Exception in" not in proc.output
