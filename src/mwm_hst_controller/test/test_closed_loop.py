"""Closed loop: HstController driving the plant library (mwm_plant.physics), both drive modes.

Expected steady speeds are computed by hand from the kinematics of the drive line:

    v = n * zeta_P / zeta_M * (V_P / V_M) * eta_v^2 / (i_GB * i_FD) * r_w

with the measured steady engine speed n, the displacement ratios that the control law gives for
that n, V_P = 78 cc, V_M = 110 cc, i_GB = 3.5 / 1, i_FD = 20, r_w = 0.5 m. With eta_v = 0.95 per
unit (catalogue-like value at high pressure) this is the lower end; the volumetric loss is
leakage, proportional to the loop pressure, so at the 90-200 bar of these steady runs eta_v lies
between 0.95 and 1. Tolerance: v / v_ideal(eta_v = 1) in [0.95^2 * 0.98, 1.0], where 2 % covers the
tyre slip (tractive force a few kN against ~70 kN normal load) and the last approach to steady
state. The engine speed is checked separately against the governor: 2250..2400 rpm at full demand
(a proportional governor droops under load; Table A.1: n_max 2400).

Braking by hand: service brakes 2 x 8000 N m / 0.5 m = 32 kN on 7000 kg = 4.57 m/s^2 at least
(rolling resistance and HST braking come on top): from 2.8 m/s the stop takes <= 0.61 s and
<= 0.86 m; we allow 30 % for the brake/tyre build-up. Slope hold: 15 % (atan 0.15), 7000 kg:
10.2 kN down-slope force, 2 x 3000 N m / 0.5 m = 12 kN of hold brake.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from mwm_hst_controller.control import RPM, ControllerParams, HstController, OperatorCommand
from mwm_hst_controller.control.closed_loop import run_closed_loop
from mwm_hst_controller.control.law import regulation
from mwm_hst_controller.control.params import RegulationLine

physics = pytest.importorskip("mwm_plant.physics")

P = ControllerParams()
V_RATIO = 78.0 / 110.0
GEAR = {1: 3.5, 2: 1.0}
I_FD = 20.0
R_W = 0.5
ETA_V = 0.95
SLOPE_15 = math.atan(0.15)
MODES = [pytest.param(0, id="normal"), pytest.param(1, id="optimal")]

State = dict[str, Any]


def make_plant(slope: float = 0.0) -> Any:
    plant = physics.Plant(physics.load_params())
    plant.set_environment(
        slope=slope,
        surface="field_path_dry",
        rolling_resistance=-1.0,
        loading_force=0.0,
        payload_mass=0.0,
    )
    return plant


def cmd(mode: int, lever: float, **kw: Any) -> OperatorCommand:
    """The speed lever is the accelerator pedal (normal) or the joystick (optimal)."""
    if mode == 0:
        return OperatorCommand(drive_mode=0, accelerator_pedal=lever, **kw)
    return OperatorCommand(drive_mode=1, joystick=lever, **kw)


def ideal_speed(n: float, mode: int, gear: int) -> float:
    """[m/s] vehicle speed at engine speed n [rad/s] with eta_v = 1 (law's displacements)."""
    line = RegulationLine.from_params(P.normal if mode == 0 else P.optimal)
    pump, motor = regulation(n, line)
    return n * pump / motor * V_RATIO / (GEAR[gear] * I_FD) * R_W


def window(log: list[State], t0: float, t1: float) -> list[State]:
    return [r for r in log if t0 <= r["t"] < t1]


def check_steady_speed(log: list[State], t0: float, t1: float, mode: int, gear: int) -> float:
    """Steady speed over [t0, t1) against the by-hand value; returns |v|."""
    w = window(log, t0, t1)
    assert all(r["gear"] == gear for r in w), "wrong gear in the steady window"
    v = [abs(r["velocity"]) for r in w]
    n = sum(r["engine_speed"] for r in w) / len(w)
    v_mean = sum(v) / len(v)
    assert max(v) - min(v) < 0.01 * v_mean, "not steady"
    assert 2250.0 <= n / RPM <= 2400.0, f"engine {n / RPM:.0f} rpm"
    v_ideal = ideal_speed(n, mode, gear)
    v_hand = v_ideal * ETA_V**2
    print(
        f"mode {mode} gear {gear}: n {n / RPM:.0f} rpm, v {v_mean:.3f} m/s, by hand "
        f"{v_hand:.3f} (eta_v 0.95) .. {v_ideal:.3f} (eta_v 1): eta_eff {v_mean / v_ideal:.3f}"
    )
    assert v_hand * 0.98 <= v_mean <= v_ideal
    return v_mean


@pytest.mark.parametrize("mode", MODES)
def test_drive_off_gear_1(mode: int) -> None:
    # optimal mode: work mode on, so that the automatic upshift keeps out of the way
    log = run_closed_loop(
        make_plant(),
        HstController(P),
        lambda t, st: cmd(mode, 1.0, direction=1, work_mode=True),
        15.0,
    )
    assert log[0]["velocity"] == 0.0
    moving = next(r["t"] for r in log if r["velocity"] > 0.1)
    assert moving < 1.0
    v = check_steady_speed(log, 10.0, 15.0, mode, 1)
    assert 2.4 < v < 2.9


@pytest.mark.parametrize("mode", MODES)
def test_gear_2(mode: int) -> None:
    def op(t: float, st: State) -> OperatorCommand:
        # normal: the operator shifts up at 10 s; optimal: the automatic shift does it
        return cmd(mode, 1.0, direction=1, gear_up=(mode == 0 and 10.0 <= t < 10.5))

    log = run_closed_loop(make_plant(), HstController(P), op, 60.0)
    requests = [r["out"].gear_request for r in log]
    changes = sum(1 for a, b in zip(requests, requests[1:], strict=False) if a != b)
    assert changes == 1, "exactly one shift, no hunting"
    v = check_steady_speed(log, 50.0, 60.0, mode, 2)
    assert 8.0 < v < 10.1


@pytest.mark.parametrize("mode", MODES)
def test_reverse(mode: int) -> None:
    log = run_closed_loop(
        make_plant(),
        HstController(P),
        lambda t, st: cmd(mode, 1.0, direction=-1, work_mode=True),
        15.0,
    )
    assert all(r["velocity"] <= 0.02 for r in log)
    assert all(r["out"].pump_current_a == 0.0 for r in log)
    assert log[-1]["velocity"] < -2.4
    check_steady_speed(log, 10.0, 15.0, mode, 1)


@pytest.mark.parametrize("mode", MODES)
def test_brake_to_standstill_and_hold(mode: int) -> None:
    def op(t: float, st: State) -> OperatorCommand:
        if t < 10.0:
            return cmd(mode, 1.0, direction=1, work_mode=True)
        if t < 13.0:
            return cmd(mode, 0.0, direction=1, work_mode=True, brake_pedal=1.0)
        return cmd(mode, 0.0, direction=1, work_mode=True)  # pedal released: hold brake

    log = run_closed_loop(make_plant(), HstController(P), op, 20.0)
    start = window(log, 10.0, 10.01)[0]
    v0 = start["velocity"]
    # the first time the machine is at rest; the tyres' deflection may rock it back a few
    # centimetres before the brakes hold it (checked below)
    stop = next(r for r in log if r["t"] >= 10.0 and r["velocity"] < 0.01)
    t_stop = stop["t"] - 10.0
    d_stop = stop["position"] - start["position"]
    after = window(log, stop["t"], 13.0)
    assert max(abs(r["position"] - stop["position"]) for r in after) < 0.05
    a_min = 2 * 8000.0 / R_W / 7000.0
    print(f"mode {mode}: stop from {v0:.2f} m/s in {t_stop:.2f} s over {d_stop:.2f} m")
    assert t_stop <= 1.3 * v0 / a_min
    assert d_stop <= 1.3 * v0**2 / (2 * a_min)
    rest = window(log, 13.5, 20.0)
    assert all(abs(r["velocity"]) < 0.01 for r in rest)
    assert abs(rest[-1]["position"] - rest[0]["position"]) < 0.01
    assert all(r["out"].brake_torque_front >= 3000.0 for r in rest)
    assert all(r["out"].pump_current_a == 0.0 for r in rest)


@pytest.mark.parametrize("mode", MODES)
def test_hst_braking_by_inching_alone(mode: int) -> None:
    """Brake pedal at the end of the inching range (0.3): pump at zero, no service brake."""

    def op(t: float, st: State) -> OperatorCommand:
        pedal = 0.3 if t >= 10.0 else 0.0
        return cmd(mode, 1.0 if t < 10.0 else 0.0, direction=1, work_mode=True, brake_pedal=pedal)

    log = run_closed_loop(make_plant(), HstController(P), op, 16.0)
    braking = [r for r in log if r["t"] >= 10.0 and abs(r["velocity"]) >= P.brake.hold_speed]
    assert braking and all(r["out"].brake_torque_front == 0.0 for r in braking)
    stop = next(r for r in log if r["t"] >= 10.0 and abs(r["velocity"]) < 0.01)
    print(f"mode {mode}: HST braking stop in {stop['t'] - 10.0:.2f} s")
    assert stop["t"] - 10.0 < 2.0
    assert all(abs(r["velocity"]) < 0.01 for r in window(log, 13.0, 16.0))


@pytest.mark.parametrize("mode", MODES)
def test_direction_change_refused_until_slow(mode: int) -> None:
    def op(t: float, st: State) -> OperatorCommand:
        return cmd(mode, 1.0, direction=1 if t < 10.0 else -1, work_mode=True)

    log = run_closed_loop(make_plant(), HstController(P), op, 25.0)
    after = window(log, 10.0, 25.0)
    for r in after:
        out = r["out"]
        if r["velocity"] > P.direction.change_max_speed:
            assert out.status.direction == 1 and out.direction_change_pending
            assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0  # destroked
    engaged = next(r for r in after if r["out"].status.direction == -1)
    assert engaged["velocity"] <= P.direction.change_max_speed
    assert log[-1]["velocity"] < -2.4  # then drives in reverse
    print(f"mode {mode}: reverse engaged at {engaged['t']:.2f} s, v {engaged['velocity']:.3f}")


@pytest.mark.parametrize("mode", MODES)
def test_holds_on_15_percent_slope(mode: int) -> None:
    """Stand (neutral, then forward with no demand), climb, stop, hold again."""

    def op(t: float, st: State) -> OperatorCommand:
        if t < 5.0:
            return cmd(mode, 0.0, direction=0, work_mode=True)
        if t < 10.0:
            return cmd(mode, 0.0, direction=1, work_mode=True)
        if t < 20.0:
            return cmd(mode, 1.0, direction=1, work_mode=True)
        if t < 23.0:
            return cmd(mode, 0.0, direction=1, work_mode=True, brake_pedal=1.0)
        return cmd(mode, 0.0, direction=1, work_mode=True)

    log = run_closed_loop(make_plant(SLOPE_15), HstController(P), op, 35.0)
    assert log[0]["slope"] == pytest.approx(SLOPE_15)
    stand = window(log, 0.0, 10.0)
    drift_start = max(abs(r["position"]) for r in stand)
    climb = window(log, 15.0, 20.0)
    assert min(r["velocity"] for r in climb) > 2.0  # climbs the 15 % slope in gear 1
    hold = window(log, 23.0, 35.0)
    drift_hold = abs(hold[-1]["position"] - hold[0]["position"])
    print(
        f"mode {mode}: drift at start {drift_start * 1e3:.1f} mm, on hold {drift_hold * 1e3:.1f} mm"
    )
    assert drift_start < 0.01
    assert drift_hold < 0.01
    assert all(abs(r["velocity"]) < 0.01 for r in hold)
