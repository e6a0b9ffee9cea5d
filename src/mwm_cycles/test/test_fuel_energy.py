"""Where the fuel goes: the no-load torques against hand-computed values from the plant's
parameters, the plant standing in neutral burning the no-load rate, and Mode B's summary: its
fuel split, energy table (closing to the fuel energy), balance residual and time split."""

from __future__ import annotations

import math
from typing import Any

import pytest

from mwm_cycles.cycles.metrics import ENERGY_ROWS, energy_table, fuel_split
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario
from mwm_plant.machine import RPM_TO_RAD_S, no_load_model
from mwm_plant.physics import Plant, load_params
from mwm_plant.physics.plant import ENERGY_KEYS

W2000 = 2000 * RPM_TO_RAD_S
# hand-computed from config/plant.yaml:
# charge pump: 17 cm^3/rev x 25 bar / 0.8 = 17e-6/(2 pi) m^3/rad x 25e5 Pa / 0.8
CHARGE_NM = 17e-6 / (2 * math.pi) * 25e5 / 0.8  # 8.455 N m
# pump spin loss at 2000 rpm (= the rating speed): the rated torque loss
# D p_r (1/eta_mh - 1) = 78e-6/(2 pi) x 300e5 x (1/0.95 - 1) = 19.60 N m, of which the
# viscous (0.3, at the rating speed) and the constant (1 - 0.6 - 0.3) parts act at dp = 0
SPIN_NM = 78e-6 / (2 * math.pi) * 300e5 * (1 / 0.95 - 1) * (0.3 + 0.1)  # 7.84 N m
# engine friction while firing: 3.5 % of 75 kW at 650 rpm, 19 % at 2400 rpm, torque linear
T_MIN = 0.035 * 75e3 / (650 * RPM_TO_RAD_S)
T_MAX = 0.19 * 75e3 / (2400 * RPM_TO_RAD_S)
FRICTION_NM = T_MIN + (T_MAX - T_MIN) * (2000 - 650) / (2400 - 650)  # 52.55 N m


def test_no_load_torques_are_the_parameters() -> None:
    m = no_load_model()
    assert m.charge_pump_nm() == pytest.approx(CHARGE_NM, rel=1e-9)
    assert CHARGE_NM == pytest.approx(8.455, abs=0.001)
    assert m.pump_spin_nm(W2000) == pytest.approx(SPIN_NM, rel=1e-6)
    assert SPIN_NM == pytest.approx(7.84, abs=0.01)
    # the 3.4 kW of HST drag at 2000 rpm
    assert (CHARGE_NM + SPIN_NM) * W2000 == pytest.approx(3413, abs=2)
    assert m.engine_own_nm(W2000, W2000) == pytest.approx(FRICTION_NM, rel=1e-9)
    assert FRICTION_NM == pytest.approx(52.55, abs=0.01)


@pytest.fixture(scope="module")
def neutral() -> dict[str, list[Any]]:
    """The plant standing, pump in neutral, engine demanded to 2000 rpm: 1 s per sample row
    after 4 s to settle (the rows a recorder would hold, every 10 ms)."""
    pl = Plant(load_params())
    pl.set_command(engine_speed_request=W2000, park_brake_release=False)
    pl.advance(4.0)
    cols: dict[str, list[Any]] = {}
    for _ in range(101):
        st = pl.state()
        st["t"] = st["sim_time"]
        for k, v in st.items():
            cols.setdefault(k, []).append(v)
        pl.advance(0.01)
    return cols


def test_the_plant_in_neutral_burns_the_no_load_rate(neutral: dict[str, list[Any]]) -> None:
    m = no_load_model()
    w = neutral["engine_speed"][-1]
    assert w == pytest.approx(W2000, rel=0.01)  # the governor's droop at the friction load
    rate_l_h = neutral["fuel_rate"][-1] * 1e3 * 3600
    assert rate_l_h == pytest.approx(m.fuel_rate_l_h(w, CHARGE_NM + m.pump_spin_nm(w)), rel=2e-3)
    # the engine alone burns the friction's share of it
    alone = m.fuel_rate_l_h(w, 0.0)
    assert alone / rate_l_h == pytest.approx(
        m.engine_own_nm(w, W2000) / (m.engine_own_nm(w, W2000) + CHARGE_NM + SPIN_NM), rel=3e-3
    )


def test_the_fuel_split_of_standing_in_neutral_is_no_load_and_drag(
    neutral: dict[str, list[Any]],
) -> None:
    fuel_l = (neutral["fuel_used"][-1] - neutral["fuel_used"][0]) * 1e3
    split = fuel_split(neutral, fuel_l, no_load_model())
    assert split is not None
    assert split["work_l"] < 0.01 * fuel_l  # nothing is driven
    drag_share = (CHARGE_NM + SPIN_NM) / (FRICTION_NM + CHARGE_NM + SPIN_NM)  # 23.7 %
    assert split["hst_drag_l"] / fuel_l == pytest.approx(drag_share, abs=0.005)
    assert split["charge_pump_l"] / split["pump_spin_l"] == pytest.approx(
        CHARGE_NM / SPIN_NM, rel=0.01
    )


