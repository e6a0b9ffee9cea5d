"""The spring-applied, hydraulically released park brake: sizing by hand, ramps, hold."""

from __future__ import annotations

import math

import pytest
from plant_testlib import RPM, edc_current

from mwm_plant.physics import Plant
from mwm_plant.physics import layout as L

G = 9.81
GRADE_25 = math.atan(0.25)  # 0.2450 rad


def test_holding_torque_sized_for_maximum_mass_on_maximum_slope(params: dict) -> None:
    """Hand calculation: the down-slope force of the heaviest accepted machine on the steepest
    accepted slope, m g sin(theta) = (7000 + 2500) 9.81 sin(0.4) = 36.29 kN, is
    18.15 kN m at r = 0.5 m. With the payload on the forks the rear axle may carry little, so
    ONE axle's park brake must hold it alone: 20 kN m per axle is a 10 % margin."""
    m = params["body.mass_kg"] + params["body.max_payload_kg"]
    assert m == 9500.0
    theta = params["body.max_slope_rad"]
    need = m * G * math.sin(theta) * params["wheels.radius_m"]
    assert need == pytest.approx(18146.0, abs=2.0)  # by hand, above
    assert params["wheels.park_brake_torque_nm"] >= 1.1 * need - 1.0


def test_reset_leaves_it_released_and_it_ramps(params: dict) -> None:
    pl = Plant(params)
    assert not pl.state()["park_brake_applied"] and pl.state()["park_brake_torque"] == 0.0
    pl.set_command(park_brake_release=False)
    t_on = params["wheels.park_brake_engage_time_s"]  # 0.5 s
    pl.advance(t_on / 2)
    st = pl.state()
    assert st["park_brake_applied"]
    assert st["park_brake_torque"] == pytest.approx(10000.0, rel=1e-6)  # linear: half way
    pl.advance(t_on / 2)
    assert pl.state()["park_brake_torque"] == pytest.approx(20000.0, rel=1e-9)
    pl.advance(1.0)
    assert pl.state()["park_brake_torque"] == 20000.0  # holds at the holding torque
    pl.set_command(park_brake_release=True)
    pl.advance(params["wheels.park_brake_release_time_s"] / 2)  # 0.15 s
    assert pl.state()["park_brake_torque"] == pytest.approx(10000.0, rel=1e-6)
    pl.advance(params["wheels.park_brake_release_time_s"] / 2 + 0.01)
    st = pl.state()
    assert st["park_brake_torque"] == 0.0 and not st["park_brake_applied"]


def _drive_then_stop(pl: Plant, park: bool) -> tuple[float, float]:
    """Drive up the slope for 3 s, then lose the commander: currents 0, idle (and the park
    brake applied when ``park``). Returns (position at 2 s after the loss, 60 s later)."""
    pl.set_command(pump_current_a=edc_current(0.6), engine_speed_request=1800 * RPM, gear_request=1)
    pl.advance(3.0)
    assert pl.state()["velocity"] > 0.3
    pl.set_command(
        pump_current_a=0.0,
        motor_current=0.0,
        engine_speed_request=850 * RPM,
        park_brake_release=not park,
    )
    pl.advance(2.0)
    x0 = pl.state()["position"]
    pl.advance(60.0)
    return x0, pl.state()["position"]


def test_park_brake_holds_on_25_percent_without_creep(params: dict) -> None:
    """Without it the HST alone lets the machine creep back through its leakage (issue 11:
    0.14 m in 10 s on 25 %); with it the machine stands still to the micrometre."""
    pl = Plant(params)
    pl.set_environment(surface="field_path_dry", slope=GRADE_25)
    x0, x1 = _drive_then_stop(pl, park=False)
    assert x1 - x0 < -0.05  # creeps back more than 5 cm in 60 s: the finding
    pl = Plant(params)
    pl.set_environment(surface="field_path_dry", slope=GRADE_25)
    x0, x1 = _drive_then_stop(pl, park=True)
    assert abs(x1 - x0) < 1e-6
    st = pl.state()
    assert abs(st["velocity"]) < 1e-12 and st["park_brake_applied"]
    assert st["front_axle_speed"] == 0.0 and st["rear_axle_speed"] == 0.0


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["uphill", "downhill"])
def test_park_brake_holds_maximum_payload_on_steep_slope(params: dict, sign: float) -> None:
    """Maximum payload on the forks, parked on a 30 % slope facing up or down: the park brake
    alone (no service brake, pump neutral) holds it."""
    pl = Plant(params)
    pay = params["body.max_payload_kg"]
    pl.set_environment(surface="asphalt_dry", slope=sign * math.atan(0.30), payload_mass=pay)
    pl.set_command(park_brake_release=False)
    pl.advance(2.0)
    x0 = pl.state()["position"]
    pl.advance(60.0)
    st = pl.state()
    assert abs(st["position"] - x0) < 1e-6
    assert st["energy"]["brake_loss"] >= 0.0


def test_park_brake_stops_a_rolling_machine_and_books_the_energy(params: dict) -> None:
    """Applied while driving at about 1 m/s on the level (first gear): the machine stops, the
    kinetic energy goes to brake_loss and the balance still closes."""
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(pump_current_a=edc_current(1.0), engine_speed_request=2000 * RPM)
    pl.advance(8.0)
    v0 = pl.state()["velocity"]
    assert v0 > 0.8
    e0 = pl.state()["energy"]["brake_loss"]
    pl.set_command(pump_current_a=0.0, park_brake_release=False)
    pl.advance(5.0)
    st = pl.state()
    assert abs(st["velocity"]) < 1e-9
    e = st["energy"]
    assert e["brake_loss"] - e0 > 0.5 * 7000.0 * v0**2 * 0.3
    assert abs(e["balance_error"]) < 0.005 * e["engine_work"]
    assert pl.x[L.X_PARK_T] == params["wheels.park_brake_torque_nm"]
