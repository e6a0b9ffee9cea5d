"""Physical limits: commands saturate, absurd environments are refused, overspeed is named."""

from __future__ import annotations

import math

import pytest
from plant_testlib import RPM, d8_current, edc_current

from mwm_plant.physics import Plant, terrain
from mwm_plant.physics.limits import (
    check_environment,
    clamp_command,
    max_standing_slope,
    overspeed,
)

G = 9.81


def test_out_of_range_fields_saturate_and_the_rest_is_kept(plant: Plant) -> None:
    p = plant.p
    cmd, clamped = clamp_command(
        dict(
            pump_current_a=1.5,
            pump_current_b=-0.2,
            motor_current=0.5,
            engine_speed_request=3000 * RPM,
            gear_request=7,
            brake_torque_front=25000.0,
            brake_torque_rear=100.0,
            diff_lock=True,
            park_brake_release=True,
        ),
        p,
    )
    assert cmd == dict(
        pump_current_a=0.92,  # EDC maximum current, Table 5.1
        pump_current_b=0.0,
        motor_current=0.5,
        engine_speed_request=pytest.approx(2400 * RPM),  # governor range: rated speed
        gear_request=0,  # no third gear: keep the engaged one
        brake_torque_front=20000.0,  # wheels.max_brake_torque_nm
        brake_torque_rear=100.0,
        diff_lock=True,
        park_brake_release=True,
    )
    assert set(clamped) == {
        "pump_current_a",
        "pump_current_b",
        "engine_speed_request",
        "gear_request",
        "brake_torque_front",
    }
    low, clamped = clamp_command(dict(engine_speed_request=0.0), p)
    assert low["engine_speed_request"] == pytest.approx(850 * RPM) and clamped == (
        "engine_speed_request",
    )
    plant.set_command(**cmd)  # what clamp_command returns is always accepted


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "fast", None])
def test_only_non_numbers_reject(plant: Plant, bad: object) -> None:
    fields = dict(pump_current_a=0.5, brake_torque_front=bad)
    if bad is None:  # an absent field is simply not set
        assert clamp_command(fields, plant.p)[0] == dict(pump_current_a=0.5)
        return
    with pytest.raises(ValueError, match="brake_torque_front"):
        clamp_command(fields, plant.p)


def test_emergency_stop_with_over_range_brake_request_stops_the_machine(params: dict) -> None:
    """Issue 11: HCMD1 0 mA + HCMD2 25 kN m on both axles while driving was rejected as a whole
    (0 N m applied). Saturated, it applies 20 kN m per axle. Hand calculation on dry asphalt at
    v0: the deceleration lies between the locked-wheel friction mu(1) g = (1.2801 - 0.52) 9.81
    = 7.46 m/s^2 and the smaller of the peak friction mu_peak g = 11.48 m/s^2 and the brakes'
    2 * 20 kN m / 0.5 m / 7000 kg = 11.43 m/s^2; the HST braking of the pump returning to neutral
    only shortens the distance. So v0^2 / (2 * 11.43) <= d <= v0^2 / (2 * 7.46) plus 0.05 s of
    tyre deflection transient at v0."""
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(
        motor_current=d8_current(0.4),
        engine_speed_request=2200 * RPM,
        gear_request=2,
        park_brake_release=True,
    )
    for k in range(1, 101):  # stroke the pump over 10 s (a full kick in 2nd gear stalls)
        pl.set_command(pump_current_a=edc_current(k / 100))
        pl.advance(0.1)
    pl.advance(15.0)
    st = pl.state()
    v0, x0 = st["velocity"], st["position"]
    assert v0 > 6.0
    estop, clamped = clamp_command(
        dict(
            pump_current_a=0.0,
            pump_current_b=0.0,
            motor_current=0.0,
            brake_torque_front=25000.0,
            brake_torque_rear=25000.0,
        ),
        pl.p,
    )
    assert clamped == ("brake_torque_front", "brake_torque_rear")
    pl.set_command(**estop)
    pl.advance(0.01)
    assert pl.state()["front_brake_torque"] == pytest.approx(20000.0, rel=1e-9)
    pl.advance(5.0)
    st = pl.state()
    assert abs(st["velocity"]) < 1e-4  # stopped (the tyre deflection settles)
    d = st["position"] - x0
    print(f"v0 = {v0:.3f} m/s, stopping distance {d:.3f} m")
    bk = terrain("asphalt_dry").burckhardt
    a_lock = bk.mu(1.0) * G
    assert a_lock == pytest.approx(7.46, abs=0.01)
    a_max = min(bk.peak()[1] * G, 2 * 20000.0 / 0.5 / 7000.0)
    assert a_max == pytest.approx(11.43, abs=0.01)
    assert v0**2 / (2 * a_max) <= d <= v0**2 / (2 * a_lock) + 0.05 * v0


