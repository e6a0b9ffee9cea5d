"""HstController: modes, direction, brakes, hold, gear shift (no hunting), safety."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mwm_hst_controller.control import (
    RPM,
    ControllerParams,
    HstController,
    OperatorCommand,
    PlantFeedback,
    safe_output,
    validate_operator,
)
from mwm_hst_controller.control.law import regulation
from mwm_hst_controller.control.params import RegulationLine

P = ControllerParams()
DT = 0.01


def fwd(**kw: object) -> OperatorCommand:
    base: dict[str, object] = {"direction": 1}
    base.update(kw)
    return OperatorCommand(**base)  # type: ignore[arg-type]


def fb(rpm: float, v: float = 0.0, gear: int = 1, **kw: object) -> PlantFeedback:
    return PlantFeedback(engine_speed=rpm * RPM, velocity=v, gear=gear, **kw)  # type: ignore[arg-type]


# --- normal mode --------------------------------------------------------------------------------


def test_normal_mode_1600rpm_full_pump_full_motor() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, v=1.0))
    assert out.status.pump_displacement_demand == pytest.approx(1.0)
    assert out.status.motor_displacement_demand == pytest.approx(1.0)
    assert out.pump_current_a == pytest.approx(0.820) and out.pump_current_b == 0.0
    assert out.motor_current == pytest.approx(0.320)
    assert out.engine_speed_request == pytest.approx(2400.0 * RPM)


def test_normal_mode_2400rpm_motor_at_minimum() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(2400.0, v=3.0))
    assert out.status.motor_displacement_demand == pytest.approx(0.4)
    assert out.motor_current == pytest.approx(0.594)
    assert out.pump_current_a == pytest.approx(0.820)


def test_pedal_half_demands_1625rpm() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=0.5), fb(850.0))
    assert out.engine_speed_request / RPM == pytest.approx(1625.0)
    assert out.status.engine_speed_demand == out.engine_speed_request


def test_zero_pump_demand_gives_zero_current() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=0.0), fb(850.0))
    assert out.status.pump_displacement_demand == 0.0
    assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0
    assert out.pump_current_a < 0.350


def test_optimal_mode_joystick_sets_demand_and_n_ps_1100() -> None:
    c = HstController(P)
    op = fwd(drive_mode=1, joystick=0.5, accelerator_pedal=1.0)
    out = c.update(0.0, op, fb(1100.0, v=1.0))
    assert out.engine_speed_request / RPM == pytest.approx(1625.0)  # joystick, not pedal
    assert out.status.pump_displacement_demand == pytest.approx(1.0)
    assert out.status.motor_displacement_demand == pytest.approx(1.0)
    out = c.update(0.01, op, fb(1300.0, v=1.0))
    assert out.status.motor_displacement_demand < 1.0  # secondary regulation above 1100 rpm
    out = c.update(0.02, fwd(drive_mode=1, joystick=-0.7), fb(1300.0, v=1.0))
    assert out.engine_speed_request / RPM == pytest.approx(850.0)  # negative joystick: idle


def test_drive_mode_switch_at_run_time() -> None:
    c = HstController(P)
    out_n = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1300.0, v=1.0))
    out_o = c.update(0.01, fwd(drive_mode=1, joystick=1.0), fb(1300.0, v=1.0))
    assert out_n.status.drive_mode == 0 and out_o.status.drive_mode == 1
    assert out_n.status.motor_displacement_demand == 1.0
    assert out_o.status.motor_displacement_demand < 1.0


# --- direction ----------------------------------------------------------------------------------


def test_reverse_uses_solenoid_b() -> None:
    c = HstController(P)
    out = c.update(0.0, OperatorCommand(direction=-1, accelerator_pedal=1.0), fb(1600.0))
    assert out.status.direction == -1
    assert out.pump_current_a == 0.0 and out.pump_current_b == pytest.approx(0.820)
    assert out.status.pump_displacement_demand == pytest.approx(-1.0)


def test_neutral_is_zero_pump() -> None:
    c = HstController(P)
    out = c.update(0.0, OperatorCommand(direction=0, accelerator_pedal=1.0), fb(2000.0, v=2.0))
    assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0
    assert out.engine_speed_request / RPM == pytest.approx(2400.0)


def test_direction_change_refused_above_speed() -> None:
    c = HstController(P)
    c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, v=0.0))
    # driving forward at 2 m/s, operator selects reverse
    rev = OperatorCommand(direction=-1, accelerator_pedal=1.0)
    out = c.update(0.01, rev, fb(1600.0, v=2.0))
    assert out.status.direction == 1  # old direction kept
    assert out.direction_change_pending
    assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0  # destroked: HST braking
    out = c.update(0.02, rev, fb(1600.0, v=0.51))
    assert out.status.direction == 1 and out.direction_change_pending
    out = c.update(0.03, rev, fb(1600.0, v=0.5))  # slow enough now
    assert out.status.direction == -1 and not out.direction_change_pending
    assert out.pump_current_b == pytest.approx(0.820) and out.pump_current_a == 0.0


def test_direction_change_speed_is_a_parameter() -> None:
    p = dataclasses.replace(P, direction=dataclasses.replace(P.direction, change_max_speed=3.0))
    c = HstController(p)
    c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, v=0.0))
    out = c.update(0.01, OperatorCommand(direction=-1, accelerator_pedal=1.0), fb(1600.0, v=2.0))
    assert out.status.direction == -1


def test_engaging_in_the_travel_direction_is_allowed_at_speed() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, v=2.0))  # from neutral, rolling fwd
    assert out.status.direction == 1
    c2 = HstController(P)
    out = c2.update(0.0, OperatorCommand(direction=-1, accelerator_pedal=1.0), fb(1600.0, v=2.0))
    assert out.status.direction == 0 and out.direction_change_pending


# --- brakes -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("pedal", "pump", "torque"),
    [(0.0, 1.0, 0.0), (0.15, 0.5, 0.0), (0.3, 0.0, 0.0), (0.65, 0.0, 4000.0), (1.0, 0.0, 8000.0)],
)
def test_brake_pedal_maps(pedal: float, pump: float, torque: float) -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0, brake_pedal=pedal), fb(1600.0, v=2.0))
    assert out.status.pump_displacement_demand == pytest.approx(pump)
    assert out.status.hst_brake_fraction == pytest.approx(min(pedal / 0.3, 1.0))
    assert out.brake_torque_front == pytest.approx(torque)
    assert out.brake_torque_rear == pytest.approx(torque)


def test_standstill_hold() -> None:
    c = HstController(P)
    out = c.update(0.0, OperatorCommand(direction=0), fb(850.0, v=0.0))
    assert out.hold_brake_active and out.brake_torque_front == 3000.0
    assert out.brake_torque_rear == 3000.0
    out = c.update(0.01, fwd(accelerator_pedal=0.0), fb(850.0, v=0.01))
    assert out.hold_brake_active and out.brake_torque_rear == 3000.0
    # driving off: the pump strokes, the hold is released
    out = c.update(0.02, fwd(accelerator_pedal=0.5), fb(1000.0, v=0.0))
    assert not out.hold_brake_active and out.brake_torque_front == 0.0
    # moving: no hold in neutral above hold_speed
    out = c.update(0.03, OperatorCommand(direction=0), fb(850.0, v=1.0))
    assert not out.hold_brake_active and out.brake_torque_front == 0.0
    # the pedal beyond the hold torque wins
    out = c.update(0.04, OperatorCommand(direction=0, brake_pedal=1.0), fb(850.0, v=0.0))
    assert out.brake_torque_front == 8000.0


def test_hold_torque_holds_15_percent_slope() -> None:
    force = 7000.0 * 9.81 * math.sin(math.atan(0.15))
    assert force == pytest.approx(10.18e3, rel=1e-3)
    assert 2 * P.brake.hold_torque / 0.5 > force


def test_engine_stalled_destrokes_pump() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, engine_stalled=True))
    assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0


# --- safety -------------------------------------------------------------------------------------


def test_safe_output() -> None:
    out = safe_output(P, stale=True, rejected_inputs=3)
    assert out.pump_current_a == 0.0 and out.pump_current_b == 0.0
    assert out.motor_current == 0.0
    assert out.brake_torque_front == 3000.0 and out.brake_torque_rear == 3000.0
    assert out.engine_speed_request == pytest.approx(850.0 * RPM)
    assert out.status.plant_state_stale and out.status.rejected_inputs == 3
    assert out.gear_request == 0
    assert out.park_brake_release is False  # the spring applies the park brake
    assert out.command_kwargs()["park_brake_release"] is False


def test_invalid_feedback_gives_safe_output() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(float("nan")))
    assert out.safe_state and out.pump_current_a == 0.0
    assert out.park_brake_release is False


def test_park_brake_released_only_while_controlling() -> None:
    """Released (true) in normal control, also at standstill with the hold brake; applied
    (false) when the operator is lost (neutral input, hold brake and park brake) and in the
    safe state; released again once the operator is back."""
    c = HstController(P)
    driving = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0, v=1.0))
    assert driving.park_brake_release is True and driving.command_kwargs()["park_brake_release"]
    parked = c.update(0.01, OperatorCommand(), fb(850.0, v=0.0))
    assert parked.hold_brake_active and parked.park_brake_release is True
    lost = c.update(0.02, OperatorCommand(), fb(850.0, v=0.0), operator_lost=True)
    assert lost.park_brake_release is False
    assert lost.hold_brake_active and lost.brake_torque_front == P.brake.hold_torque
    assert lost.pump_current_a == 0.0 and lost.pump_current_b == 0.0
    back = c.update(0.03, fwd(accelerator_pedal=1.0), fb(1600.0, v=0.0))
    assert back.park_brake_release is True
    assert c.safe_output(stale=True).park_brake_release is False


@pytest.mark.parametrize(
    "kw",
    [
        {"accelerator_pedal": float("nan")},
        {"brake_pedal": float("inf")},
        {"joystick": float("nan")},
        {"accelerator_pedal": 1.01},
        {"brake_pedal": -0.01},
        {"joystick": 1.5},
        {"joystick": -1.01},
        {"direction": 2},
        {"drive_mode": 2},
    ],
)
def test_validate_operator_rejects(kw: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        validate_operator(OperatorCommand(**kw))  # type: ignore[arg-type]


def test_validate_operator_accepts_limits() -> None:
    validate_operator(OperatorCommand(direction=-1, accelerator_pedal=1.0, joystick=-1.0))
    validate_operator(OperatorCommand(drive_mode=1, brake_pedal=1.0, joystick=1.0))


finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)


@settings(max_examples=300, deadline=None)
@given(
    mode=st.sampled_from([0, 1]),
    direction=st.sampled_from([-1, 0, 1]),
    pedal=st.floats(0.0, 1.0),
    joy=st.floats(-1.0, 1.0),
    brake=st.floats(0.0, 1.0),
    n=st.one_of(finite, st.just(float("nan"))),
    v=st.one_of(finite, st.just(float("inf"))),
    gear=st.sampled_from([0, 1, 2]),
)
def test_currents_never_above_maximum_for_any_input(
    mode: int,
    direction: int,
    pedal: float,
    joy: float,
    brake: float,
    n: float,
    v: float,
    gear: int,
) -> None:
    c = HstController(P)
    op = OperatorCommand(
        drive_mode=mode,
        direction=direction,
        accelerator_pedal=pedal,
        joystick=joy,
        brake_pedal=brake,
    )
    for k in range(3):
        out = c.update(k * DT, op, PlantFeedback(engine_speed=n, velocity=v, gear=gear))
        assert 0.0 <= out.pump_current_a <= 0.920
        assert 0.0 <= out.pump_current_b <= 0.920
        assert out.pump_current_a == 0.0 or out.pump_current_b == 0.0
        assert 0.0 <= out.motor_current <= 0.750
        assert out.brake_torque_front >= 0.0 and out.brake_torque_rear >= 0.0
        assert 850.0 * RPM - 1e-9 <= out.engine_speed_request <= 2400.0 * RPM + 1e-9


# --- gears --------------------------------------------------------------------------------------


def test_manual_gear_buttons_rising_edges() -> None:
    c = HstController(P)
    t = 0.0
    out = c.update(t, fwd(), fb(850.0, gear=1))
    assert out.gear_request == 1
    for _ in range(5):  # held: one shift only
        t += DT
        out = c.update(t, fwd(gear_up=True), fb(850.0, gear=1))
    assert out.gear_request == 2
    t += DT
    out = c.update(t, fwd(gear_up=False), fb(850.0, gear=2))
    t += DT
    out = c.update(t, fwd(gear_down=True), fb(850.0, gear=2, v=1.0))
    assert out.gear_request == 1


def test_gear_demand_starts_from_the_plant() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(gear_up=True), fb(850.0, gear=2))
    assert out.gear_request == 2  # no shift on a button already held at start


def test_manual_joystick_shift_with_rearm() -> None:
    c = HstController(P)
    t = 0.0
    c.update(t, fwd(joystick=0.0), fb(1200.0, gear=1))
    for j in (0.5, 0.85, 0.9, 0.7, 0.85):  # 0.7 is outside the re-arm band: no second request
        t += DT
        out = c.update(t, fwd(joystick=j), fb(1200.0, gear=1))
    assert out.gear_request == 2
    for j in (0.0, -0.9):
        t += DT
        out = c.update(t, fwd(joystick=j), fb(1200.0, gear=2, v=1.0))
    assert out.gear_request == 1


def test_manual_downshift_refused_at_speed() -> None:
    c = HstController(P)
    c.update(0.0, fwd(), fb(2400.0, gear=2, v=8.0))
    out = c.update(0.01, fwd(gear_down=True), fb(2400.0, gear=2, v=8.0))
    assert out.gear_request == 2 and "refused" in out.shift_event


# A kinematic stand-in for the drive line, used to produce feedback sequences: steady state,
# vehicle speed v = K * n * pump / motor / i_gear (pump 78 cc, motor 110 cc, eta_v 0.95 each,
# final drive 20, wheel radius 0.5 m).
K = 78.0 / 110.0 * 0.95 * 0.95 / 20.0 * 0.5
GEARS = {1: 3.5, 2: 1.0}


def equilibrium_engine_speed(v: float, gear: int, line: RegulationLine, n_cap: float) -> float:
    """Engine speed [rad/s] at which the law's displacements give vehicle speed v in ``gear``."""

    def speed(n: float) -> float:
        pump, motor = regulation(n, line)
        return K * n * pump / motor / GEARS[gear]

    if speed(n_cap) <= v:
        return n_cap
    lo, hi = line.n_pump_start, n_cap
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if speed(mid) < v else (lo, mid)
    return 0.5 * (lo + hi)


