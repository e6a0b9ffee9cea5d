"""The controller's stroke monitor in closed loop with the plant (offline, no ROS).

1. EDC coil A shorted while driving at full stroke (first gear, 1800 1/min, 1.07 m/s): the
   short's 920 mA and the commanded 820 mA both give the full stroke, nothing to see. At t = 3 s
   the operator selects neutral: the command drops to 0 mA at once and the monitor's servo model
   (the plant's: 2 strokes/s) leaves 1.0 at 0.02 per 10 ms step; the stroke stays at 1.0. It is
   more than stroke.band = 0.1 off after 5-6 steps (0.05-0.06 s: 0.10 is the edge) and trips
   stroke.debounce_s = 0.2 s later: at 3.25-3.26 s. The safe state applies the park brake (full
   after 0.5 s) but cannot centre the swashplate; the blocked loop lugs the idling engine (304
   N m at most; the 78 cm^3 pump takes that at 245 bar, below the 420 bar relief) until it
   stalls, and only then (no charge pressure) the swashplate centres. The machine, at 1.07 m/s
   at the trip, moves at most 1.07 m/s * 0.5 s = 0.54 m before the park brake is full; held.
2. Mode B (the default scenario) in the normal drive mode: no stroke trip.
"""

from __future__ import annotations

import math

from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario
from mwm_hst_controller.control import HstController, OperatorCommand
from mwm_hst_controller.control.closed_loop import run_closed_loop
from mwm_plant.physics.plant import Plant

LEVER = (1800 - 850) / (2400 - 850)  # engine speed demand 1800 1/min


def test_a_shorted_edc_coil_trips_0_25_s_after_the_command_drops_and_the_stall_holds() -> None:
    plant = Plant()
    ctl = HstController()

    def op(t: float, st: dict[str, object]) -> OperatorCommand:
        if t >= 2.0 and not plant.active_faults:
            plant.inject_faults("edc_a.short")
        return OperatorCommand(direction=1 if t < 3.0 else 0, accelerator_pedal=LEVER)

    log = run_closed_loop(plant, ctl, op, 8.0)
    assert not any(r["out"].stroke_fault for r in log if r["t"] < 3.0)  # the short agreed
    trip = next(r for r in log if r["out"].stroke_fault)
    assert 3.245 <= trip["t"] <= 3.265
    assert trip["out"].stroke_fault == "pump commanded 0.00, measured 1.00 for 0.2 s"
    out = trip["out"]
    assert out.safe_state and not out.park_brake_release
    assert (out.pump_current_a, out.pump_current_b, out.motor_current) == (0.0, 0.0, 0.0)
    assert out.engine_speed_request == math.tau * 850 / 60
    assert trip["velocity"] > 1.0 and trip["pump_displacement_ratio"] > 0.99
    assert ctl.stroke.trips == 1
    after = [r for r in log if r["t"] >= trip["t"]]
    stall = next(r for r in after if r["engine_stalled"])
    assert stall["t"] - trip["t"] < 1.0
    assert max(max(r["pressure_a"], r["pressure_b"]) for r in after) < 420e5  # no relief
    moved = log[-1]["position"] - trip["position"]
    assert 0.0 < moved < 0.54
    held = [r for r in log if r["t"] >= 5.0]
    assert all(abs(r["velocity"]) < 0.03 for r in held)
    assert all(r["out"].stroke_fault for r in held)  # stalled: the latch stays
    assert (
        held[-1]["park_brake_torque"] == 20000.0 and abs(held[-1]["pump_displacement_ratio"]) < 0.01
    )


def test_no_stroke_trip_in_a_normal_mode_b_run() -> None:
    res = run_scenario(load_scenario("mode_b"), "normal")
    assert res.completed
    faults = res.columns["ctl_stroke_fault"]
    assert len(faults) > 6000 and set(faults) == {""}
    assert set(res.columns["ctl_sensor_fault"]) == {""}
