"""ECU mode of `mwm-graph` from one command: the user-space hub started by ``--can-hub``, the
CAN bridge in ECU mode pointed at it, the example ECU (``--ecu``, knowing only the DBC) drives
the machine forward and stops it; the refusals (one line, exit 2) before any node starts; a
bridge whose bus does not open fails the run promptly with its last lines; the precedence of
the bus settings (mwm_bringup.canbus)."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

from mwm_bringup.canbus import CLI, DEFAULT, FILE, HUB, PYTHON_CAN, resolve_can_bus

GRAPH = [sys.executable, "-m", "mwm_bringup.run"]
LAUNCH = Path(__file__).resolve().parents[1] / "src" / "mwm_bringup" / "launch"


def refusal(*args: str) -> str:
    """The one stderr line of a refused mwm-graph (exit code 2, nothing started)."""
    p = subprocess.run([*GRAPH, *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "started" not in p.stdout and "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    return lines[0]


def test_refusals_are_one_line_naming_the_fix() -> None:
    line = refusal("--controller", "can")
    assert "--real-time" in line and "lockstep=false" not in line
    line = refusal("--scenario", "mode_x")
    assert "no scenario 'mode_x'" in line and "mode_b" in line and "'none'" in line
    assert "--controller can" in refusal("--can-hub")
    assert "give one of them" in refusal(
        "--controller", "can", "--real-time", "--can-hub", "--can-channel", "vcan0"
    )
    # the launch file says it in its own terms
    tree = ast.parse((LAUNCH / "mwm_graph.launch.py").read_text())
    text = next(
        ast.literal_eval(n.value)
        for n in tree.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "LOCKSTEP_REFUSAL"
    )
    assert "lockstep:=false" in text


def test_bus_settings_precedence(tmp_path: Path) -> None:
    params = tmp_path / "bridge.yaml"
    params.write_text(
        "can_bridge_node:\n  ros__parameters:\n    channel: can7\n    bitrate: 500000\n"
    )
    pycan = {"interface": "kvaser", "channel": "0", "bitrate": "125000"}
    bus = resolve_can_bus("pcan", "", 0, 0, str(params), pycan)
    assert (bus.interface, bus.channel, bus.bitrate) == ("pcan", "can7", 500000)
    assert bus.sources == {"interface": CLI, "channel": FILE, "bitrate": FILE}
    bus = resolve_can_bus(pycan=pycan)
    assert (bus.interface, bus.channel, bus.bitrate) == ("kvaser", "0", 125000)
    assert set(bus.sources.values()) == {PYTHON_CAN}
    bus = resolve_can_bus(pycan={})
    assert (bus.interface, bus.channel, bus.bitrate) == ("socketcan", "vcan0", 250000)
    assert set(bus.sources.values()) == {DEFAULT}
    bus = resolve_can_bus(bitrate=500000, hub_port=54001, pycan=pycan)
    assert (bus.interface, bus.channel, bus.bitrate) == ("remote", "ws://127.0.0.1:54001/", 500000)
    assert bus.sources == {"interface": HUB, "channel": HUB, "bitrate": CLI}
    with pytest.raises(ValueError, match="bitrate"):
        resolve_can_bus(bitrate=5, pycan={})


@pytest.mark.ros_graph
@pytest.mark.timeout(90)
def test_a_bridge_without_its_bus_fails_the_run_promptly(procs: ProcessGroup) -> None:
    args = [*GRAPH, "--controller", "can", "--real-time", "--scenario", "none"]
    args += ["--can-interface", "socketcan", "--can-channel", "mwmnone0", "--no-health"]
    t0 = time.monotonic()
    graph = procs.spawn(args, name="mwm-graph")
    graph.wait_for_line("started mwm_can_bridge/can_bridge_node", timeout=30)
    t_started = time.monotonic()
    code = graph.wait(30)
    out = graph.output
    assert code == 1, out
    assert "mwm-graph: can_bridge_node exited with 2; its last output:" in out
    # its last lines: the one-line reason (Errno 97 where the kernel has no CAN, else ENODEV)
    assert "can_bridge_node: cannot open the CAN bus (interface socketcan, channel mwmnone0)" in out
    assert time.monotonic() - t_started < 20, f"{time.monotonic() - t0:.1f} s"


@pytest.mark.ros_graph
@pytest.mark.timeout(120)
def test_ecu_drives_the_machine_over_the_hub_from_one_command(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path
) -> None:
    example = workspace.repo / "src" / "mwm_can_bridge" / "examples" / "ecu_example.py"
    dbc = workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge" / "dbc"
    ecu = f"{sys.executable} {example} --interface {{interface}} --channel {{channel}}"
    ecu += f" --dbc {dbc / 'mwm_j1939.dbc'} --profile forward:3,stop:2"
    logs = tmp_path / "logs"
    args = [*GRAPH, "--controller", "can", "--real-time", "--can-hub", "--scenario", "none"]
    args += ["--ecu", ecu, "--log-dir", str(logs), "--summary-file", str(tmp_path / "s.json")]
    graph = procs.spawn(args, name="mwm-graph")
    code = graph.wait(90)
    out = graph.output
    assert code in (0, 3), out  # 3: degraded on a loaded machine, still a whole run
    assert "CAN bus remote ws://127.0.0.1:" in out and "(interface: --can-hub" in out
    assert "ECU done after" in out and "(ecu exit code 0)" in out
    reads = [json.loads(ln) for ln in (logs / "ecu.log").read_text().splitlines() if ln[:1] == "{"]
    ends = {r["phase"]: r for r in reads if r["kind"] == "phase_end"}
    # 750 mA on EDC A for 3 s: the machine drives forward (HSTS2 signed speed, CCVS1 speed)
    assert ends["forward"]["dir_speed_kmh"] > 2.0, ends
    assert ends["forward"]["speed_kmh"] == pytest.approx(ends["forward"]["dir_speed_kmh"], abs=0.5)
    # 0 mA, 3000 N m per axle and the park brake for 2 s: it stands
    assert abs(ends["stop"]["dir_speed_kmh"]) < 0.5, ends
    assert ends["stop"]["engine_rpm"] == pytest.approx(1800, abs=60)  # TSC1 1800 rpm
    health = json.loads((tmp_path / "s.json").read_text())["health"]
    assert health["verdict"] in ("ok", "degraded") and health["mode"] == "real time"
    assert health["criteria"]["bridge_command_timeouts"]["judged"] is True
