"""mwm_common.faults: the fault text, the catalogue's ranges, schedules and sensor readings."""

from __future__ import annotations

import math
import statistics

import pytest

from mwm_common.errors import UserError
from mwm_common.faults import (
    CATALOGUE,
    ERROR,
    NOT_AVAILABLE,
    SENSOR_FIELDS,
    FaultError,
    Schedule,
    ScheduledFault,
    SensorFaults,
    Trigger,
    format_faults,
    make_fault,
    markdown_table,
    merge,
    of_group,
    parse_fault,
    parse_faults,
    tick_of,
)

STATE = {
    "engine_speed": 200.0,
    "velocity": 2.5,
    "pressure_a": 2.0e7,
    "pressure_b": 2.5e6,
    "pump_displacement_ratio": 0.6,
    "motor_displacement_ratio": 1.0,
    "distance": 0.0,
}


def test_text_round_trip_and_canonical_order() -> None:
    text = "can.EEC1.lost=0.5; edc_a.open ;engine_speed.offset=20.94"
    faults = parse_faults(text)
    assert [f.key for f in faults] == ["can.EEC1.lost", "edc_a.open", "engine_speed.offset"]
    # canonical: catalogue order (sensors, coils, ..., can), one per key, values in %.9g
    assert format_faults(faults) == "engine_speed.offset=20.94;edc_a.open;can.EEC1.lost=0.5"
    assert set(parse_faults(format_faults(faults))) == set(faults)
    assert parse_faults("") == ()


def test_defaults_and_groups() -> None:
    assert parse_fault("leakage.factor").value == 5.0
    assert parse_fault("charge.lost").value == 0.0
    assert parse_fault("can.65265.delayed").pgn == "65265"
    assert parse_fault("can.bus_off").group == "can"
    assert parse_fault("d8.short").group == "solenoid"
    assert [
        f.key for f in of_group("edc_b.short;engine.derate=60;wheel_speed.stuck", "engine")
    ] == ["engine.derate"]


def test_merge_keeps_one_fault_per_key_later_wins() -> None:
    assert merge("engine.derate=60;edc_a.open", "engine.derate=40") == "edc_a.open;engine.derate=40"


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("foo.open", "unknown fault target 'foo'"),
        ("edc_a.closed", "allowed: open, short"),
        ("engine_speed.gain=11", "out of range [-10, 10]"),
        ("engine.derate=101", "out of range [0, 100]"),
        ("edc_a.open=1", "takes no value"),
        ("engine_speed.offset=abc", "is not a number"),
        ("engine_speed.offset=nan", "out of range"),
        ("stall", "expected TARGET.MODE"),
        ("can.EE C1.lost", "PGN name or number"),
        ("engine_speed.stuck, edc_a.open", "separate several faults with ';'"),
    ],
)
def test_bad_faults_are_one_line_user_errors(text: str, needle: str) -> None:
    with pytest.raises(FaultError) as exc:
        parse_fault(text)
    assert needle in str(exc.value) and "\n" not in str(exc.value)
    assert isinstance(exc.value, UserError) and isinstance(exc.value, ValueError)


def test_every_catalogue_mode_is_in_the_table() -> None:
    table = markdown_table()
    n = 0
    for t in CATALOGUE:
        for m in t.modes:
            assert f"`{t.name}.{m.name}`" in table
            n += 1
            f = make_fault(t.name, m.name)  # the default is in range
            assert parse_fault(f.text()) == f
    assert n == 6 * 6 + 3 * 2 + 2 + 3 + 2 + 1  # sensors, coils, servos, hydraulics, engine, bus
    assert "`can.<PGN>.frozen`" in table


