"""Output stage: displacement demands -> solenoid currents -> PWM duty (thesis Tables 5.1, 5.2).

H1 A3 EDC (pump), one proportional solenoid per direction (A forward, B reverse):

* pump ratio exactly 0 -> both solenoids 0 A (de-energised: the servo spring centres the
  swashplate, the safe state);
* 0 < |ratio| <= 1 -> ``threshold + |ratio| * (end - threshold)`` = 0.350 .. 0.820 A on the
  solenoid of the demanded direction, the other one 0 A; never above ``max_current`` (0.920 A).

S51 D8 (motor): ``start_current`` 0.320 A = MAXIMUM displacement .. ``end_current`` 0.594 A =
minimum displacement ``min_displacement_ratio`` (0.4); never above ``max_current`` 0.750 A.
No current means maximum displacement: the fail-safe position of the motor (lowest speed,
highest output torque, strongest HST braking).

These maps are the exact inverses of the plant's (``mwm_plant``)::

    pump ratio  = clip((i - 0.350) / (0.820 - 0.350), 0, 1)        (A positive, B negative)
    motor ratio = 1 - clip((i - 0.320) / (0.594 - 0.320), 0, 1) * (1 - min_displacement_ratio)

PWM: duty = I * R(T) / U_supply for a 24 V low-side/high-side current driver.  EDC coil
resistance is linear between 14.20 Ohm at 20 degC and 17.52 Ohm at 80 degC (Table 5.1,
extrapolated linearly outside).  The D8 datasheet gives NA at 80 degC, so R(T) = R20 * (1 +
alpha * (T - 20)) with the copper coefficient alpha = 0.00393 1/K.  If a current needs a duty
above 1 it cannot be reached: the duty is clipped to 1 and ``supply_limited`` is set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import D8Params, DriverParams, EdcParams


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def edc_currents(pump_ratio: float, edc: EdcParams) -> tuple[float, float]:
    """Signed pump ratio (-1..1) -> (current A, current B) [A]; NaN -> (0, 0)."""
    if not math.isfinite(pump_ratio) or pump_ratio == 0.0:
        return 0.0, 0.0
    r = _clip(abs(pump_ratio), 0.0, 1.0)
    i = edc.threshold_current + r * (edc.end_current - edc.threshold_current)
    i = _clip(i, 0.0, edc.max_current)
    return (i, 0.0) if pump_ratio > 0.0 else (0.0, i)


def edc_ratio(current_a: float, current_b: float, edc: EdcParams) -> float:
    """Plant-side map (for checks): currents -> signed pump ratio."""
    span = edc.end_current - edc.threshold_current
    ra = _clip((current_a - edc.threshold_current) / span, 0.0, 1.0)
    rb = _clip((current_b - edc.threshold_current) / span, 0.0, 1.0)
    return ra - rb


def d8_current(motor_ratio: float, d8: D8Params) -> float:
    """Motor ratio (min_displacement_ratio..1) -> D8 current [A]; NaN -> 0 A (max displacement).

    Ratio 1 gives the start current 0.320 A (energised, at maximum displacement); ratios below
    the minimum are clipped to the end current 0.594 A.
    """
    if not math.isfinite(motor_ratio):
        return 0.0
    span_ratio = 1.0 - d8.min_displacement_ratio
    if span_ratio <= 0.0:
        return d8.start_current
    x = _clip((1.0 - motor_ratio) / span_ratio, 0.0, 1.0)
    i = d8.start_current + x * (d8.end_current - d8.start_current)
    return _clip(i, 0.0, d8.max_current)


def d8_ratio(current: float, d8: D8Params) -> float:
    """Plant-side map (for checks): D8 current -> motor ratio."""
    x = _clip((current - d8.start_current) / (d8.end_current - d8.start_current), 0.0, 1.0)
    return 1.0 - x * (1.0 - d8.min_displacement_ratio)


def edc_resistance(temperature_c: float, edc: EdcParams) -> float:
    """[Ohm] EDC coil resistance, linear through the 20 degC and 80 degC datasheet values."""
    slope = (edc.resistance_80c - edc.resistance_20c) / 60.0
    return max(edc.resistance_20c + slope * (temperature_c - 20.0), 1e-3)


def d8_resistance(temperature_c: float, d8: D8Params) -> float:
    """[Ohm] D8 coil resistance: R20 * (1 + alpha (T - 20)), copper alpha (datasheet: NA)."""
    return max(d8.resistance_20c * (1.0 + d8.temp_coefficient * (temperature_c - 20.0)), 1e-3)


def pwm_duty(current: float, resistance: float, supply_voltage: float) -> tuple[float, bool]:
    """(duty clipped to 0..1, supply_limited) for a steady current through a coil."""
    if not math.isfinite(current) or current <= 0.0:
        return 0.0, False
    d = current * resistance / supply_voltage
    if d > 1.0:
        return 1.0, True
    return d, False


@dataclass(frozen=True)
class PwmReport:
    """PWM state of the three solenoid drivers."""

    pwm_frequency_pump: float  # [Hz]
    pwm_frequency_motor: float  # [Hz]
    duty_pump_a: float  # [1]
    duty_pump_b: float  # [1]
    duty_motor: float  # [1]
    supply_limited: bool


class OutputStage:
    """Current maps and PWM report with the coil resistances precomputed."""

    def __init__(self, edc: EdcParams, d8: D8Params, driver: DriverParams) -> None:
        self.edc = edc
        self.d8 = d8
        self.driver = driver
        self.r_edc = edc_resistance(driver.coil_temperature_c, edc)
        self.r_d8 = d8_resistance(driver.coil_temperature_c, d8)

    def currents(self, pump_ratio: float, motor_ratio: float) -> tuple[float, float, float]:
        """(pump A, pump B, motor) currents [A]."""
        ia, ib = edc_currents(pump_ratio, self.edc)
        return ia, ib, d8_current(motor_ratio, self.d8)

    def pwm(self, current_a: float, current_b: float, current_motor: float) -> PwmReport:
        u = self.driver.supply_voltage
        da, la = pwm_duty(current_a, self.r_edc, u)
        db, lb = pwm_duty(current_b, self.r_edc, u)
        dm, lm = pwm_duty(current_motor, self.r_d8, u)
        return PwmReport(
            pwm_frequency_pump=self.edc.pwm_frequency_hz,
            pwm_frequency_motor=self.d8.pwm_frequency_hz,
            duty_pump_a=da,
            duty_pump_b=db,
            duty_motor=dm,
            supply_limited=la or lb or lm,
        )