def run_constant_speed(v: float, duration: float, noise_rpm: float, seed: int) -> list[int]:
    """Optimal mode, full joystick, vehicle held at v; returns the gear requests per step."""
    rng = random.Random(seed)
    c = HstController(P)
    line = RegulationLine.from_params(P.optimal)
    gear, shift_done_at, target = 1, 0.0, 1
    requests: list[int] = []
    n_cap = 2350.0 * RPM  # governor droop: the engine stays a little below 2400 under load
    for k in range(round(duration / DT)):
        t = k * DT
        if target != gear and t >= shift_done_at:
            gear = target
        fb_gear = gear if target == gear else 0
        n = equilibrium_engine_speed(v, gear, line, n_cap) + rng.gauss(0.0, noise_rpm) * RPM
        out = c.update(t, fwd(drive_mode=1, joystick=1.0), PlantFeedback(n, v, fb_gear))
        if out.gear_request not in (0, target):
            target = out.gear_request
            shift_done_at = t + 0.4  # the plant needs 0.4 s to shift
        requests.append(out.gear_request)
    return requests


def count_shifts(requests: list[int]) -> int:
    return sum(1 for a, b in zip(requests, requests[1:], strict=False) if a != b)


@pytest.mark.parametrize("v", [0.3, 0.8, 1.0, 1.2, 1.6, 2.0, 2.1, 2.3, 2.6])
def test_no_shift_hunting_at_constant_speed(v: float) -> None:
    for seed in range(3):
        requests = run_constant_speed(v, 60.0, noise_rpm=40.0, seed=seed)
        assert count_shifts(requests) <= 1, f"v={v} m/s: shift hunting"