def test_schedule_by_time_path_and_trigger() -> None:
    sched = Schedule(
        (
            ScheduledFault("t", parse_fault("edc_a.open"), "time", 1.0, 2.0),
            ScheduledFault("p", parse_fault("leakage.factor=3"), "path", 5.0, 8.0),
            ScheduledFault(
                "g",
                parse_fault("engine.derate=50"),
                "trigger",
                duration_s=0.5,
                trigger=Trigger("velocity", above=2.0),
            ),
        )
    )
    seen = []
    for k in range(400):  # 10 ms ticks; distance 2 m/s * t, velocity ramps 1 m/s^2
        t = k * 0.01
        st = {"distance": 2.0 * t, "velocity": t}
        seen.append((t, sched.active(t, st)))

    def window(key: str) -> tuple[float, float]:
        ts = [t for t, a in seen if key in a]
        return ts[0], ts[-1]

    assert window("edc_a.open") == pytest.approx((1.0, 1.99))
    assert window("leakage.factor") == pytest.approx((2.5, 3.99))  # 5 m at t 2.5, 8 m at t 4
    lo, hi = window("engine.derate")
    assert lo == pytest.approx(2.01) and hi == pytest.approx(2.50)  # first v > 2, for 0.5 s
    # a trigger fires once: the velocity stays above 2 but the fault ended
    assert "engine.derate" not in seen[-1][1]
    sched.reset()
    assert sched.active(0.0, {"distance": 0.0, "velocity": 3.0}) == "engine.derate=50"


def test_sensor_offset_gain_stuck() -> None:
    sf = SensorFaults()
    r, s = sf.apply("engine_speed.offset=20;wheel_speed.gain=0.5", STATE, 0)
    assert r["engine_speed"] == 220.0 and r["velocity"] == 1.25 and s == {}
    assert r["pressure_a"] == STATE["pressure_a"]
    r, _ = sf.apply("pressure_a.stuck", STATE, 1)
    moved = dict(STATE, pressure_a=3.0e7)
    r2, _ = sf.apply("pressure_a.stuck", moved, 2)
    assert r["pressure_a"] == r2["pressure_a"] == 2.0e7
    sf.apply("", moved, 3)  # the fault ends: a new fault captures the new value
    r3, _ = sf.apply("pressure_a.stuck", moved, 4)
    assert r3["pressure_a"] == 3.0e7


def test_sensor_not_available_and_dropout_share() -> None:
    sf = SensorFaults()
    r, s = sf.apply("motor_displacement.not_available", STATE, 0)
    assert math.isnan(r["motor_displacement_ratio"]) and s == {
        "motor_displacement_ratio": NOT_AVAILABLE
    }
    lost = 0
    for k in range(4000):
        r, s = sf.apply("wheel_speed.dropout=0.25", STATE, k)
        if s:
            assert s == {"velocity": ERROR} and math.isnan(r["velocity"])
            lost += 1
    assert 0.23 < lost / 4000 < 0.27  # binomial sd 0.007


def test_sensor_noise_is_deterministic_with_the_given_sd() -> None:
    a = [
        SensorFaults().apply("pressure_b.noise=1e5", STATE, k)[0]["pressure_b"] for k in range(3000)
    ]
    b = [
        SensorFaults().apply("pressure_b.noise=1e5", STATE, k)[0]["pressure_b"] for k in range(3000)
    ]
    assert a == b  # two consumers (controller, bridge) read the same
    err = [x - STATE["pressure_b"] for x in a]
    assert abs(statistics.fmean(err)) < 1e4  # 3 sd of the mean: 5.5e3
    assert 0.95e5 < statistics.pstdev(err) < 1.05e5
    assert set(SENSOR_FIELDS.values()) <= set(STATE)


def test_a_state_with_a_bad_fault_text_reads_true_values_and_is_counted() -> None:
    """A MachineState from elsewhere (a fuzzer, another tool) may carry any text: the readers
    (controller, bridge, DTC monitor) read the true values and count it, never raise."""
    sf = SensorFaults()
    for k in range(3):
        r, s = sf.apply("engine_speed.melted;\x00", STATE, k)
        assert r["engine_speed"] == STATE["engine_speed"] and s == {}
    assert sf.rejected == 1 and "unknown mode 'melted'" in sf.problem  # once per new text
    r, _ = sf.apply("engine_speed.offset=1", STATE, 3)
    assert r["engine_speed"] == STATE["engine_speed"] + 1


def test_tick_of_is_the_state_index() -> None:
    assert [tick_of(t) for t in (0.0, 0.01, 4.999999, 5.0, 65.43)] == [0, 1, 500, 500, 6543]
