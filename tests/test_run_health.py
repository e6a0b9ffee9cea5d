"""The health verdict of a run (mwm_bringup.health): the bounds against hand-made diagnostics,
and a live real-time graph whose controller is stopped (SIGSTOP) for 0.5 s: the plant's
watchdog expires, mwm-graph reports the run degraded with that reason in its summary line,
its JSON summary and its exit code 3. (A clean lockstep run judged 'ok':
tests/test_graph_cycle.py, from its recording.)"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup

from mwm_bringup.health import BOUNDS, EXIT_DEGRADED, Health, exit_code, judge

PLANT = "/plant_node: plant"
BRIDGE = "/can_bridge_node: command timeout"


def plant(sim: float, states: int, **kw: int) -> dict[str, str]:
    v = {"sim_time_s": f"{sim:.3f}", "states_published": str(states)}
    v.update({k: str(x) for k, x in kw.items()})
    return v


def test_a_clean_real_time_run_is_ok() -> None:
    h = Health(lockstep=False)
    for i in range(6):  # 1 Hz diagnostics, machine time keeps up with wall time
        h.add(10.0 + i, PLANT, plant(1.0 + i, 100 * (i + 1), overruns=0, command_timeouts=0))
    v = h.verdict(end=16.0)
    assert v["verdict"] == "ok" and v["reasons"] == [] and exit_code(v) == 0
    # the last sample before 16 - 1.5 s is the one at 14 s: 4 s of machine time in 4 s wall
    assert v["criteria"]["real_time_factor"]["value"] == pytest.approx(1.0)
    assert v["criteria"]["lockstep_timeouts"]["judged"] is False  # a lockstep criterion


def test_degraded_with_every_reason() -> None:
    h = Health(lockstep=False)
    h.add(0.0, PLANT, plant(0.0, 0))
    # 4 s wall, 3.6 s machine time: RTF 0.9; 1000 states: 1 % = 10 overruns allowed
    h.add(4.0, PLANT, plant(3.6, 1000, overruns=11, command_timeouts=2, lockstep_timeouts=7))
    h.add(4.0, BRIDGE, {"HCMD1.timeouts": "12", "HCMD1.timeout_ms": "30", "TSC1.timeouts": "3"})
    h.add(4.0, "/controller_node: HST controller", {"machine_state_lost": "2"})
    v = h.verdict()
    assert v["verdict"] == "degraded" and exit_code(v) == EXIT_DEGRADED
    assert v["reasons"] == [
        "overruns 11 > 10 (1 % of the states = 10 of 1000)",
        "messages lost 2 > 1 (0.1 % of the states = 1 of 1000)",
        "watchdog timeouts 2 > 0",
        # TSC1.timeouts without TSC1.timeout_ms is no command stream of the bridge
        "bridge command timeouts 12 > 0",
        "real-time factor 0.900 outside 1 +- 0.05",
    ]


def test_frames_the_bridge_lost_at_the_bus_degrade_the_run() -> None:
    """The `can bus` item: the kernel's receive drops, transmit drops and bus losses summed;
    on the hub the kernel counter is 'n/a' and counts nothing."""
    bus = "/can_bridge_node: can bus"
    h = Health(lockstep=False)
    h.add(1.0, bus, {"rx_kernel_dropped": "n/a", "tx_dropped_full": "0", "bus_lost": "0"})
    assert h.figures()["bridge_frames_dropped"] == 0 and h.verdict()["verdict"] == "ok"
    h.add(2.0, bus, {"rx_kernel_dropped": "40", "tx_dropped_full": "3", "tx_dropped_down": "2"})
    h.add(2.0, bus.replace("can bus", "receive queue"), {"tx_dropped_full": "100"})  # not it
    v = h.verdict()
    assert v["reasons"] == ["bridge frames dropped 45 > 0"]
    assert Health(lockstep=True).figures()["bridge_frames_dropped"] is None  # no bridge


def test_lockstep_judges_gaps_and_timeouts_not_the_clock() -> None:
    h = Health(lockstep=True)
    h.add(0.0, PLANT, plant(0.0, 0))
    h.add(3.0, PLANT, plant(30.0, 3000, overruns=50, lockstep_timeouts=0))  # RTF 10
    assert h.verdict()["verdict"] == "ok"
    # a message lost in lockstep is asked for again (the run stays exact): not judged
    h.add(3.5, "/controller_node: HST controller", {"machine_state_lost": "9"})
    h.add(4.0, PLANT, plant(40.0, 4000, overruns=50, lockstep_timeouts=1))
    assert h.verdict()["reasons"] == ["lockstep timeouts 1 > 0"]


def test_a_starved_bridge_timer_is_degraded() -> None:
    """Periodic frames sent more than a period late (the bridge's `transmit schedule`): 1 % of
    the states allowed, as for the plant's overruns."""
    sched = "/can_bridge_node: transmit schedule"
    h = Health(lockstep=False)
    h.add(0.0, PLANT, plant(0.0, 0))
    h.add(0.0, sched, {"tx_late": "0", "tx_lag_ms": "0.1", "tx_lag_max_ms": "0.2"})
    h.add(10.0, PLANT, plant(10.0, 1000))
    h.add(10.0, sched, {"tx_late": "10", "tx_lag_ms": "31.0", "tx_lag_max_ms": "31.0"})
    assert h.verdict()["verdict"] == "ok"  # 10 of 1000 states: at the bound
    h.add(11.0, PLANT, plant(11.0, 1100))
    h.add(11.0, sched, {"tx_late": "12", "tx_lag_ms": "45.2", "tx_lag_max_ms": "45.2"})
    v = h.verdict()
    assert v["reasons"] == ["bridge tx late 12 > 11 (1 % of the states = 11 of 1100)"]
    assert Health(lockstep=True).figures()["bridge_tx_late"] is None  # no bridge: not judged


def test_the_end_of_the_run_is_no_degradation() -> None:
    """The commanders stop with the run: timeouts in its last END_MARGIN_S do not count."""
    h = Health(lockstep=False)
    h.add(1.0, BRIDGE, {"HCMD1.timeouts": "0", "HCMD1.timeout_ms": "30"})
    h.add(9.0, BRIDGE, {"HCMD1.timeouts": "1", "HCMD1.timeout_ms": "30"})
    assert h.verdict(end=9.5)["verdict"] == "ok"
    assert h.verdict(end=None)["verdict"] == "degraded"


def test_controller_input_timeouts_count_transitions() -> None:
    h = Health(lockstep=False)
    name = "/controller_node: HST controller"
    seq = [
        ("False", "True"),
        ("True", "False"),
        ("True", "False"),
        ("True", "True"),
        ("True", "False"),
    ]
    for i, (received, timeout) in enumerate(seq):
        h.add(i, name, {"operator_input_received": received, "operator_input_timeout": timeout})
    # before the first operator input the timeout flag is no timeout; then one rise
    assert h.figures()["controller_input_timeouts"] == 1
    # live, the controller's key holds the count of inputs received (its topic counter)
    h = Health(lockstep=False)
    for i, (received, timeout) in enumerate(
        [("0", "False"), ("0", "False"), ("186", "False"), ("186", "True"), ("190", "False")]
    ):
        h.add(i, name, {"operator_input_received": received, "operator_input_timeout": timeout})
    assert h.figures()["controller_input_timeouts"] == 1


def test_bounds_are_documented_once() -> None:
    keys = [b.key for b in BOUNDS]
    assert len(keys) == len(set(keys))
    readme = (Path(__file__).resolve().parents[1] / "src" / "mwm_bringup" / "README.md").read_text()
    from mwm_bringup.health import markdown_table

    assert markdown_table() in readme  # the README table is generated from BOUNDS
    assert judge({"states": 0}, False)["verdict"] == "ok"  # nothing measured: nothing judged


def _child(parent: int, name: str) -> int | None:
    """The pid of ``parent``'s child whose command line has ``name``."""
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == parent and name in cmd:
            return int(d.name)
    return None


@pytest.mark.ros_graph
@pytest.mark.timeout(120)
def test_a_stalled_controller_degrades_a_real_time_run(procs: ProcessGroup, tmp_path: Path) -> None:
    summary = tmp_path / "summary.json"
    logs = tmp_path / "logs"
    args = [sys.executable, "-m", "mwm_bringup.run", "--real-time", "--scenario", "none"]
    args += ["--duration", "12", "--summary-file", str(summary), "--log-dir", str(logs)]
    graph = procs.spawn(args, name="mwm-graph")
    graph.wait_for_line("started mwm_hst_controller/controller_node", timeout=30)
    deadline = time.monotonic() + 30
    plant_log = logs / "plant_node.log"
    while "watchdog released" not in (plant_log.read_text() if plant_log.exists() else ""):
        assert time.monotonic() < deadline and graph.running(), graph.output
        time.sleep(0.05)
    ctl = _child(graph.pid, "controller_node")
    assert ctl is not None
    os.kill(ctl, signal.SIGSTOP)  # the controller stalls as on a loaded machine
    time.sleep(0.5)
    os.kill(ctl, signal.SIGCONT)
    assert graph.wait(60) == EXIT_DEGRADED, graph.output
    line = graph.wait_for_line("health DEGRADED")
    assert "watchdog timeouts" in line, line  # 1 (more if the machine stalls it as well)
    health = json.loads(summary.read_text())["health"]
    assert health["verdict"] == "degraded" and health["mode"] == "real time"
    assert any(r.startswith("watchdog timeouts ") for r in health["reasons"]), health
    assert health["criteria"]["watchdog_timeouts"]["value"] >= 1