def test_auto_upshift_at_speed_and_downshift_when_slow() -> None:
    assert run_constant_speed(2.6, 10.0, 0.0, 0)[-1] == 2  # gear 1 runs out: upshift
    assert count_shifts(run_constant_speed(2.6, 10.0, 0.0, 0)) == 1
    assert run_constant_speed(0.8, 10.0, 0.0, 0)[-1] == 1  # stays in gear 1


def test_auto_downshift_after_stop() -> None:
    c = HstController(P)
    t = 0.0
    out = c.update(t, fwd(drive_mode=1, joystick=0.0), fb(850.0, gear=2, v=0.0))
    assert out.gear_request == 2
    while t < 1.2:
        t += DT
        out = c.update(t, fwd(drive_mode=1, joystick=0.0), fb(850.0, gear=2, v=0.0))
    assert out.gear_request == 1 and t >= P.auto_shift.dwell_s


def test_work_mode_blocks_auto_shift() -> None:
    c = HstController(P)
    t = 0.0
    for _ in range(500):
        out = c.update(t, fwd(drive_mode=1, joystick=1.0, work_mode=True), fb(2400.0, v=2.8))
        t += DT
    assert out.gear_request == 1
    # buttons still work in work mode
    out = c.update(t, fwd(drive_mode=1, joystick=1.0, work_mode=True, gear_up=True), fb(2400.0))
    assert out.gear_request == 2


