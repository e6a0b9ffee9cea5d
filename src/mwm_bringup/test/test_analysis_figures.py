"""mwm-analyze's figures are titled like the offline ones: the scenario and drive mode that the
recording carries (the scenario driver's recorded diagnostics) and the date the recording
started (the writer's wall clock in metadata.yaml), not the folder name."""

from __future__ import annotations

import json
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message

from mwm_bringup.analysis import main as analyze
from mwm_bringup.analysis import recording_scenario, recording_title
from mwm_bringup.bagio import typestore
from mwm_bringup.bagwriter import BagWriter
from mwm_cycles.cycles.scenario import load_scenario
from mwm_interfaces.msg import MachineState


def record(path: Path, driver: dict[str, str] | None) -> None:
    """2 s of states (speed ramping up), the driver's diagnostics once a second."""
    w = BagWriter(path, typestore(), flush_period_s=0.5, clock=lambda: 0.0)
    c_state = w.add_topic("/m/machine_state", "mwm_interfaces/msg/MachineState")
    c_diag = w.add_topic("/m/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    w.start()
    for k in range(200):
        t = k * 10_000_000
        m = MachineState()
        m.sim_time = k * 0.01
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
        m.engine_speed = 90.0 + 0.1 * k
        m.velocity = 0.005 * k
        m.distance = 0.00005 * k * k
        m.gear = 1
        w.write(c_state, t, serialize_message(m))
        if driver and k % 100 == 99:
            st = DiagnosticStatus(name="/m/driver_node: scenario driver")
            st.values = [KeyValue(key=a, value=b) for a, b in driver.items()]
            w.write(c_diag, t, serialize_message(DiagnosticArray(status=[st])))
    w.close()


def test_live_figures_carry_scenario_mode_and_date(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "bag"
    before = datetime.now(UTC).replace(microsecond=0)
    record(bag, {"scenario": "kick_down", "drive_mode": "optimal", "status": "running"})
    analyze([str(bag), "--out", str(tmp_path / "a")])
    capsys.readouterr()
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert (s["scenario"], s["drive_mode"]) == ("kick_down", "optimal")
    started = datetime.fromisoformat(s["recorded_utc"])
    assert before <= started <= datetime.now(UTC) + timedelta(seconds=1)
    plots = sorted(p.name for p in (tmp_path / "a" / "plots").iterdir())
    assert plots == ["path.pdf", "path.png", "time.pdf", "time.png"]
    sc = load_scenario("kick_down")
    title = recording_title(s, sc, bag)
    assert title == (
        f"Kick-down, first gear (Figure 6.1), optimal drive mode, "
        f"{started.strftime('%Y-%m-%d %H:%M')} UTC"
    )


def test_a_recording_without_driver_is_named_by_its_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "ecu_run"
    record(bag, None)
    analyze([str(bag), "--no-plots", "--out", str(tmp_path / "a")])
    capsys.readouterr()
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert (s["scenario"], s["drive_mode"]) == ("", "")
    stamp = datetime.fromisoformat(s["recorded_utc"]).strftime("%Y-%m-%d %H:%M")
    assert recording_title(s, None, bag) == f"recording ecu_run (no scenario driver), {stamp} UTC"


def test_the_scenario_is_loaded_as_the_driver_ran_it(tmp_path: Path) -> None:
    """Its parameters (scenario_set) and its file come with the recorded diagnostics: the
    segments of the figures are those of the run (1700 1/min, not the file's default 2000)."""
    run = {"scenario": "mode_a", "drive_mode": "optimal", "scenario_set": "rpm=1700",
           "scenario_file": "", "title": "Mode A transport uphill/downhill, 1700 rpm (Table 6.1)",
           "recorded_utc": "2026-12-21T16:40:00+00:00"}  # fmt: skip
    sc = recording_scenario(run)
    assert sc.drive_mode == "optimal"
    assert [s.engine_speed_rpm for s in sc.segments] == [1700.0] * 5
    assert recording_title(run, sc, tmp_path) == (
        "Mode A transport uphill/downhill, 1700 rpm (Table 6.1), optimal drive mode, "
        "2026-12-21 16:40 UTC"
    )
    mine = tmp_path / "my_cycle.yaml"  # a scenario file, not a shipped name
    mine.write_text("name: my_cycle\nsegments:\n  - {name: go, length_m: 4, pedal: 0.5}\n")
    run = {**run, "scenario": "my_cycle", "scenario_file": str(mine), "scenario_set": ""}
    assert [s.length_m for s in recording_scenario(run).segments] == [4.0]
    assert recording_scenario({**run, "scenario_file": str(tmp_path / "gone.yaml")}) is None
