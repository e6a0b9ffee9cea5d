"""Scenario faults: the `faults:` list, its errors, and offline runs with faults (runner.py),
including the controller's sensor faults and its plausibility monitor (safe state)."""

from __future__ import annotations

import math
from typing import Any

import pytest

from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import ScenarioError, loads_scenario

BASE = """
name: faulty
time_limit_s: 40
segments:
  - {name: out, length_m: 60, engine_speed_rpm: 2000, gear: 1}
"""


def scenario(faults: str) -> Any:
    return loads_scenario(BASE + "faults:\n" + faults, "f.yaml")


def at(cols: dict[str, list[Any]], key: str, t: float) -> Any:
    """The value of column ``key`` in the row of time t (10 ms rows from 0)."""
    i = min(range(len(cols["t"])), key=lambda j: abs(cols["t"][j] - t))
    return cols[key][i]


def first_time(cols: dict[str, list[Any]], cond: Any) -> float:
    rows = zip(*(cols[k] for k in cols), strict=True)
    keys = list(cols)
    for row in rows:
        r = dict(zip(keys, row, strict=True))
        if cond(r):
            return float(r["t"])
    return math.inf


def test_faults_list_parses_time_path_and_trigger_starts() -> None:
    s = scenario(
        "  - {name: a, fault: edc_a.open, from_s: 5, to_s: 8}\n"
        "  - {fault: leakage.factor, value: 5, from_m: 20}\n"
        "  - fault: engine_speed.offset=20.94\n"
        "    when: {signal: velocity, above: 1.0}\n"
        "    duration_s: 2\n"
        "  - {fault: d8.short}\n"
    )
    a, b, c, d = s.faults
    assert (a.name, a.fault.key, a.basis, a.start, a.end, a.line) == (
        "a",
        "edc_a.open",
        "time",
        5,
        8,
        7,
    )
    assert (b.fault.value, b.basis, b.start, b.end) == (5.0, "path", 20.0, math.inf)
    assert c.basis == "trigger" and c.trigger is not None and c.trigger.above == 1.0
    assert (c.fault.value, c.duration_s, c.line) == (20.94, 2.0, 9)
    assert (d.name, d.basis, d.start) == ("fault 4", "time", 0.0)


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        (
            "{fault: edc_c.open}",
            "f.yaml:7: fault 1: unknown fault target 'edc_c' (known: engine_speed",
        ),
        (
            "{fault: edc_a.stuck}",
            "f.yaml:7: fault 1: fault 'edc_a.stuck': unknown mode 'stuck' (allowed: open, short)",
        ),
        (
            "{fault: leakage.factor, value: -1}",
            "f.yaml:7: fault 1: fault 'leakage.factor': value -1 out of range",
        ),
        ("{fault: edc_a.open, value: 1}", "f.yaml:7: fault 1: 'edc_a.open' takes no value"),
        ("{fault: edc_a}", "f.yaml:7: fault 1: 'edc_a' is not TARGET.MODE"),
        ("{value: 3}", "f.yaml:7: fault 1: missing key 'fault'"),
        (
            "{fault: d8.open, from_s: 3, to_s: 2}",
            "f.yaml:7: fault 1: 'to_s' (2) must be after 'from_s' (3)",
        ),
        ("{fault: d8.open, from_s: 3, from_m: 2}", "f.yaml:7: fault 1: give one start"),
        (
            "{fault: d8.open, when: {signal: speed, above: 1}}",
            "f.yaml:7: fault 1: 'when' needs 'signal', a MachineState field (one of: sim_time",
        ),
        (
            "{fault: d8.open, when: {signal: velocity}}",
            "f.yaml:7: fault 1: 'when' needs exactly one of 'above' or 'below'",
        ),
        (
            "{fault: d8.open, start_s: 1}",
            "f.yaml:7: unknown key 'start_s' in fault 1 (known: name, fault, value",
        ),
    ],
)
def test_bad_fault_entries_name_the_line_and_what_is_allowed(entry: str, message: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario(f"  - {entry}\n")
    assert str(exc.value).startswith(message), str(exc.value)


def test_time_path_and_trigger_faults_reach_the_plant_when_due() -> None:
    """A run with three faults: the work environment carries each from its start (time 2 s,
    path 10 m, trigger velocity > 0.8 m/s for 1 s) and the plant reports it from the next state
    on. The leakage factor (x 1000: an internal leak of ~2 l/min per 100 bar) slows the
    machine down against the faultless run."""
    s = scenario(
        "  - {fault: motor_servo.stuck, from_s: 2, to_s: 4}\n"
        "  - {fault: leakage.factor, value: 1000, from_m: 10}\n"
        "  - {fault: pressure_a.offset=1e5, when: {signal: velocity, above: 0.8}, duration_s: 1}\n"
    )
    res = run_scenario(s)
    cols = res.columns
    t_path = first_time(cols, lambda r: r["distance"] >= 10.0)
    t_trig = first_time(cols, lambda r: r["velocity"] > 0.8)
    t_leak = first_time(cols, lambda r: "leakage.factor=1000" in r["env_faults"])
    assert t_leak == t_path
    t_off = first_time(cols, lambda r: "pressure_a.offset" in r["env_faults"])
    assert t_off == t_trig and t_trig < 8.0
    assert at(cols, "env_faults", 1.99) in ("", "pressure_a.offset=100000")
    assert "motor_servo.stuck" in at(cols, "env_faults", 2.0)
    assert "motor_servo.stuck" not in at(cols, "env_faults", 4.0)
    # the plant's set in the next state (t + 10 ms), the runtime ones none
    assert "motor_servo.stuck" in at(cols, "active_faults", 2.01)
    assert "motor_servo.stuck" not in at(cols, "active_faults", 2.0)
    assert "pressure_a.offset" in at(cols, "active_faults", t_trig + 0.5)
    assert "pressure_a.offset" not in at(cols, "active_faults", t_trig + 1.02)
    # motor servo stuck 2 .. 4 s: the motor displacement does not move
    assert at(cols, "motor_displacement_ratio", 3.9) == at(cols, "motor_displacement_ratio", 2.01)
    ok = run_scenario(loads_scenario(BASE, "ok.yaml")).columns
    assert at(cols, "velocity", t_leak + 8.0) < at(ok, "velocity", t_leak + 8.0) - 0.05


def test_engine_speed_not_available_puts_the_controller_in_its_safe_state() -> None:
    """engine_speed.not_available from 5 s while driving at ~1.4 m/s: the controller reads NaN
    from the state of 5.01 s (the plant's set of the environment of 5.00 s), holds the last
    plausible reading for the 0.1 s debounce and trips at 5.11 s: pump currents 0 (neutral),
    park brake applied, engine to idle; the swashplate is at neutral within the servo's time
    (from full stroke 0.35 s at the 2/s rate limit, then the 0.15 s time constant: < 1 % after
    0.86 s), the machine held at rest within 2 s. The latch holds after the fault has gone
    until the sensor has been plausible for 1 s."""
    s = scenario("  - {fault: engine_speed.not_available, from_s: 5, to_s: 9}\n")
    cols = run_scenario(s).columns
    assert at(cols, "velocity", 4.99) > 0.9
    t_trip = first_time(cols, lambda r: r["ctl_sensor_fault"] != "")
    assert t_trip == pytest.approx(5.11, abs=1e-6)
    assert "engine_speed implausible (no valid value) for 0.1 s" in at(
        cols, "ctl_sensor_fault", 5.2
    )
    # before the trip the law drives on the last plausible reading: no safe state yet
    assert at(cols, "cmd_pump_current_a", 5.10) > 0.7
    for t in (5.11, 6.0, 8.9):
        assert at(cols, "cmd_pump_current_a", t) == 0.0
        assert at(cols, "cmd_park_brake_release", t) is False
        assert at(cols, "cmd_engine_speed_request", t) == pytest.approx(850 * math.pi / 30)
    assert abs(at(cols, "pump_displacement_ratio", 5.11 + 0.87)) < 0.01
    t_rest = first_time(cols, lambda r: r["t"] > 5.11 and abs(r["velocity"]) < 0.01)
    assert t_rest - 5.11 < 2.0
    assert at(cols, "park_brake_applied", 7.0) is True
    # the fault ends at 9 s (the state of 9.01 s reads again): latched until 10.01 s
    assert at(cols, "ctl_sensor_fault", 9.99) != ""
    assert at(cols, "ctl_sensor_fault", 10.02) == ""
