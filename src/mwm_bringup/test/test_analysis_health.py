"""mwm-analyze on a recording without operator input (a graph without driver, an ECU run) and
its health verdict from the recorded diagnostics: real-time recordings written with the
project's bag writer, the plots drawn (they used to need the op_* columns)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message

from mwm_bringup.analysis import main as analyze
from mwm_bringup.bagio import typestore
from mwm_bringup.bagwriter import BagWriter
from mwm_interfaces.msg import MachineState

TICK_NS = 10_000_000


def record(path: Path, seconds: int, overruns: int, rtf: float = 1.0) -> None:
    """Real time (no /clock): states at 100 Hz of wall time, the plant's diagnostics at 1 Hz
    (at 0.99, 1.99, ... s) with ``overruns`` from 5.99 s on, machine time advancing ``rtf`` s
    per wall second."""
    now = [0.0]
    w = BagWriter(path, typestore(), flush_period_s=0.5, clock=lambda: now[0])
    c_state = w.add_topic("/m/machine_state", "mwm_interfaces/msg/MachineState")
    c_diag = w.add_topic("/m/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    w.start()
    n = seconds * 100
    for k in range(n):
        now[0] = k * 0.01
        t = k * TICK_NS
        m = MachineState()
        m.sim_time = k * 0.01 * rtf
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(t * rtf), 1_000_000_000)
        m.engine_speed = 94.0
        m.distance = k * 0.001
        w.write(c_state, t, serialize_message(m))
        if k % 100 == 99:
            values = {
                "sim_time_s": f"{m.sim_time:.3f}",
                "states_published": str(k + 1),
                "overruns": str(overruns if k >= 599 else 0),
                "command_timeouts": "0",
            }
            st = DiagnosticStatus(name="/m/plant_node: plant")
            st.values = [KeyValue(key=a, value=b) for a, b in values.items()]
            w.write(c_diag, t, serialize_message(DiagnosticArray(status=[st])))
    w.close()


def test_no_operator_input_is_analysed_and_plotted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "b"
    record(bag, 6, overruns=0)
    code = analyze([str(bag), "--out", str(tmp_path / "a")])
    out = capsys.readouterr().out
    assert code == 0, out
    assert (tmp_path / "a" / "plots" / "time.png").stat().st_size > 10_000
    assert "health           health ok (real time" in out
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["health"]["verdict"] == "ok" and s["health"]["mode"] == "real time"
    # diagnostics from 0.99 to 3.99 s: the end is the last state (5.99 s), minus 1.5 s
    assert s["health"]["criteria"]["real_time_factor"]["value"] == pytest.approx(1.0)
    assert "op_accelerator_pedal" not in (tmp_path / "a" / "timeseries.csv").read_text()


def test_a_degraded_recording_exits_3_with_its_reasons(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "b"
    # 8 s at 0.9 x real time, 30 overruns from 5.99 s on; the end is the last state (7.99 s):
    # the diagnostics up to 6.49 s count, the last at 5.99 s with 600 states (1 %: 6 allowed)
    record(bag, 8, overruns=30, rtf=0.9)
    code = analyze([str(bag), "--no-plots", "--json"])
    s = json.loads(capsys.readouterr().out)
    assert code == 3
    assert s["health"]["reasons"] == [
        "overruns 30 > 6 (1 % of the states = 6 of 600)",
        "real-time factor 0.900 outside 1 +- 0.05",
    ]
    bag2 = tmp_path / "b2"
    record(bag2, 6, overruns=30)  # 5.99 s is within 1.5 s of its end: not counted yet
    assert analyze([str(bag2), "--no-plots", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["health"]["verdict"] == "ok"
