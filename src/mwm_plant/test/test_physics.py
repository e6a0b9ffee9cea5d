"""Physics of the plant checked against values computed by hand from the thesis equations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_testlib import RPM, d8_current, edc_current

from mwm_plant.physics import BURCKHARDT, Plant, load_params, pack
from mwm_plant.physics import layout as L
from mwm_plant.physics.engine import (
    engine_brake_torque,
    friction_torque,
    fuel_mass_rate,
    full_load_torque,
    shuffle_torque,
)
from mwm_plant.physics.tyre import burckhardt

G = 9.81


def settle(pl: Plant, seconds: float) -> dict:
    pl.advance(seconds)
    return pl.state()


# ------------------------------------------------------------------------ actuators
@pytest.mark.parametrize("ratio", [0.0, 0.25, 0.5, 1.0])
def test_edc_current_to_displacement(plant: Plant, ratio: float) -> None:
    plant.set_command(pump_current_a=edc_current(ratio), engine_speed_request=1500 * RPM)
    st = settle(plant, 3.0)
    assert st["pump_displacement_ratio"] == pytest.approx(ratio, abs=1e-3)
    plant.reset()
    plant.set_command(pump_current_b=edc_current(ratio), engine_speed_request=1500 * RPM)
    st = settle(plant, 3.0)
    assert st["pump_displacement_ratio"] == pytest.approx(-ratio, abs=1e-3)


def test_edc_below_threshold_and_saturation(plant: Plant) -> None:
    plant.set_command(pump_current_a=0.340)
    assert settle(plant, 2.0)["pump_displacement_ratio"] == pytest.approx(0.0, abs=1e-9)
    plant.set_command(pump_current_a=0.920)  # Table 5.1 maximum: saturated at full
    assert settle(plant, 3.0)["pump_displacement_ratio"] == pytest.approx(1.0, abs=1e-4)
    with pytest.raises(ValueError, match="pump_current_a"):
        plant.set_command(pump_current_a=0.95)


@pytest.mark.parametrize("ratio", [1.0, 0.8, 0.6, 0.4])
def test_d8_current_to_displacement(plant: Plant, ratio: float) -> None:
    plant.set_command(motor_current=d8_current(ratio))
    assert settle(plant, 4.0)["motor_displacement_ratio"] == pytest.approx(ratio, abs=1e-3)


def test_d8_no_current_is_max_displacement_and_pump_returns_to_neutral(plant: Plant) -> None:
    plant.set_command(pump_current_a=0.7, motor_current=0.594, engine_speed_request=1500 * RPM)
    st = settle(plant, 3.0)
    assert st["motor_displacement_ratio"] == pytest.approx(0.4, abs=1e-3)
    plant.set_command(pump_current_a=0.0, motor_current=0.0)  # current lost
    st = settle(plant, 3.0)
    assert st["pump_displacement_ratio"] == pytest.approx(0.0, abs=1e-4)
    assert st["motor_displacement_ratio"] == pytest.approx(1.0, abs=1e-4)


# ------------------------------------------------------------------------ steady states
def leak_coefficients(p: np.ndarray) -> tuple[float, float, float, float]:
    return p[L.P_H_KLP], p[L.P_H_KEP], p[L.P_H_KLM], p[L.P_H_KEM]


@pytest.mark.parametrize("gear,zp,zm", [(1, 1.0, 1.0), (1, 0.6, 1.0), (2, 1.0, 0.5)])
def test_steady_speed_from_displacements_and_ratios(
    params: dict, gear: int, zp: float, zm: float
) -> None:
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(motor_current=d8_current(zm), engine_speed_request=2000 * RPM, gear_request=gear)
    for k in range(1, 101):  # stroke the pump over 10 s (a full kick in 2nd gear stalls)
        pl.set_command(pump_current_a=edc_current(zp * k / 100))
        pl.advance(0.1)
    st = settle(pl, 30.0)
    p = pl.p
    we, pa, pb = st["engine_speed"], st["pressure_a"], st["pressure_b"]
    dp = pa - pb
    klp, kep, klm, kem = leak_coefficients(p)
    # eq. 4.12 / 4.16 with the laminar leakage: pump delivers Q_P = V_P zp w_e - leaks,
    # the motor swallows Q_M = V_M zm w_M + leaks, Q_P = Q_M in steady state
    q_p = p[L.P_H_DP] * zp * we - klp * dp - kep * pa
    w_m = (q_p - klm * dp - kem * pa) / (p[L.P_H_DM] * zm)
    i_total = (3.5 if gear == 1 else 1.0) * 20.0
    v_hand = w_m / i_total * 0.5  # r_w = 0.5 m, tyre slip ~ 0 at this load
    assert st["velocity"] == pytest.approx(v_hand, rel=2e-3)
    # and the ideal (lossless) value bounds it: within the rated volumetric efficiencies
    v_ideal = we * (78.0 * zp) / (110.0 * zm) / i_total * 0.5
    assert 0.97 * 0.97 * v_ideal < st["velocity"] < v_ideal
    assert st["gear"] == gear


def test_grade_ability_eq_3_2(params: dict) -> None:
    """On a 20 % slope at steady speed the wheels deliver F_w = m g (sin + cos f_r) (3.2)."""
    pl = Plant(params)
    theta = math.atan(20.0 / 100.0)  # (3.1)
    pl.set_environment(surface="asphalt_dry", slope=theta)
    pl.set_command(
        pump_current_a=edc_current(0.5), engine_speed_request=2000 * RPM, brake_torque_front=0.0
    )
    st = settle(pl, 30.0)
    assert st["velocity"] > 0.3 and abs(st["acceleration"]) < 1e-3
    m = 7000.0
    f_r = 0.015
    f_w = m * G * (math.sin(theta) + math.cos(theta) * f_r)
    wheel_torque = st["front_axle_torque"] + st["rear_axle_torque"]
    drag = st["drag_force"]
    assert wheel_torque == pytest.approx((f_w + drag) * 0.5, rel=5e-3)
    # tractive force carries the grade and the drag; rolling resistance acts on the wheels
    ft = st["front_tractive_force"] + st["rear_tractive_force"]
    assert ft == pytest.approx(m * G * math.sin(theta) + drag, rel=5e-3)


def test_relief_limits_tractive_force_in_second_gear(params: dict) -> None:
    """Machine pushing a pile it cannot move: pressure at the relief setting, tractive force
    = motor torque at that pressure (3.8) through the gears (3.10), below adhesion."""
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry", loading_force=60000.0)
    pl.set_command(
        pump_current_a=edc_current(0.25), engine_speed_request=1800 * RPM, gear_request=2
    )
    st = settle(pl, 10.0)
    p = pl.p
    dp = st["pressure_a"] - st["pressure_b"]
    assert st["relief_valve_open"]
    assert 420e5 <= dp <= 430e5
    assert abs(st["velocity"]) < 1e-6
    t_m = p[L.P_H_DM] * dp - (p[L.P_H_CFM] * p[L.P_H_DM] * dp + p[L.P_H_T0M])
    f_hand = t_m * 1.0 * 20.0 * 0.9 * 0.9 / 0.5
    ft = st["front_tractive_force"] + st["rear_tractive_force"]
    assert ft == pytest.approx(f_hand, rel=1e-2)
    assert ft < BURCKHARDT["asphalt_dry"].peak()[1] * 7000 * G


def test_adhesion_limits_tractive_force_in_first_gear(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(surface="ice", loading_force=20000.0)
    pl.set_command(pump_current_a=edc_current(0.25), engine_speed_request=1800 * RPM)
    st = settle(pl, 5.0)
    ft = st["front_tractive_force"] + st["rear_tractive_force"]
    mu_peak = BURCKHARDT["ice"].peak()[1]
    assert ft <= mu_peak * 7000 * G * 1.001
    assert ft >= 0.9 * mu_peak * 7000 * G
    assert st["front_slip"] > 0.5  # the wheels spin on ice


def test_locked_wheel_deceleration_on_ice(params: dict) -> None:
    """Locked wheels slide at mu(s = -1) (eq. 4.32): a = -(c1 (1 - e^-c2) - c3) g."""
    pl = Plant(params)
    pl.set_environment(surface="ice")
    pl.x[L.X_V] = 5.0
    pl.x[L.X_WF] = pl.x[L.X_WR] = 10.0
    pl.x[L.X_WM] = 10.0 * 70.0
    pl.set_command(brake_torque_front=20000.0, brake_torque_rear=20000.0, gear_request=1)
    pl.advance(0.5)
    v0 = pl.state()["velocity"]
    pl.advance(1.0)
    st = pl.state()
    assert st["front_axle_speed"] == 0.0 and st["rear_axle_speed"] == 0.0
    bk = BURCKHARDT["ice"]
    a_hand = -(bk.c1 * (1 - math.exp(-bk.c2)) - bk.c3) * G
    drag = st["drag_force"] / 7000.0
    assert (st["velocity"] - v0) / 1.0 == pytest.approx(a_hand - drag, rel=2e-2)


@pytest.mark.parametrize("name", sorted(BURCKHARDT))
def test_burckhardt_peak_per_surface(name: str) -> None:
    bk = BURCKHARDT[name]
    s = np.linspace(0.0, 1.0, 200001)
    mu = np.array([burckhardt(float(x), bk.c1, bk.c2, bk.c3) for x in s[::50]])
    s_peak, mu_peak = bk.peak()
    # closed form from d(mu)/ds = 0: s* = ln(c1 c2 / c3) / c2
    if bk.c3 > 0:
        assert s_peak == pytest.approx(math.log(bk.c1 * bk.c2 / bk.c3) / bk.c2)
    assert mu.max() == pytest.approx(mu_peak, abs=2e-4)
    assert burckhardt(-0.1, bk.c1, bk.c2, bk.c3) == -burckhardt(0.1, bk.c1, bk.c2, bk.c3)


def test_burckhardt_asphalt_dry_by_hand() -> None:
    bk = BURCKHARDT["asphalt_dry"]
    s_peak, mu_peak = bk.peak()
    assert s_peak == pytest.approx(0.1700, abs=1e-4)
    assert mu_peak == pytest.approx(1.1700, abs=1e-3)


# ------------------------------------------------------------------------ engine
def test_engine_curves_by_hand() -> None:
    p = pack(load_params())
    w_rated = 2400 * RPM
    assert full_load_torque(w_rated, p) * w_rated == pytest.approx(75e3, rel=1e-9)
    # power peak at rated speed: the curve lies below P_max everywhere
    ws = np.linspace(650 * RPM, 2400 * RPM, 500)
    assert max(full_load_torque(float(w), p) * w for w in ws) <= 75e3 * (1 + 1e-9)
    # torque peak at 1600 rpm
    assert max(ws, key=lambda w: full_load_torque(float(w), p)) == pytest.approx(
        1600 * RPM, abs=0.5
    )
    # shuffle torque: 10 % of P_max at 650 rpm, 60 % at 2400 rpm (Table A.1)
    assert shuffle_torque(650 * RPM, p) * 650 * RPM == pytest.approx(7.5e3)
    assert shuffle_torque(w_rated, p) * w_rated == pytest.approx(45e3)
    # friction while firing: 3.5 % of P_max at 650 rpm, 19 % at 2400 rpm
    assert friction_torque(650 * RPM, p) * 650 * RPM == pytest.approx(0.035 * 75e3)
    assert friction_torque(w_rated, p) * w_rated == pytest.approx(0.19 * 75e3)
    # engine brake: nothing at or below the demand, the full shuffle torque beyond e_alw
    w_de = 1500 * RPM
    assert engine_brake_torque(w_de, w_de, p) == 0.0
    full = shuffle_torque(w_de + 200 * RPM, p) - friction_torque(w_de + 200 * RPM, p)
    assert engine_brake_torque(w_de + 200 * RPM, w_de, p) == pytest.approx(full)


def test_fuel_map_minimum_is_210_g_kwh() -> None:
    p = pack(load_params())
    best = math.inf
    for n in np.linspace(650, 2400, 176):
        w = n * RPM
        tf, tfe = full_load_torque(w, p), friction_torque(w, p)
        for fr in np.linspace(0.3, 1.0, 71):
            t_co = fr * (tf + tfe)
            t_id = t_co - tfe
            if t_id <= 1.0:
                continue
            g_kwh = fuel_mass_rate(w, t_co, p) / (t_id * w) * 3.6e9
            best = min(best, g_kwh)
            assert g_kwh >= 210.0 * (1 - 1e-9)
    assert best == pytest.approx(210.0, rel=2e-3)


def test_fuel_never_below_minimum_times_engine_work(params: dict) -> None:
    pl = Plant(params)
    pl.set_command(pump_current_a=0.82, engine_speed_request=2400 * RPM)
    pl.advance(10.0)
    pl.set_command(motor_current=0.594)
    pl.advance(10.0)
    st = pl.state()
    fuel_kg = st["fuel_used"] * 835.0
    work_kwh = st["energy"]["engine_work"] / 3.6e6
    assert work_kwh > 0.05
    assert fuel_kg * 1e3 >= 210.0 * work_kwh
    # lower heating value consistency: fuel energy = mass * 42.7 MJ/kg
    assert st["energy"]["fuel_energy"] == pytest.approx(fuel_kg * 42.7e6, rel=1e-9)


def test_idle_governor_droop(plant: Plant) -> None:
    st = settle(plant, 3.0)
    # proportional governor: idle settles below 850 rpm where rack covers the friction
    assert 820 * RPM < st["engine_speed"] < 850 * RPM
    assert st["velocity"] == 0.0


def test_stall_detected_not_integrated_through(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(loading_force=150000.0)
    pl.set_command(pump_current_a=0.82, engine_speed_request=900 * RPM, gear_request=1)
    pl.advance(10.0)
    st = pl.state()
    assert st["engine_stalled"] and st["engine_speed"] == 0.0
    assert st["fuel_rate"] == 0.0 and st["pump_displacement_ratio"] == pytest.approx(0, abs=1e-3)
    assert all(math.isfinite(v) for v in st.values() if isinstance(v, float))
    pl.reset()
    assert not pl.state()["engine_stalled"]


# ------------------------------------------------------------------------ driveline
def test_shift_interrupts_torque_then_engages(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(pump_current_a=0.82, engine_speed_request=2000 * RPM, motor_current=0.594)
    pl.advance(8.0)
    v_before = pl.state()["velocity"]
    pl.set_command(gear_request=2)
    seen_neutral = 0
    for _ in range(300):
        pl.advance(0.005)
        st = pl.state()
        if st["gear"] == 0:
            seen_neutral += 1
            assert st["gearbox_output_torque"] == 0.0
            assert st["front_axle_torque"] == 0.0
    assert seen_neutral * 0.005 >= 0.2  # at least the neutral phase
    assert pl.state()["gear"] == 2
    # the machine coasted through the interruption and drives on in second gear
    assert pl.state()["velocity"] > 0.8 * v_before
    assert pl.state()["front_tractive_force"] > 0.0


def test_open_differential_splits_torque_locked_equal_speeds(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(surface="ice")
    pl.set_command(pump_current_a=0.6, engine_speed_request=2000 * RPM)
    for _ in range(100):
        pl.advance(0.01)
        st = pl.state()
        assert st["front_axle_torque"] == pytest.approx(st["rear_axle_torque"], rel=1e-9)
    pl.set_command(diff_lock=True)
    pl.advance(1.0)
    for _ in range(100):
        pl.advance(0.01)
        st = pl.state()
        if st["diff_locked"]:
            assert st["front_axle_speed"] == st["rear_axle_speed"]
    assert pl.state()["diff_locked"]


def test_brakes_hold_on_15_percent_slope_without_creep(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(surface="field_path_dry", slope=math.atan(0.15))
    pl.set_command(brake_torque_front=4000.0, brake_torque_rear=4000.0)
    pl.advance(5.0)
    x0 = pl.state()["position"]
    pl.advance(60.0)
    st = pl.state()
    assert abs(st["position"] - x0) < 1e-6
    assert st["velocity"] == pytest.approx(0.0, abs=1e-9)


def test_startup_slip_smooth_from_standstill(params: dict) -> None:
    """Thesis eqs. 4.33/4.34 divide by zero at standstill; the transient slip stays bounded."""
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(pump_current_a=0.82, engine_speed_request=2400 * RPM)
    slips = []
    for _ in range(400):
        pl.advance(0.005)
        st = pl.state()
        slips += [st["front_slip"], st["rear_slip"]]
    assert max(abs(s) for s in slips) < 0.05
    assert all(math.isfinite(s) for s in slips)


def test_reversal_and_hst_braking_four_quadrants(params: dict) -> None:
    pl = Plant(params)
    pl.set_environment(surface="asphalt_dry")
    pl.set_command(pump_current_a=0.82, engine_speed_request=2000 * RPM)
    st = settle(pl, 8.0)
    assert st["velocity"] > 0 and st["pressure_a"] > st["pressure_b"]  # driving forward
    pl.set_command(pump_current_a=edc_current(0.3))  # take the pump back: HST brakes
    pl.advance(0.3)
    st = pl.state()
    assert st["pressure_b"] > st["pressure_a"]  # motor pumps into B
    assert st["pump_torque"] < 0  # the pump drives the engine: engine braking
    assert st["acceleration"] < 0
    pl.set_command(pump_current_a=0.0, pump_current_b=0.82)
    st = settle(pl, 10.0)
    assert st["velocity"] < -0.5 and st["pressure_b"] > st["pressure_a"]  # reverse driving
    pl.set_command(pump_current_b=edc_current(0.2))
    pl.advance(0.3)
    st = pl.state()
    assert st["pressure_a"] > st["pressure_b"] and st["acceleration"] > 0  # reverse braking


def test_payload_and_loading_force_change_normal_loads(params: dict) -> None:
    pl = Plant(params)
    st0 = settle(pl, 1.0)
    assert st0["front_normal_force"] == pytest.approx(7000 * G * 0.5, rel=1e-3)
    pl.set_environment(payload_mass=500.0)
    st = settle(pl, 1.0)
    assert st["total_mass"] == 7500.0
    # payload 1 m ahead of the front axle: front load = m_b g l_R/L + m_p g (L + 1)/L
    assert st["front_normal_force"] == pytest.approx(7000 * G * 0.5 + 500 * G * 4.0 / 3.0, rel=2e-3)
    assert st["front_normal_force"] + st["rear_normal_force"] == pytest.approx(7500 * G)


def test_deterministic(params: dict) -> None:
    def run() -> np.ndarray:
        pl = Plant(params)
        pl.set_command(pump_current_a=0.7, engine_speed_request=2200 * RPM)
        pl.advance(5.0)
        pl.set_command(pump_current_a=0.3, brake_torque_front=2000.0)
        pl.advance(3.0)
        return pl.x.copy()

    assert np.array_equal(run(), run())


def test_bad_input_rejected_state_untouched(plant: Plant) -> None:
    plant.advance(0.5)
    x = plant.x.copy()
    u = plant.u.copy()
    for kwargs in (
        {"pump_current_a": float("nan")},
        {"motor_current": 0.8},
        {"engine_speed_request": float("inf")},
        {"gear_request": 3},
        {"brake_torque_front": -1.0},
    ):
        with pytest.raises(ValueError):
            plant.set_command(pump_current_b=0.5, **kwargs)
    for kwargs in (
        {"slope": 1.0},
        {"surface": "lava"},
        {"payload_mass": float("nan")},
        {"loading_force": -5.0},
    ):
        with pytest.raises(ValueError):
            plant.set_environment(**kwargs)
    with pytest.raises(ValueError):
        plant.advance(float("nan"))
    assert np.array_equal(plant.x, x) and np.array_equal(plant.u, u)
