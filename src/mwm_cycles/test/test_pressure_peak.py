"""The loop pressure peaks above the 420 bar relief setting (issue 13: max_speed optimal 445 bar,
mode_a rpm=1700 447 bar) are the relief valve's characteristic: it is differential (420 bar
over the low line, which the check valves hold at the 25 bar charge pressure) and passes
30 l/min per bar above its setting. The peak comes at the on-the-fly 1 -> 2 upshift with the
pump at full stroke, when the synchroniser slows the motor to the second gear's speed and the
pump flow has to go over the relief. Hand-computed bounds from the packaged parameters."""

from __future__ import annotations

from typing import Any

import pytest

from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario

RELIEF_BAR, K_LPM_BAR, CHARGE_BAR = 420.0, 30.0, 25.0
PUMP_CC = 78.0


@pytest.fixture(scope="module")
def max_speed() -> Any:
    return run_scenario(load_scenario("max_speed"), drive_mode="optimal")


def test_the_peak_is_the_relief_at_the_upshift(max_speed: Any) -> None:
    pk = max_speed.summary["pressure_peak"]
    # the low line at the charge pressure (the check valves' drop under 0.1 bar)
    assert pk["low_line_bar"] == pytest.approx(CHARGE_BAR, abs=0.2)
    # over the relief's setting by the flow it passes, at most the whole pump flow at that
    # engine speed: 78 cm^3 x n
    q_max = PUMP_CC * pk["engine_speed_rpm"] / 1000.0  # l/min
    assert RELIEF_BAR < pk["difference_bar"] < RELIEF_BAR + q_max / K_LPM_BAR
    assert pk["relief_flow_l_min"] == pytest.approx(
        (pk["difference_bar"] - RELIEF_BAR) * K_LPM_BAR, abs=0.1
    )
    assert pk["high_line_bar"] < CHARGE_BAR + RELIEF_BAR + q_max / K_LPM_BAR
    # at the upshift: the gearbox is synchronising (gear 0) or has just engaged second gear
    c = max_speed.columns
    i = c["t"].index(pk["t_s"]) if pk["t_s"] in c["t"] else None
    assert i is not None
    assert 0 in c["gear"][max(i - 30, 0) : i + 1] and pk["gear"] in (0, 2)


def test_whenever_the_relief_is_open_it_follows_its_characteristic(max_speed: Any) -> None:
    """At the upshift and once in the stop from 33 km/h (the machine braked below the
    operator's target in second gear, the joystick pushed again: the pump strokes up and the
    drive pressure meets the relief): never above the setting plus the pump's flow."""
    c = max_speed.columns
    opened = [k for k, r in enumerate(c["relief_valve_open"]) if r]
    assert opened and len(opened) * 0.01 < 0.5  # s in all
    for k in opened:
        hi = max(c["pressure_a"][k], c["pressure_b"][k]) / 1e5
        lo = min(c["pressure_a"][k], c["pressure_b"][k]) / 1e5
        q_pump = abs(c["pump_flow"][k]) * 6e4  # l/min
        assert lo == pytest.approx(CHARGE_BAR, abs=0.5)
        assert RELIEF_BAR < hi - lo < RELIEF_BAR + q_pump / K_LPM_BAR + 0.05
