"""The product's main job through the live graph: `mwm-graph` (the launch file's node list as
processes) runs Mode B in lockstep with the recorder; the recording holds every state message
without a gap, and its analysis equals the offline library run of the same scenario."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from mwm_bringup.analysis import load_columns, recording_health, summarize
from mwm_bringup.bagcheck import open_recording
from mwm_bringup.graph import GraphConfig
from mwm_bringup.run import run_graph
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario

pytestmark = pytest.mark.ros_graph


@pytest.mark.timeout(400)
def test_mode_b_live_recorded_equals_offline(
    ros_env: dict[str, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for k, v in ros_env.items():
        monkeypatch.setenv(k, v)
    bag = tmp_path / "bag"
    summary_file = tmp_path / "driver.json"
    cfg = GraphConfig(
        namespace="/cycle",
        scenario="mode_b",
        drive_mode="optimal",
        lockstep=True,
        record=str(bag),
        summary_file=str(summary_file),
    )
    assert run_graph(cfg, timeout=300, log_dir=tmp_path / "logs", quiet=True) == 0
    cols, counts = load_columns(bag)
    live = summarize(cols, counts, open_recording(bag))
    # every state message, no gaps: one per 10 ms tick from t = 0 to the end
    t = cols["t"]
    assert t[0] == 0.0 and live["state_gaps"] == 0
    assert len(t) == round(t[-1] / 0.01) + 1
    repeats = counts.get("machine_state_repeats", 0)  # lockstep retries, same stamp again
    assert counts["machine_state"] == len(t) + repeats and repeats < 0.01 * len(t)
    assert counts["actuator_command"] >= len(t) - 1
    saved = json.loads((bag / "record_counts.json").read_text())
    assert saved["/cycle/machine_state"] == len(t) + repeats
    # the offline library run of the same scenario and mode
    off = run_scenario(load_scenario("mode_b"), drive_mode="optimal").summary
    drv = json.loads(summary_file.read_text())
    assert drv["fuel_l"] == pytest.approx(off["fuel_l"], rel=0.01)
    assert drv["cycle_time_s"] == pytest.approx(off["cycle_time_s"], rel=0.01)
    # the recording's own analysis tells the same, to the digit: it measures the driver's
    # cycle (named in its diagnostics), not the final hold at standstill after it
    assert live["cycle"]["source"] == "driver"
    assert live["cycle"]["recording_end_s"] >= live["cycle"]["end_s"] + 0.5 - 1e-9
    assert round(live["fuel_l"], 6) == drv["fuel_l"]
    assert round(live["cycle_time_s"], 3) == drv["cycle_time_s"]
    assert live["energy_table"] == drv["energy_table"]
    assert live["fuel_split"] == drv["fuel_split"]
    assert os.path.isdir(bag) and (bag / "metadata.yaml").is_file()
    # a clean lockstep run is healthy: no lost messages, lockstep or watchdog timeouts, gaps
    health = recording_health(open_recording(bag), live["state_gaps"], len(t))
    assert health["mode"] == "lockstep" and health["verdict"] == "ok", health
    assert health["criteria"]["lockstep_timeouts"] == {
        "value": 0,
        "limit": "0",
        "judged": True,
        "ok": True,
    }
    # an independent reader: plain MCAP with the ROS 2 decoder (what rosbag2's MCAP storage
    # plugin reads), from the schemas stored in the file
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(next(bag.glob("*.mcap")), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        schemas = {s.name for s in reader.get_summary().schemas.values()}
        assert "mwm_interfaces/msg/MachineState" in schemas
        last = None
        for _schema, _channel, _msg, decoded in reader.iter_decoded_messages(
            topics=["/cycle/machine_state"]
        ):
            last = decoded
        assert last is not None and last.sim_time == pytest.approx(t[-1])


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("change", "node", "code", "line"),
    [
        ({"scenario": "no_such_scenario"}, "driver_node", 2, "driver_node: scenario: no scenario"),
        (
            {"plant_params": "/nonexistent/plant.yaml"},
            "plant_node",
            1,
            "/nonexistent/plant.yaml",
        ),
    ],
)
def test_failing_node_fails_the_run_loudly(
    ros_env: dict[str, str],
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    change: dict[str, str],
    node: str,
    code: int,
    line: str,
) -> None:
    """A node of the graph that fails ends `mwm-graph` with a non-zero code and the node's last
    output lines on stderr (the driver's own code when it is the driver)."""
    for k, v in ros_env.items():
        monkeypatch.setenv(k, v)
    cfg = GraphConfig(namespace="/fail", **change)  # type: ignore[arg-type]
    assert run_graph(cfg, timeout=60, quiet=True) == code
    err = capsys.readouterr().err
    assert f"mwm-graph: {node} exited with " in err
    assert line in err.split(f"{node} exited with ", 1)[1]