def test_issue_environments_are_refused_with_the_reason(plant: Plant) -> None:
    p = plant.p
    with pytest.raises(ValueError, match=r"payload_mass = 14000 kg .* maximum payload 2500 kg"):
        check_environment(0.45, "field_path_dry", 14000.0, p)
    with pytest.raises(ValueError, match=r"slope = 0.45 rad is out of range \[-0.4, 0.4\]"):
        check_environment(0.45, "field_path_dry", 0.0, p)
    with pytest.raises(ValueError, match="payload_mass"):
        plant.set_environment(slope=0.6, payload_mass=35000.0)
    u = plant.u.copy()
    with pytest.raises(ValueError, match="cannot stand on ice"):
        plant.set_environment(surface="ice", slope=0.1)
    assert (plant.u == u).all()  # nothing applied


def test_standing_slope_by_hand(params: dict) -> None:
    """Unloaded machine (CoG mid-wheelbase, h = 0.7 m, wheelbase 3 m) on dry asphalt, facing
    uphill: F_ZF = m g (1.5 cos(theta) - 0.7 sin(theta)) / 3 is the lighter axle; it must give
    m g sin(theta) / 2 at mu_peak = 1.17 or less:
    sin / 2 = 1.17 (1.5 cos - 0.7 sin) / 3  ->  tan(theta) = 0.585 / (0.5 + 0.273) = 0.7568,
    theta = 0.648 rad: above the 0.4 rad cap, so the cap rules. On ice (mu_peak 0.05):
    tan(theta) = 0.025 / (0.5 + 0.01167) = 0.04886, theta = 0.0488 rad."""
    pl = Plant(params)
    assert max_standing_slope("asphalt_dry", 0.0, pl.p, 1.0) == pytest.approx(0.4)
    mu_ice = terrain("ice").burckhardt.peak()[1]
    tan_ice = (mu_ice * 1.5 / 3) / (0.5 + mu_ice * 0.7 / 3)
    assert max_standing_slope("ice", 0.0, pl.p, 1.0) == pytest.approx(math.atan(tan_ice), abs=1e-6)
    # with the maximum payload on the forks facing downhill the rear axle is the lighter one
    down = max_standing_slope("field_path_dry", 2500.0, pl.p, -1.0)
    up = max_standing_slope("field_path_dry", 2500.0, pl.p, 1.0)
    assert down < up


def test_issue_scenario_no_longer_runs_away(params: dict) -> None:
    """The steepest accepted downhill with the maximum payload, pump neutral, no brakes at
    all: the drive holds the machine (it creeps by leakage only)."""
    pl = Plant(params)
    slope = -max_standing_slope("field_path_dry", 2500.0, pl.p, -1.0)
    pl.set_environment(surface="field_path_dry", slope=slope, payload_mass=2500.0)
    pl.advance(15.0)
    st = pl.state()
    assert abs(st["velocity"]) < 0.1  # was 62 km/h after 15 s at -0.4 rad / 2500 kg
    assert st["front_normal_force"] > 0.0 and st["rear_normal_force"] > 0.0


def test_overspeed_named(params: dict) -> None:
    st = {"engine_speed": 2900 * RPM, "motor_speed": 5100 * RPM}
    assert overspeed(st, params) == ["engine 2900 rpm > 2800", "motor 5100 rpm > 5000"]
    assert overspeed({"engine_speed": 2400 * RPM, "motor_speed": -4300 * RPM}, params) == []
