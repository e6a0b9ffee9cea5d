"""Static maps of the control law with the thesis numbers (eq. 4.6, Figures 5.3 / 5.5)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mwm_hst_controller.control.law import brake_map, engine_speed_demand, regulation
from mwm_hst_controller.control.params import RPM, ControllerParams, RegulationLine

P = ControllerParams()
NORMAL = RegulationLine.from_params(P.normal)
OPTIMAL = RegulationLine.from_params(P.optimal)
N_IDL = 850.0 * RPM
N_MAX = 2400.0 * RPM


def test_engine_speed_demand_eq_4_6() -> None:
    assert engine_speed_demand(0.0, N_IDL, N_MAX) == pytest.approx(850.0 * RPM)
    assert engine_speed_demand(0.5, N_IDL, N_MAX) / RPM == pytest.approx(1625.0)
    assert engine_speed_demand(1.0, N_IDL, N_MAX) / RPM == pytest.approx(2400.0)
    assert engine_speed_demand(1.5, N_IDL, N_MAX) / RPM == pytest.approx(2400.0)


def test_normal_mode_regulation_points() -> None:
    assert regulation(850.0 * RPM, NORMAL) == (0.0, 1.0)
    pump, motor = regulation(1225.0 * RPM, NORMAL)
    assert pump == pytest.approx(0.5) and motor == 1.0
    pump, motor = regulation(1600.0 * RPM, NORMAL)
    assert pump == pytest.approx(1.0) and motor == pytest.approx(1.0)
    pump, motor = regulation(2000.0 * RPM, NORMAL)
    assert pump == 1.0 and motor == pytest.approx(1.0 - 0.5 * 0.6)
    pump, motor = regulation(2400.0 * RPM, NORMAL)
    assert pump == 1.0 and motor == pytest.approx(0.4)
    assert regulation(2600.0 * RPM, NORMAL) == (1.0, pytest.approx(0.4))
    assert regulation(0.0, NORMAL) == (0.0, 1.0)


def test_optimal_mode_secondary_regulation_starts_at_1100() -> None:
    pump, motor = regulation(1100.0 * RPM, OPTIMAL)
    assert pump == pytest.approx(1.0) and motor == pytest.approx(1.0)
    pump, motor = regulation(1101.0 * RPM, OPTIMAL)
    assert pump == 1.0 and motor < 1.0
    pump, motor = regulation(1099.0 * RPM, OPTIMAL)
    assert pump < 1.0 and motor == 1.0
    # in the normal mode 1101 rpm is still primary regulation
    pump, motor = regulation(1101.0 * RPM, NORMAL)
    assert pump < 1.0 and motor == 1.0
    assert regulation(2400.0 * RPM, OPTIMAL)[1] == pytest.approx(0.4)


@given(st.floats(min_value=0.0, max_value=400.0))
def test_never_primary_and_secondary_together(n: float) -> None:
    for line in (NORMAL, OPTIMAL):
        pump, motor = regulation(n, line)
        assert 0.0 <= pump <= 1.0 and 0.4 <= motor <= 1.0
        assert pump == 1.0 or motor == 1.0


@given(st.floats(min_value=0.0, max_value=400.0), st.floats(min_value=0.0, max_value=400.0))
def test_regulation_monotonic(a: float, b: float) -> None:
    lo, hi = min(a, b), max(a, b)
    p_lo, m_lo = regulation(lo, NORMAL)
    p_hi, m_hi = regulation(hi, NORMAL)
    assert p_lo <= p_hi and m_lo >= m_hi


def test_brake_pedal_map() -> None:
    assert brake_map(0.0, 0.3) == (0.0, 0.0)
    assert brake_map(0.15, 0.3) == (pytest.approx(0.5), 0.0)  # inching: half the pump taken back
    assert brake_map(0.3, 0.3) == (1.0, 0.0)  # pump at zero, service brakes not yet
    assert brake_map(0.65, 0.3) == (1.0, pytest.approx(0.5))
    assert brake_map(1.0, 0.3) == (1.0, 1.0)
    assert brake_map(float("nan"), 0.3) == (0.0, 0.0)
