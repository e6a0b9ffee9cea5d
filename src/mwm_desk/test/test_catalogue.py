"""The desk's signals are message fields, in display units (hand-computed conversions)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from mwm_desk.catalogue import BY_KEY, PLOTS, TOPICS, VALUES, signal
from mwm_desk.telemetry import Telemetry

from mwm_common.messages import MachineState


def test_every_signal_is_a_field_with_its_units() -> None:
    for s in VALUES:
        fields = {f.name: f for f in dataclasses.fields(TOPICS[s.topic])}
        assert s.field in fields
        assert s.si_unit == fields[s.field].metadata.get("unit", "")
    # the list: each is drawn
    drawn = {s.key for sigs in PLOTS.values() for s in sigs}
    for key in ("engine_speed", "engine_speed_demand", "velocity", "pressure_a", "pressure_b",
                "pump_displacement_ratio", "motor_displacement_ratio",
                "actuator_command.pump_current_a", "controller_status.duty_motor",
                "front_slip", "rear_slip", "fuel_rate", "front_tractive_force",
                "front_brake_torque"):  # fmt: skip
        assert key in drawn, key
    assert {"gear", "fuel_used", "park_brake_applied", "diff_locked"} <= set(BY_KEY)
    with pytest.raises(KeyError, match="no field 'engine_sped'"):
        signal("engine_sped")
    with pytest.raises(KeyError, match="no topic"):
        signal("cab.pedal")


def test_display_units() -> None:
    assert math.isclose(BY_KEY["engine_speed"].display(100.0), 954.9297, rel_tol=1e-6)  # rpm
    assert math.isclose(BY_KEY["pressure_a"].display(2.0e7), 200.0)  # bar
    assert math.isclose(BY_KEY["velocity"].display(1.0), 3.6)  # km/h
    assert math.isclose(BY_KEY["fuel_rate"].display(2.7778e-7), 1.0, rel_tol=1e-4)  # l/h
    assert math.isclose(BY_KEY["fuel_used"].display(1e-3), 1.0)  # l
    assert math.isclose(BY_KEY["actuator_command.pump_current_a"].display(0.35), 350.0)  # mA
    assert math.isclose(BY_KEY["slope"].display(0.1), 10.0335, rel_tol=1e-4)  # 100 tan %
    assert BY_KEY["park_brake_applied"].text(True) == "on"
    assert BY_KEY["gear"].text(2) == "2"
    assert BY_KEY["velocity"].text(None) == "-"


def test_plots_keep_the_window_at_the_rate_and_restart_with_the_machine() -> None:
    tele = Telemetry(window_s=30.0, rate_hz=10.0)
    for k in range(4001):  # 40 s of machine time at 100 Hz, 2 m/s
        tele.add("machine_state", MachineState(sim_time=k * 0.01, velocity=2.0))
    t, v = tele.plot_data("Vehicle speed")
    assert len(t) == 301  # 30 s at 10 Hz, both ends
    assert math.isclose(t[-1], 40.0) and math.isclose(t[0], 10.0)
    assert all(math.isclose(b - a, 0.1, abs_tol=1e-6) for a, b in zip(t, t[1:], strict=False))
    assert set(v) == {7.2}  # km/h
    h = tele.history()
    assert len(h["t"]) == 81  # 2 Hz over 40 s
    tele.add("machine_state", MachineState(sim_time=0.0))  # a plant reset: machine time back
    assert tele.plot_data("Vehicle speed")[0] == [0.0]
    # desk_node's way: the latest of each topic, one sample per call; a state seen before
    # (the plant stands still) is not sampled again
    for t in (0.1, 0.2, 0.2, 0.31):
        tele.update({"machine_state": MachineState(sim_time=t, velocity=1.0)})
    t, v = tele.plot_data("Vehicle speed")
    assert t == [0.0, 0.1, 0.2, 0.31] and v[1:] == [3.6, 3.6, 3.6]
