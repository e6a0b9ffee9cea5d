"""What the controller's sensors read under sensor faults, and the plausibility monitor:
debounce, safe state, latch, recovery, plant reset; faults it cannot see are driven through."""

from __future__ import annotations

import math
from typing import Any

import pytest

from mwm_hst_controller.control import (
    RPM,
    ControllerParams,
    HstController,
    OperatorCommand,
    PlantFeedback,
)
from mwm_hst_controller.control.sensors import SensorReader

P = ControllerParams()
DT = 0.01
OP = OperatorCommand(direction=1, accelerator_pedal=0.8)
NAN = math.nan


def fb(rpm: float = 1800.0, v: float = 1.0) -> PlantFeedback:
    return PlantFeedback(engine_speed=rpm * RPM, velocity=v, gear=1)


def run(c: HstController, t0: float, seconds: float, feedback: PlantFeedback) -> list[Any]:
    return [c.update(t0 + i * DT, OP, feedback) for i in range(round(seconds / DT))]


def test_nan_without_a_plausible_reading_is_the_safe_output_at_once() -> None:
    out = HstController(P).update(0.0, OP, fb(NAN))
    assert out.safe_state and out.pump_current_a == 0.0 and out.sensor_fault == ""


def test_debounce_then_safe_state_latched_until_plausible_for_a_second() -> None:
    c = HstController(P)
    good = run(c, 0.0, 1.0, fb())  # t = 0 .. 0.99
    ia = good[-1].pump_current_a
    assert ia > 0.5 and not good[-1].safe_state
    # engine speed lost at 1.00 s: 0.00 .. 0.09 s after, the law uses the last reading (1800 rpm)
    lost = run(c, 1.0, 0.2, fb(NAN))
    for out in lost[:10]:
        assert not out.safe_state and out.pump_current_a == ia
    trip = lost[10]  # t = 1.10 s: implausible for the 0.1 s debounce
    assert trip.safe_state and trip.sensor_fault.startswith("engine_speed implausible")
    assert (trip.pump_current_a, trip.pump_current_b, trip.park_brake_release) == (0, 0, False)
    assert trip.engine_speed_request == pytest.approx(P.engine.n_idl_rpm * RPM)
    assert c.monitor.trips == 1
    # plausible again from 1.20 s: latched for 1 s (the 1.0 s recovery), free at 2.20 s
    back = run(c, 1.2, 1.1, fb())
    assert all(o.safe_state for o in back[:100]) and back[99].sensor_fault
    assert not back[100].safe_state and back[100].sensor_fault == ""
    assert c.monitor.trips == 1


def test_out_of_range_speed_trips_and_a_plant_reset_clears_the_latch() -> None:
    c = HstController(P)
    run(c, 0.0, 0.5, fb())
    outs = run(c, 0.5, 0.15, fb(v=25.0))  # 25 m/s: outside +-20 m/s
    assert not outs[9].safe_state and outs[10].safe_state
    assert "wheel_speed implausible (25 outside [-20, 20])" in outs[10].sensor_fault
    # the plant was reset: machine time back to 0; the latch is gone at once
    out = c.update(0.0, OP, fb())
    assert not out.safe_state and out.sensor_fault == ""


def test_faults_the_monitor_cannot_see_are_driven_through() -> None:
    """An offset of +200 rpm (20.94 rad/s) is plausible: the sensor reads exactly the true
    value plus 20.94 rad/s and the law regulates on that wrong engine speed."""
    state = {
        "sim_time": 3.0,
        "engine_speed": 1600 * RPM,
        "velocity": 1.0,
        "gear": 1,
        "engine_stalled": False,
        "pump_displacement_ratio": 1.0,  # what 1600 1/min commands (the stroke monitor)
        "motor_displacement_ratio": 1.0,
        "pressure_a": 1e7,
        "pressure_b": 2.5e6,
        "active_faults": "engine_speed.offset=20.94",
    }
    reader = SensorReader()
    read = reader.feedback(state)
    assert read.engine_speed == 1600 * RPM + 20.94
    a, b = HstController(P), HstController(P)
    true = PlantFeedback.from_state(state)
    outs_true = run(a, 0.0, 0.3, true)
    outs_read = run(b, 0.0, 0.3, read)
    assert not outs_read[-1].safe_state
    # at 1600 rpm the motor stays at maximum displacement (D8 start current 0.32 A); the law
    # sees 1800 rpm and starts to destroke it
    assert outs_true[-1].motor_current == pytest.approx(0.32)
    assert outs_read[-1].motor_current > 0.33
    # not available: NaN; stuck: the value when the fault started
    na = reader.feedback({**state, "active_faults": "wheel_speed.not_available"})
    assert math.isnan(na.velocity) and na.engine_speed == 1600 * RPM
    stuck = reader.feedback({**state, "active_faults": "engine_speed.stuck"})
    later = reader.feedback(
        {**state, "engine_speed": 900 * RPM, "active_faults": "engine_speed.stuck"}
    )
    assert stuck.engine_speed == later.engine_speed == 1600 * RPM
    assert reader.feedback({**state, "active_faults": ""}).engine_speed == 1600 * RPM