@pytest.fixture(scope="module")
def mode_b() -> dict[str, Any]:
    return run_scenario(load_scenario("mode_b"), drive_mode="normal").summary


def test_every_energy_flow_is_a_row_of_the_table() -> None:
    rows = {k for k, _ in ENERGY_ROWS}
    fields = {k for k, _ in ENERGY_KEYS} | {"kinetic_energy", "potential_energy"}
    fields |= {"hydraulic_energy", "balance_error"}
    assert rows == (fields - {"fuel_energy", "engine_work"}) | {"engine_heat"}


def test_the_energy_table_closes_to_the_fuel_energy(mode_b: dict[str, Any]) -> None:
    tab = mode_b["energy_table"]
    fuel_kj = tab["fuel_energy_kj"]
    # the fuel energy is the fuel burnt times the heating value (42.7 MJ/kg, 0.835 kg/l)
    assert fuel_kj == pytest.approx(mode_b["fuel_l"] * 0.835 * 42.7e3, rel=2e-5)  # fuel_l: 6 digits
    assert tab["sum_kj"] == pytest.approx(fuel_kj, abs=0.001 * len(ENERGY_ROWS))
    rows = tab["rows"]
    # indicated work / fuel energy is the indicated efficiency: below the engine's peak (the
    # effective 1 / (210 g/kWh x 42.7 MJ/kg) = 40.1 % raised by the friction at full load)
    indicated = fuel_kj - rows["engine_heat"]
    assert 0.35 < indicated / fuel_kj < 0.45
    # the engine's friction and the HST's losses are most of the rest
    assert rows["engine_friction_loss"] > 0.3 * indicated
    assert rows["line_loss"] > 0 and rows["pump_loss"] > 0 and rows["brake_loss"] > 0
    # standstill to standstill on flat ground: nothing stored at the end
    assert abs(rows["kinetic_energy"]) < 1.0 and abs(rows["potential_energy"]) < 0.01
    b = mode_b["energy_balance"]
    assert b["ok"] and b["relative"] < b["bound"] == 0.005
    assert b["reference_kj"] == pytest.approx(
        mode_b["energy_kj"]["engine_work"], rel=0.05
    )  # about the shaft work


def test_mode_b_fuel_and_time_splits_add_up(mode_b: dict[str, Any]) -> None:
    fs = mode_b["fuel_split"]
    parts = fs["engine_no_load_l"] + fs["hst_drag_l"] + fs["work_l"]
    assert parts == pytest.approx(mode_b["fuel_l"], abs=3e-6)
    assert fs["sampled_fuel_l"] == pytest.approx(mode_b["fuel_l"], rel=0.01)
    # the HST's drag against the engine's friction: 16.3 / (52.6 + 16.3) = 23.7 % at 2000 rpm,
    # 12.9 / (40.6 + 12.9) = 24.1 % at idle (850 rpm); less where the combustion torque is
    # smaller than both (the engine slowing down: the friction is served first)
    drag = fs["hst_drag_l"] / (fs["hst_drag_l"] + fs["engine_no_load_l"])
    assert 0.20 < drag < 0.242
    ts = mode_b["time_split"]
    total = ts["driving_s"] + ts["final_approach_s"] + ts["dwell_s"] + ts["standstill_s"]
    assert total == pytest.approx(mode_b["cycle_time_s"], abs=0.002)
    assert ts["marks"] == 4 and ts["dwell_s"] == pytest.approx(6.0, abs=0.02)  # 2 x 3 s
    # 4 marks, the last 1.2 m (less the 0.08 m stop tolerance) at 0.35 m/s at most
    assert ts["final_approach_s"] > 4 * (1.2 - 0.08) / 0.35


def test_the_table_of_two_readings_is_their_difference() -> None:
    e0 = dict.fromkeys([k for k, _ in ENERGY_KEYS], 0.0)
    e0 |= {"kinetic_energy": 100.0, "potential_energy": 0.0, "hydraulic_energy": 10.0}
    e0["balance_error"] = 5.0
    e1 = {k: v + 1000.0 for k, v in e0.items()}
    e1["fuel_energy"] = 20000.0
    e1["engine_work"] = 7000.0  # 7 kJ net
    tab = energy_table(e0, e1)
    # heat = 20 - 7 - 1 (friction) kJ; every other row +1 kJ
    assert tab["rows"]["engine_heat"] == pytest.approx(12.0)
    assert tab["rows"]["balance_error"] == pytest.approx(1.0)
    assert tab["fuel_energy_kj"] == 20.0
