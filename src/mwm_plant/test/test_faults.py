"""Physical faults in the plant (physics/faults.py, Plant's fault sets) against hand calculations.

The expected numbers come from the parameters of the packaged plant (Table A.1 and our
estimates) with the formulas of the README, never from the implementation's own arrays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_testlib import RPM, edc_current

from mwm_common.faults import FaultError
from mwm_plant.physics import Plant

BAR = 1e5
CC_REV = 1e-6 / (2.0 * math.pi)
DT = 0.01


def drive(plant: Plant, seconds: float, ratio: float = 1.0, rpm: float = 2400.0) -> None:
    """Forward in first gear, pump at ``ratio``, engine request ``rpm``, park brake released."""
    plant.set_command(
        pump_current_a=edc_current(ratio),
        pump_current_b=0.0,
        motor_current=0.0,
        engine_speed_request=rpm * RPM,
        gear_request=1,
        park_brake_release=True,
    )
    plant.advance(seconds)


# ------------------------------------------------------------------ no fault: nothing changes


def test_no_physical_fault_is_bit_identical(params: dict[str, float]) -> None:
    """Sensor and CAN faults in the set, or a physical fault injected and cleared before a
    step, leave the kernel on the very same arrays: equal to the last bit."""
    a, b, c = Plant(params), Plant(params), Plant(params)
    b.set_environment(faults="engine_speed.offset=20;can.EEC1.lost=1")
    c.inject_faults("edc_a.open;leakage.factor=5")
    c.clear_faults()
    for p in (a, b, c):
        drive(p, 3.0)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.x, c.x)
    assert b.state()["active_faults"] == "engine_speed.offset=20;can.EEC1.lost=1"
    assert c.state()["active_faults"] == ""


# ------------------------------------------------------------------ solenoids and servos


def test_edc_coil_open_returns_the_pump_to_neutral_at_the_servo_rate(plant: Plant) -> None:
    """Full stroke (820 mA on coil A), coil A open at 5 s: no current reaches the servo, the
    swashplate returns at the rate limit 2 strokes/s (0.4 in 0.2 s) until the first-order step
    (1 - exp(-1 ms / 0.15 s)) z is below 2/s x 1 ms, i.e. z < 0.301, then with the 0.15 s time
    constant: below 1 % 0.35 + 0.15 ln(30.1) = 0.86 s after the fault."""
    drive(plant, 5.0)
    assert plant.state()["pump_displacement_ratio"] == pytest.approx(1.0, abs=1e-9)
    plant.inject_faults("edc_a.open")
    plant.advance(0.2)
    assert plant.state()["pump_displacement_ratio"] == pytest.approx(0.6, abs=1e-9)
    k = 1.0 - math.exp(-0.001 / 0.15)
    z_knee = 0.002 / k
    t_knee = (1.0 - z_knee) / 2.0
    t_1pct = t_knee + 0.15 * math.log(z_knee / 0.01)
    plant.advance(t_1pct - 0.2 - 0.02)
    assert plant.state()["pump_displacement_ratio"] > 0.01
    plant.advance(0.04)
    assert plant.state()["pump_displacement_ratio"] < 0.01
    assert plant.state()["active_faults"] == "edc_a.open"


def test_edc_coil_short_strokes_the_pump_without_command(plant: Plant) -> None:
    """No current commanded, coil A shorted: it carries edc_max_current 920 mA > the end
    current 820 mA, so the servo drives to full stroke: 0.4 after 0.2 s at 2 strokes/s; coil B
    shorted as well cancels it (target 1 - 1 = 0): back at 2/s to the knee z = 0.301 (where the
    first-order step falls below the rate limit), then with the 0.15 s time constant."""
    plant.inject_faults("edc_a.short")
    plant.advance(0.2)
    assert plant.state()["pump_displacement_ratio"] == pytest.approx(0.4, abs=1e-9)
    plant.inject_faults("edc_b.short")
    plant.advance(0.1)
    z_knee = 0.002 / (1.0 - math.exp(-0.001 / 0.15))
    hand = z_knee * math.exp(-(0.1 - (0.4 - z_knee) / 2.0) / 0.15)
    assert plant.state()["pump_displacement_ratio"] == pytest.approx(hand, abs=1e-3)


def test_d8_open_gives_maximum_motor_displacement(plant: Plant) -> None:
    """D8 commanded to minimum displacement (594 mA -> 0.4), then open: no current = maximum
    displacement; the motor servo (1.5 strokes/s) climbs 0.15 in 0.1 s."""
    plant.set_command(motor_current=0.594)
    plant.advance(3.0)
    z0 = plant.state()["motor_displacement_ratio"]
    assert z0 == pytest.approx(0.4, abs=1e-3)
    plant.inject_faults("d8.open")
    plant.advance(0.1)
    assert plant.state()["motor_displacement_ratio"] == pytest.approx(z0 + 0.15, abs=1e-9)


def test_stuck_pump_servo_keeps_the_swashplate_where_it_is(plant: Plant) -> None:
    drive(plant, 0.25)  # mid-stroke: 0.5 at 2 strokes/s
    z0 = plant.state()["pump_displacement_ratio"]
    assert z0 == pytest.approx(0.5, abs=1e-9)
    plant.inject_faults("pump_servo.stuck")
    plant.set_command(pump_current_a=0.0)  # the controller asks for neutral: nothing moves
    plant.advance(1.0)
    assert plant.state()["pump_displacement_ratio"] == z0
    plant.clear_faults("pump_servo.stuck")
    plant.advance(0.1)
    assert plant.state()["pump_displacement_ratio"] == pytest.approx(z0 - 0.2, abs=1e-9)


# ------------------------------------------------------------------ hydraulics


def _leak_coefficients(v: dict[str, float]) -> tuple[float, float]:
    """(cross-port, external per line) laminar leakage of pump + motor [m^3/(s Pa)], README
    "HST loss model": (1 - eta_v) D w_r at p_r, split by internal_leak_share."""
    wr = v["hst.rated_speed_rpm"] * RPM
    pr = v["hst.rated_pressure_bar"] * BAR
    share = v["hst.internal_leak_share"]
    gi = ge = 0.0
    for d, eta in (
        (v["hst.pump_displacement_cc"] * CC_REV, v["hst.pump_volumetric_efficiency"]),
        (v["hst.motor_displacement_cc"] * CC_REV, v["hst.motor_volumetric_efficiency"]),
    ):
        ql = (1.0 - eta) * d * wr / pr
        gi += share * ql
        ge += (1.0 - share) * ql
    return gi, ge


def test_leakage_factor_lowers_the_steady_speed_by_the_extra_flow(
    params: dict[str, float],
) -> None:
    """Steady driving with full stroke: motor speed = (D_p w_e - g_i dp - g_e p_A) / D_m (line A
    continuity). Leakage x5 adds 4 g_i dp of cross-port flow: the motor slows by that over D_m
    (with the engine speed and pressure of the faulty run), here about 2 %."""
    gi, ge = _leak_coefficients(params)
    dp_u = params["hst.pump_displacement_cc"] * CC_REV
    dm_u = params["hst.motor_displacement_cc"] * CC_REV
    runs = []
    for faults in ("", "leakage.factor=5"):
        p = Plant(params)
        p.set_environment(slope=0.1, faults=faults)  # a 10 % grade: a real pressure
        drive(p, 12.0)
        runs.append(p.state())
    ok, bad = runs
    dpl = bad["pressure_a"] - bad["pressure_b"]
    assert dpl > 50 * BAR
    wm_hand = (dp_u * bad["engine_speed"] - 5 * gi * dpl - ge * bad["pressure_a"]) / dm_u
    assert bad["motor_speed"] == pytest.approx(wm_hand, rel=2e-3)
    # the loss against the faultless run: 4 g_i dp over D_m, corrected for the engine's droop
    loss_hand = 4 * gi * dpl / dm_u - dp_u * (ok["engine_speed"] - bad["engine_speed"]) / dm_u
    loss = ok["motor_speed"] - bad["motor_speed"]
    assert loss == pytest.approx(loss_hand, rel=0.1)
    assert loss / ok["motor_speed"] > 0.01
    assert bad["active_faults"] == "leakage.factor=5"


def test_relief_drift_sets_the_peak_pressure(params: dict[str, float]) -> None:
    """Park brake on, pump at 20 % stroke against the held motor: the loop pressure rises to
    the relief setting 420 - 200 = 220 bar and stays where the relief passes the pump flow
    minus the leakage: dp = p_rel + (D_p z w_e - g_i dp - g_e p_A) / k_rel."""
    gi, ge = _leak_coefficients(params)
    kr = params["hst.relief_conductance_lpm_bar"] * 1e-3 / 60.0 / BAR
    dp_u = params["hst.pump_displacement_cc"] * CC_REV
    p = Plant(params)
    p.inject_faults("relief.drift=-2e7")
    p.set_command(pump_current_a=edc_current(0.2), park_brake_release=False)
    p.advance(3.0)
    st = p.state()
    assert st["relief_valve_open"]
    dpl = st["pressure_a"] - st["pressure_b"]
    pr = 220 * BAR
    hand = pr + (dp_u * 0.2 * st["engine_speed"] - gi * dpl - ge * st["pressure_a"]) / kr
    assert dpl == pytest.approx(hand, rel=2e-3)
    assert 220 * BAR < dpl < 240 * BAR
    # without the fault the same case stays below the 420 bar setting (no relief flow)
    q = Plant(params)
    q.set_command(pump_current_a=edc_current(0.2), park_brake_release=False)
    q.advance(3.0)
    assert not q.state()["relief_valve_open"]
    assert q.state()["pressure_a"] - q.state()["pressure_b"] > 230 * BAR


def test_charge_lost_drops_the_low_side(params: dict[str, float]) -> None:
    """Driving: the low side (B) is held at the charge pressure (25 bar) by the check valve.
    charge.lost=0.5 holds it at 12.5 bar, charge.lost (0) lets it drain to ~0."""
    lows = {}
    for faults in ("", "charge.lost=0.5", "charge.lost"):
        p = Plant(params)
        p.set_environment(faults=faults)
        drive(p, 6.0)
        lows[faults] = p.state()["pressure_b"]
    assert lows[""] == pytest.approx(25 * BAR, abs=0.5 * BAR)
    assert lows["charge.lost=0.5"] == pytest.approx(12.5 * BAR, abs=0.5 * BAR)
    assert lows["charge.lost"] < 0.5 * BAR


# ------------------------------------------------------------------ engine


def _full_load(w: float, v: dict[str, float]) -> float:
    """Full-load torque, README engine: parabola through rated (P/w_max) peaking at
    (1 + torque_rise) x rated at the peak-torque speed."""
    wmax = v["engine.max_speed_rpm"] * RPM
    trat = v["engine.max_power_kw"] * 1e3 / wmax
    wpk = v["engine.peak_torque_speed_rpm"] * RPM
    tpk = trat * (1.0 + v["engine.torque_rise"])
    k = (1.0 - trat / tpk) / (wmax - wpk) ** 2
    return tpk * (1.0 - k * (w - wpk) ** 2)


def test_derate_halves_the_full_load_torque(params: dict[str, float]) -> None:
    """Pulling up a 20 % grade at full stroke: without fault the engine gives close to its
    full-load torque; with engine.derate=50 never more than half of it, and half of it at full
    rack (the governor wide open below the demanded speed)."""
    peaks = {}
    for faults in ("", "engine.derate=50"):
        p = Plant(params)
        p.set_environment(slope=0.2, faults=faults)
        best = 0.0
        drive(p, 0.0)
        for _ in range(400):
            p.advance(DT)
            st = p.state()
            if st["engine_stalled"]:
                break
            best = max(best, st["engine_torque"] / _full_load(st["engine_speed"], params))
        peaks[faults] = best
    assert peaks[""] > 0.9
    assert 0.45 < peaks["engine.derate=50"] <= 0.5 + 1e-3


def test_engine_stall_fault_stops_the_engine_at_its_start(plant: Plant) -> None:
    drive(plant, 2.0)
    e0 = plant.energy()
    assert not plant.stalled
    plant.inject_faults("engine.stall")
    plant.advance(DT)
    st = plant.state()
    assert st["engine_stalled"] and st["engine_speed"] == 0.0
    assert plant.x[38] == 1.0  # layout.X_STALL_COUNT: counted once, as the kernel's own stall
    plant.clear_faults()
    plant.advance(1.0)
    assert plant.stalled  # stays stalled until a reset
    # the flywheel energy went to engine friction: the balance holds (to the hydraulic
    # integration error, 0.1 % of the work)
    drift = plant.energy()["balance_error"] - e0["balance_error"]
    assert abs(drift) < 1e-3 * e0["engine_work"]
    plant.reset()
    assert not plant.stalled and plant.active_faults == ""


# ------------------------------------------------------------------ the runtime set


def test_runtime_faults_merge_with_the_scenario_set_and_end_on_time(plant: Plant) -> None:
    plant.set_environment(faults="leakage.factor=2;engine_speed.offset=10")
    active = plant.inject_faults("leakage.factor=5;edc_a.open", duration=0.255)
    assert active == "edc_a.open;leakage.factor=5"
    # catalogue order; the runtime fault wins for the same TARGET.MODE
    assert plant.state()["active_faults"] == "engine_speed.offset=10;edc_a.open;leakage.factor=5"
    plant.advance(0.25)
    assert plant.runtime_faults == "edc_a.open;leakage.factor=5"
    plant.advance(0.01)  # the faults end at 0.255 s: inside this advance, on a step boundary
    assert plant.time == pytest.approx(0.26)
    assert plant.runtime_faults == ""
    assert plant.state()["active_faults"] == "engine_speed.offset=10;leakage.factor=2"
    plant.set_runtime_faults("d8.short")
    assert plant.clear_faults("d8.short=1") == ""  # a value is ignored when clearing


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("edc_c.open", "unknown fault target 'edc_c'"),
        ("edc_a.stuck", "allowed: open, short"),
        ("leakage.factor=-1", "out of range [0, 1000]"),
        ("engine.derate=x", "not a number"),
    ],
)
def test_bad_fault_text_is_refused_and_changes_nothing(plant: Plant, text: str, words: str) -> None:
    plant.inject_faults("d8.open")
    with pytest.raises(FaultError, match=words.replace("[", r"\[").replace("]", r"\]")):
        plant.inject_faults(f"charge.lost;{text}")
    with pytest.raises(ValueError):
        plant.set_environment(slope=0.1, faults=text)
    assert plant.runtime_faults == "d8.open" and plant.state()["slope"] == 0.0
