"""The stroke monitor (control/stroke.py): hand-computed trip times, the one-sided motor check,
the stalled engine, the latch, the reset, the safe state and its diagnostics line.

The servo model of the defaults is the plant's: pump lag 0.15 s, rate 2 strokes/s; motor lag
0.2 s, rate 1.5 strokes/s. At the 10 ms step the lag's share of the error, 1 - exp(-0.01 /
0.15) = 6.45 %, is more than the rate limit's 0.02 while the error is above 0.31: a model
falling from 1.0 to 0 moves 0.02 a step for the first 0.35 s (1.0, 0.98, 0.96, ...).
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from mwm_hst_controller.control import ControllerParams, HstController, OperatorCommand
from mwm_hst_controller.control.params import StrokeParams, machine_mismatches
from mwm_hst_controller.control.signals import ControllerOutput, PlantFeedback
from mwm_hst_controller.control.stroke import StrokeMonitor, servo_step

P = ControllerParams()
DT = 0.01
EDC_0 = (0.0, 0.0)  # both EDC coils off: pump ratio 0
D8_MAX = 0.320  # start current: motor ratio 1.0


def fb(pump: float | None, motor: float | None = 1.0, stalled: bool = False) -> PlantFeedback:
    return PlantFeedback(
        engine_speed=0.0 if stalled else 150.0,
        velocity=1.0,
        engine_stalled=stalled,
        pump_ratio=pump,
        motor_ratio=motor,
    )


def monitor(band: float = 0.11) -> StrokeMonitor:
    # band 0.11, not the default 0.1: the model steps of 0.02 cross it between two samples
    # (0.10 and 0.12), never on one, so the hand count below has no rounding edge
    return StrokeMonitor(replace(P.stroke, band=band), P.edc, P.d8)


def run(mon: StrokeMonitor, n: int, feed: PlantFeedback, currents: tuple[float, ...]) -> list[str]:
    out = []
    for k in range(n):
        out.append(mon.check(k * DT, feed))
        mon.commanded(*currents)
    return out


def test_servo_step_is_the_lag_or_the_rate_limit() -> None:
    # far from the target: the rate limit, 2 /s * 0.01 s
    assert servo_step(1.0, 0.0, 0.15, 2.0, DT) == pytest.approx(0.98, abs=1e-12)
    # close to it: the lag, 0.1 * (1 - exp(-1/15)) = 0.006449
    assert servo_step(0.1, 0.0, 0.15, 2.0, DT) == pytest.approx(0.1 - 0.0064493, abs=1e-6)


def test_a_pump_stuck_at_full_stroke_trips_after_0_26_s() -> None:
    """Measured 1.0, commanded 0 mA from t = 0: the model is 1.0 - 0.02 k at step k, 0.12 below
    the stroke (> 0.11) first at k = 6 (t = 0.06 s); 0.2 s later, t = 0.26 s, it trips."""
    mon = monitor()
    why = run(mon, 40, fb(1.0), (*EDC_0, D8_MAX))
    first = next(k for k, w in enumerate(why) if w)
    assert first == 26
    assert why[first] == "pump commanded 0.00, measured 1.00 for 0.2 s"
    assert mon.trips == 1 and mon.tripped


def test_a_pump_that_follows_never_trips() -> None:
    """The measured stroke IS the model (the plant's servo): 2 s of a full-stroke command from
    neutral, then back: never a trip, the deviation 0."""
    mon = monitor(band=0.1)
    z = 0.0
    for k in range(400):
        t = k * DT
        assert mon.check(t, fb(z)) == ""
        ia = 0.820 if t < 2.0 else 0.0
        mon.commanded(ia, 0.0, D8_MAX)
        z = servo_step(z, 1.0 if t < 2.0 else 0.0, 0.15, 2.0, DT)
    assert mon.trips == 0 and mon.max_deviation["pump"] < 1e-12


def test_the_motor_is_checked_one_way_only() -> None:
    """Motor commanded to its minimum 0.4 (D8 end current 594 mA): measured 1.0 ABOVE the model
    (the pressure override's side) never trips. Measured 0.4 with the maximum commanded (320 mA):
    BELOW the model, trips."""
    mon = monitor()
    assert set(run(mon, 300, fb(0.0, motor=1.0), (*EDC_0, 0.594))) == {""}
    mon = monitor()
    why = run(mon, 40, fb(0.0, motor=0.4), (*EDC_0, D8_MAX))
    # the model starts at the first reading 0.4 and rises 1.5 /s * 0.01 = 0.015 a step: 0.11
    # below the model first at step 8 (0.4 + 8 * 0.015 = 0.52), the trip 0.2 s later: step 28
    first = next(k for k, w in enumerate(why) if w)
    assert first == 28 and why[first] == "motor commanded 1.00, measured 0.40 for 0.2 s"


def test_a_stalled_engine_commands_neutral_and_releases_nothing() -> None:
    """Stalled, the plant centres the swashplate whatever the coils do: 820 mA commanded and the
    stroke at 0 is no fault. A trip latched before the stall stays latched while it lasts."""
    mon = monitor()
    assert set(run(mon, 100, fb(0.0, stalled=True), (0.820, 0.0, D8_MAX))) == {""}
    mon = monitor()
    run(mon, 30, fb(1.0), (*EDC_0, D8_MAX))
    assert mon.tripped
    for k in range(30, 330):  # 3 s stalled at neutral, commanded neutral: still latched
        mon.check(k * DT, fb(0.0, stalled=True))
        mon.commanded(*EDC_0, D8_MAX)
    assert mon.tripped


def test_the_latch_releases_after_1_s_of_following_and_on_a_reset() -> None:
    mon = monitor()
    run(mon, 30, fb(1.0), (*EDC_0, D8_MAX))  # tripped at 0.26 s
    # the stroke now follows the safe command: the model (0.48 at 0.3 s) falls at the servo's
    # pace; a measured stroke equal to it follows: the latch releases 1.0 s after it began
    z = mon._units[0].model
    assert z is not None
    released = None
    for k in range(30, 200):
        z = servo_step(z, 0.0, 0.15, 2.0, DT)
        if mon.check(k * DT, fb(z)) == "" and released is None:
            released = k
        mon.commanded(*EDC_0, D8_MAX)
    assert released == 30 + 100  # 0.30 s + 1.00 s
    assert mon.trips == 1
    mon = monitor()
    run(mon, 30, fb(1.0), (*EDC_0, D8_MAX))
    assert mon.check(0.0, fb(0.0)) == ""  # time went backwards: the plant was reset
    assert not mon.tripped and mon.trips == 1


def test_no_displacement_in_the_state_is_not_checked() -> None:
    mon = monitor()
    assert set(run(mon, 100, fb(None, motor=None), (*EDC_0, D8_MAX))) == {""}


def _drive(c: HstController, t: float, f: PlantFeedback) -> ControllerOutput:
    return c.update(t, OperatorCommand(direction=1, accelerator_pedal=0.6), f)


def test_the_controller_goes_to_its_safe_state_on_a_stroke_fault() -> None:
    """Full pedal at 1600 1/min commands the full stroke (820 mA); the stroke stays at 0 (coil
    A open): the model rises 0.02 a step from the first reading 0: 0.12 above the stroke at step
    6 (t = 0.06 s), the trip at 0.26 s: the safe state (coils 0 mA, park brake, engine idle)."""
    c = HstController(replace(P, stroke=replace(P.stroke, band=0.11)))
    f = fb(0.0)
    f = replace(f, engine_speed=1600 * 2 * math.pi / 60, velocity=0.0)
    outs = [_drive(c, k * DT, f) for k in range(40)]
    assert outs[25].pump_current_a == pytest.approx(0.820)
    o = outs[26]
    assert o.safe_state and o.stroke_fault == "pump commanded 1.00, measured 0.00 for 0.2 s"
    assert (o.pump_current_a, o.pump_current_b, o.motor_current) == (0.0, 0.0, 0.0)
    assert o.park_brake_release is False and o.sensor_fault == ""
    assert c.stroke.trips == 1


def test_a_displacement_sensor_without_value_is_the_plausibility_monitors() -> None:
    c = HstController()
    f = replace(fb(0.0), engine_speed=85.0, velocity=0.0)  # below idle: pump command 0
    for k in range(5):
        _drive(c, k * DT, f)
    bad = replace(f, pump_ratio=math.nan)
    outs = [_drive(c, (5 + k) * DT, bad) for k in range(15)]
    assert not outs[9].safe_state
    o = outs[10]  # 0.10 s after the first NaN
    assert o.safe_state and o.sensor_fault == (
        "pump_displacement implausible (no valid value) for 0.1 s"
    )
    assert o.stroke_fault == ""


def test_the_model_may_be_slower_never_faster_than_the_plants_servo() -> None:
    from mwm_plant.machine import default_facts

    facts = default_facts()
    assert StrokeParams().pump_rate_limit_per_s == facts.edc_rate_limit_per_s == 2.0
    assert StrokeParams().motor_time_constant_s == facts.d8_time_constant_s == 0.2
    assert machine_mismatches({"stroke.pump_rate_limit_per_s": 1.0}, facts) == []
    assert machine_mismatches({"stroke.pump_time_constant_s": 0.3}, facts) == []
    assert machine_mismatches({"stroke.pump_rate_limit_per_s": 3.0}, facts) == [
        "controller stroke.pump_rate_limit_per_s 3 is above plant actuators.edc_rate_limit_per_s 2"
    ]
    assert machine_mismatches({"stroke.motor_time_constant_s": 0.1}, facts) == [
        "controller stroke.motor_time_constant_s 0.1 is below plant actuators.d8_time_constant_s "
        "0.2"
    ]


def test_a_stale_gap_starts_the_models_again() -> None:
    """Driving at full stroke, then no state (the node's stale safe output, 0 mA): the servo
    went to neutral meanwhile. The next state (stroke 0, idle) is the models' new start: no
    trip, though the last command seen was the full stroke."""
    c = HstController()
    f = replace(fb(1.0), engine_speed=1600 * 2 * math.pi / 60, velocity=0.0)
    for k in range(50):
        assert not _drive(c, k * DT, f).safe_state
    assert c.safe_output(stale=True).safe_state
    idle = replace(fb(0.0), engine_speed=85.0, velocity=0.0)
    outs = [_drive(c, 2.0 + k * DT, idle) for k in range(100)]
    assert all(o.stroke_fault == "" for o in outs) and c.stroke.trips == 0
