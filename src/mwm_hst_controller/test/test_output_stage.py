"""Output stage: solenoid current maps (Tables 5.1, 5.2) and the PWM report."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mwm_hst_controller.control.output_stage import (
    OutputStage,
    d8_current,
    d8_ratio,
    d8_resistance,
    edc_currents,
    edc_ratio,
    edc_resistance,
    pwm_duty,
)
from mwm_hst_controller.control.params import ControllerParams, DriverParams

P = ControllerParams()
EDC = P.edc
D8 = P.d8


def test_edc_zero_demand_is_de_energised() -> None:
    assert edc_currents(0.0, EDC) == (0.0, 0.0)
    assert edc_currents(-0.0, EDC) == (0.0, 0.0)
    assert edc_currents(float("nan"), EDC) == (0.0, 0.0)


def test_edc_just_positive_demand_reaches_threshold() -> None:
    ia, ib = edc_currents(1e-9, EDC)
    assert ia >= 0.350 and ib == 0.0
    ia, ib = edc_currents(-1e-9, EDC)
    assert ia == 0.0 and ib >= 0.350


def test_edc_full_demand_is_end_current() -> None:
    assert edc_currents(1.0, EDC) == pytest.approx((0.820, 0.0))
    assert edc_currents(-1.0, EDC) == pytest.approx((0.0, 0.820))
    assert edc_currents(5.0, EDC) == pytest.approx((0.820, 0.0))


def test_edc_half_is_linear() -> None:
    assert edc_currents(0.5, EDC)[0] == pytest.approx(0.350 + 0.5 * 0.470)


def test_d8_map_ends() -> None:
    assert d8_current(1.0, D8) == pytest.approx(0.320)  # full displacement
    assert d8_current(0.4, D8) == pytest.approx(0.594)  # minimum displacement
    assert d8_current(0.7, D8) == pytest.approx(0.320 + 0.5 * 0.274)
    assert d8_current(0.1, D8) == pytest.approx(0.594)  # clipped at the minimum
    assert d8_current(float("nan"), D8) == 0.0  # no current = maximum displacement


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_currents_never_above_maximum(r: float) -> None:
    ia, ib = edc_currents(r, EDC)
    assert 0.0 <= ia <= 0.920 and 0.0 <= ib <= 0.920
    assert ia == 0.0 or ib == 0.0  # only one solenoid at a time
    assert 0.0 <= d8_current(r, D8) <= 0.750


@given(st.floats(min_value=-1.0, max_value=1.0))
def test_edc_inverse_matches_plant_map(r: float) -> None:
    ia, ib = edc_currents(r, EDC)
    assert edc_ratio(ia, ib, EDC) == pytest.approx(r, abs=1e-12)


@given(st.floats(min_value=0.4, max_value=1.0))
def test_d8_inverse_matches_plant_map(m: float) -> None:
    i = d8_current(m, D8)
    # the plant's formula, written out
    plant = 1.0 - min(max((i - 0.320) / (0.594 - 0.320), 0.0), 1.0) * (1.0 - 0.4)
    assert plant == pytest.approx(m, abs=1e-12)
    assert d8_ratio(i, D8) == pytest.approx(m, abs=1e-12)


def test_no_current_is_maximum_motor_displacement() -> None:
    assert d8_ratio(0.0, D8) == 1.0
    assert edc_ratio(0.0, 0.0, EDC) == 0.0


def test_coil_resistances() -> None:
    assert edc_resistance(20.0, EDC) == pytest.approx(14.20)
    assert edc_resistance(80.0, EDC) == pytest.approx(17.52)
    assert edc_resistance(50.0, EDC) == pytest.approx((14.20 + 17.52) / 2)
    assert d8_resistance(20.0, D8) == pytest.approx(21.2)
    assert d8_resistance(80.0, D8) == pytest.approx(21.2 * (1 + 0.00393 * 60))


def test_pwm_duty_20c() -> None:
    d, lim = pwm_duty(0.820, edc_resistance(20.0, EDC), 24.0)
    assert d == pytest.approx(0.820 * 14.20 / 24.0) and d == pytest.approx(0.4852, abs=1e-4)
    assert not lim


def test_pwm_duty_80c() -> None:
    d, lim = pwm_duty(0.920, edc_resistance(80.0, EDC), 24.0)
    assert 0.920 * 17.52 == pytest.approx(16.12, abs=0.01)
    assert d == pytest.approx(0.6716, abs=1e-4)
    assert not lim


def test_pwm_supply_limited_at_12v() -> None:
    d, lim = pwm_duty(0.920, edc_resistance(80.0, EDC), 12.0)
    assert lim and d == 1.0


def test_output_stage_report() -> None:
    hot12 = DriverParams(supply_voltage=12.0, coil_temperature_c=80.0)
    stage = OutputStage(EDC, D8, hot12)
    ia, ib, im = stage.currents(1.0, 0.4)
    rep = stage.pwm(ia, ib, im)
    assert 0.82 * 17.52 / 12.0 > 1.0  # 14.4 V needed, 12 V available
    assert rep.duty_pump_a == 1.0  # clipped
    assert rep.supply_limited
    assert rep.duty_pump_b == 0.0
    r_d8 = 21.2 * (1 + 0.00393 * 60)
    assert rep.duty_motor == pytest.approx(min(1.0, 0.594 * r_d8 / 12.0))
    stage24 = OutputStage(EDC, D8, DriverParams())
    rep24 = stage24.pwm(*stage24.currents(1.0, 0.4))
    assert not rep24.supply_limited
    assert rep24.pwm_frequency_pump == 100.0 and rep24.pwm_frequency_motor == 100.0
    assert rep24.duty_motor == pytest.approx(0.594 * 21.2 / 24.0)
    assert math.isfinite(rep24.duty_pump_a)