def test_no_auto_upshift_while_braking_or_without_demand() -> None:
    c = HstController(P)
    t = 0.0
    for _ in range(500):
        out = c.update(t, fwd(drive_mode=1, joystick=1.0, brake_pedal=0.1), fb(2400.0, v=2.8))
        t += DT
    assert out.gear_request == 1


def test_min_interval_between_shifts() -> None:
    c = HstController(P)
    t = 0.0
    shifts = []
    last = None
    # alternate extreme feedback every 1.5 s: each condition holds longer than the dwell
    for k in range(2000):
        t = k * DT
        phase = int(t / 1.5) % 2
        g = last if last in (1, 2) else 1
        f = fb(2400.0, gear=g, v=2.8) if phase == 0 else fb(850.0, gear=g, v=0.2)
        out = c.update(t, fwd(drive_mode=1, joystick=1.0), f)
        if out.gear_request != last:
            shifts.append(t)
            last = out.gear_request
    gaps = [b - a for a, b in zip(shifts[1:], shifts[2:], strict=False)]
    assert gaps and min(gaps) >= P.auto_shift.min_interval_s - 1e-9


def test_set_params_at_run_time() -> None:
    c = HstController(P)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1300.0, v=1.0))
    assert out.status.motor_displacement_demand == 1.0
    c.set_params(dataclasses.replace(P, normal=dataclasses.replace(P.normal, n_ps_rpm=1200.0)))
    out = c.update(0.01, fwd(accelerator_pedal=1.0), fb(1300.0, v=1.0))
    assert out.status.motor_displacement_demand < 1.0


def test_replace_with_bad_value_raises_naming_key() -> None:
    with pytest.raises(ValueError, match="brake.inching_end"):
        dataclasses.replace(P, brake=dataclasses.replace(P.brake, inching_end=2.0))


def test_supply_limited_flag_in_status() -> None:
    p = dataclasses.replace(
        P,
        pwm_driver=dataclasses.replace(P.pwm_driver, supply_voltage=12.0, coil_temperature_c=80.0),
    )
    c = HstController(p)
    out = c.update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0))
    assert out.status.supply_limited and out.status.duty_pump_a == 1.0
    out = HstController(P).update(0.0, fwd(accelerator_pedal=1.0), fb(1600.0))
    assert not out.status.supply_limited
    assert out.status.duty_pump_a == pytest.approx(0.820 * 14.20 / 24.0)
