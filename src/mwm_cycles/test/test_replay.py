"""Replay: a recorded drive played back drives the machine as the recording did.

A time series recorded offline (mwm-sim's columns as CSV) replayed offline gives the very same
run (the same inputs at the same ticks on a deterministic machine); a CAN log of OPI1 frames
written with python-can replays as the operator inputs those frames carry.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mwm_common.messages import OperatorInput
from mwm_cycles.cycles.operator import make_driver
from mwm_cycles.cycles.replay import ReplayDriver
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import ScenarioError, loads_scenario

DRIVE = """\
name: short_drive
time_limit_s: 20
segments:
  - {duration_s: 2, engine_speed_rpm: 1800, gear: 1, stop: true}
events:
  - {loading_force_n: 3000, from_s: 1, to_s: 1.5}
"""


def test_a_recorded_time_series_replays_to_the_same_run(tmp_path: Path) -> None:
    import pandas as pd

    original = run_scenario(loads_scenario(DRIVE, str(tmp_path / "drive.yaml")))
    assert original.completed
    pd.DataFrame(original.columns).to_csv(tmp_path / "ts.csv", index=False)
    replay = loads_scenario(
        "name: again\nreplay: {recording: ts.csv}\n", str(tmp_path / "again.yaml")
    )
    drv = make_driver(replay)
    assert isinstance(drv, ReplayDriver)
    again = run_scenario(replay)
    assert again.completed, again.status
    a, b = original.columns, again.columns
    n = len(a["t"])
    # the replay plays the n recorded inputs; its run ends on the tick after the last one
    assert len(b["t"]) == n + 1
    for key in ("velocity", "engine_speed", "pressure_a", "distance", "loading_force"):
        assert b[key][:n] == pytest.approx(a[key], abs=1e-9), key
    assert b["op_accelerator_pedal"][:n] == a["op_accelerator_pedal"]
    # the loading force of the event came with the recorded environment: 3 kN in [1, 1.5) s
    assert max(b["env_loading_force"]) == 3000.0


def test_a_can_log_of_opi1_frames_replays_as_operator_input(tmp_path: Path) -> None:
    can = pytest.importorskip("can")
    from mwm_can_bridge.j1939 import find_default_dbc
    from mwm_can_bridge.j1939.codec import J1939Codec
    from mwm_can_bridge.j1939.mapping import operator_signals

    codec = J1939Codec(find_default_dbc())
    log = tmp_path / "drive.asc"
    t0 = 1000.0  # the log's own clock: the replay counts from the first OPI1 frame
    with can.ASCWriter(str(log)) as w:
        for k in range(150):  # 3 s of OPI1 every 20 ms: pedal 0.5 forward, then released
            t = 0.02 * k
            op = OperatorInput(
                direction=1, accelerator_pedal=0.5 if t < 2.0 else 0.0, brake_pedal=0.0
            )
            fid, data = codec.encode("OPI1", operator_signals(op), source=0x05)
            w.on_message_received(
                can.Message(timestamp=t0 + t, arbitration_id=fid, data=data, is_extended_id=True)
            )
            # a frame of another PGN in between is ignored
            fid2, data2 = codec.encode("EEC1", {"EngineSpeed": 1500.0}, source=0x00)
            w.on_message_received(
                can.Message(timestamp=t0 + t + 0.001, arbitration_id=fid2, data=data2)
            )
    sc = loads_scenario(f"name: can\nreplay: {{can_log: {log}}}\n", str(tmp_path / "c.yaml"))
    drv = make_driver(sc)
    track = drv.track
    assert track.t[0] == 0.0 and track.t[-1] == pytest.approx(2.98, abs=1e-6)
    assert len(track.t) == 150  # the EEC1 frames are not operator input
    state = {"distance": 0.0, "engine_stalled": False}
    step = drv.step(0.0, state)
    # AcceleratorPedalPos is 0.4 %/bit: 50 % is raw 125, exactly 0.5
    assert step.op.accelerator_pedal == 0.5 and step.op.direction == 1
    assert drv.step(2.5, state).op.accelerator_pedal == 0.0
    run = run_scenario(sc)
    assert run.completed
    assert max(run.columns["velocity"]) > 0.3  # it drove off forward with the replayed pedal


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("replay: {recording: nope.csv}\n", "'recording': nope.csv does not exist"),
        ("replay: {recordin: x.csv}\n", "unknown key 'recordin' in replay"),
        ("replay: {recording: a.csv, can_log: b.asc}\n", "exactly one of: recording, can_log"),
    ],
)
def test_replay_errors_name_the_line(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        loads_scenario("name: r\n" + text, str(tmp_path / "r.yaml"))
    assert message in str(exc.value)
    assert str(exc.value).startswith(f"{tmp_path / 'r.yaml'}:2:")
