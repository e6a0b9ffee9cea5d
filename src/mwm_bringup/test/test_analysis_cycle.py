"""One run, one set of figures: mwm-analyze measures the cycle the scenario driver measured
(from its first state to the state it was done on, named in its diagnostics), not the final
hold after it. A recording written with the project's bag writer from an offline run, with
0.5 s of hold after the end."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message

from mwm_bringup.analysis import driver_cycle, load_columns, summarize
from mwm_bringup.bagcheck import open_recording
from mwm_bringup.bagio import typestore
from mwm_bringup.bagwriter import BagWriter
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario
from mwm_interfaces.msg import MachineState
from mwm_plant.physics import Plant, load_params
from mwm_plant.plant_node import state_to_msg

HOLD = 50  # ticks of final hold after the end (driver_node's final_hold_s 0.5 s)


@pytest.fixture(scope="module")
def run() -> Any:
    return run_scenario(load_scenario("kick_down"))


def write_bag(path: Path, cols: dict[str, list[Any]], marker: bool) -> None:
    state_keys = [k for k in Plant(load_params()).state() if k != "energy"]
    n = len(cols["t"])
    now = [0.0]
    w = BagWriter(path, typestore(), flush_period_s=0.5, clock=lambda: now[0])
    c_state = w.add_topic("/m/machine_state", "mwm_interfaces/msg/MachineState")
    c_diag = w.add_topic("/m/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    w.start()
    msg = MachineState()
    end: dict[str, Any] = {}
    for k in range(n + HOLD):
        i = min(k, n - 1)
        st = {key: cols[key][i] for key in state_keys}
        st["energy"] = {
            key[len("energy_") :]: cols[key][i] for key in cols if key.startswith("energy_")
        }
        if k >= n:  # the hold: time goes on, the engine idles on
            st["sim_time"] = cols["sim_time"][-1] + 0.01 * (k - n + 1)
            st["fuel_used"] = cols["fuel_used"][-1] + 3e-10 * (k - n + 1)
        end = st if k == n - 1 else end
        m = state_to_msg(st, msg)
        ns = round(st["sim_time"] * 1e9)
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        now[0] = k * 0.001
        w.write(c_state, ns, serialize_message(m))
        if marker and k == n - 1:  # what driver_node publishes on the state it ended on
            values = {
                "scenario": "kick_down",
                "drive_mode": "normal",
                "status": "completed",
                "cycle_start_sim_time_s": repr(float(cols["sim_time"][0])),
                "cycle_end_sim_time_s": repr(float(end["sim_time"])),
            }
            d = DiagnosticStatus(name="/m/driver_node: scenario driver")
            d.values = [KeyValue(key=a, value=b) for a, b in values.items()]
            w.write(c_diag, ns, serialize_message(DiagnosticArray(status=[d])))
    w.close()


def test_the_analysis_measures_the_drivers_cycle(run: Any, tmp_path: Path) -> None:
    off = run.summary
    bag = tmp_path / "b"
    write_bag(bag, run.columns, marker=True)
    rec = open_recording(bag)
    cyc = driver_cycle(rec)
    assert cyc is not None and cyc["scenario"] == "kick_down" and cyc["drive_mode"] == "normal"
    cols, counts = load_columns(rec)
    s = summarize(cols, counts, rec)
    assert s["cycle"]["source"] == "driver"
    assert s["cycle"]["recording_end_s"] == pytest.approx(off["cycle_time_s"] + 0.5, abs=1e-6)
    # the same figures as the offline summary (which the driver's equals), to its digits
    assert round(s["fuel_l"], 6) == off["fuel_l"]
    assert round(s["cycle_time_s"], 3) == off["cycle_time_s"]
    assert round(s["distance_m"], 3) == off["distance_m"]
    assert s["energy_kj"] == off["energy_kj"]
    assert s["energy_table"] == off["energy_table"]
    assert s["energy_balance"] == off["energy_balance"]
    assert s["fuel_split"] == off["fuel_split"]


def test_without_a_driver_the_whole_recording_is_the_cycle(run: Any, tmp_path: Path) -> None:
    off = run.summary
    bag = tmp_path / "b"
    write_bag(bag, run.columns, marker=False)
    rec = open_recording(bag)
    assert driver_cycle(rec) is None
    cols, counts = load_columns(rec)
    s = summarize(cols, counts, rec)
    assert s["cycle"]["source"] == "whole recording"
    assert s["cycle_time_s"] == pytest.approx(off["cycle_time_s"] + 0.5, abs=1e-6)
    assert s["fuel_l"] == pytest.approx(off["fuel_l"] + HOLD * 3e-7, abs=1e-6)
