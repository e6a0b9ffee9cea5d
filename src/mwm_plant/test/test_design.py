"""HST design calculator (thesis 3.5) against numbers worked by hand."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest

from mwm_plant.physics.design import DesignInput, design, main, select_units

BASE = DesignInput(
    mass_kg=7000.0,
    wheel_radius_m=0.5,
    engine_power_w=75e3,
    engine_speed_rpm=2400.0,
    grade_pct=30.0,
    rolling_resistance=0.05,
    adhesion=0.6,
    v_max_kmh=40.0,
    v_max_first_kmh=40.0 / 3.5,
    gears=2,
    eta_gearbox=0.81,
    eta_hst=0.85,
    motor_displacement_cc=110.0,
    delta_p_bar=420.0,
    eta_mh_motor=0.95,
    eta_v_pump=0.97,
    motor_ratio_range=2.5,
    second_gear_ratio=20.0,
)


def test_equations_by_hand() -> None:
    r = design(BASE)
    theta = math.atan(0.3)
    assert r.slope_rad == pytest.approx(0.291457, rel=1e-5)  # (3.1)
    fw = 7000 * 9.81 * (math.sin(theta) + math.cos(theta) * 0.05)  # (3.2) = 23 021 N
    assert r.tractive_force_n == pytest.approx(fw) and fw == pytest.approx(23021, abs=1)
    assert r.corner_power_w == pytest.approx(fw * 40 / 3.6)  # (3.3)
    assert r.r_gm == pytest.approx(fw * 40 / 3.6 / (75e3 * 0.81 * 0.85))  # (3.4) = 4.954
    assert r.r_hst == pytest.approx(math.sqrt(r.r_gm))  # (3.5), Z = 2
    assert r.selection == "variable displacement pump + constant motor"  # Table 3.1
    assert r.motor_max_torque_nm == pytest.approx(110e-6 * 420e5 * 0.95 / (2 * math.pi))  # (3.8)
    assert r.wheel_max_torque_nm == pytest.approx(7000 * 9.81 * 0.6 * 0.5)  # (3.9)
    assert r.first_gear_ratio == pytest.approx(20601.0 / (698.46 * 0.81), rel=1e-3)  # (3.10)
    assert r.motor_max_speed_rpm == pytest.approx(40 * 20 / (0.377 * 0.5))  # (3.11)
    n_m = 40 * 20 / (0.377 * 0.5)
    assert r.pump_displacement_variable_cc == pytest.approx(110 * n_m / (2.5 * 2400) / 0.97)


def test_adhesion_limit_and_table_3_1() -> None:
    r = design(replace(BASE, grade_pct=100.0, adhesion=0.5))
    assert r.adhesion_limited and r.tractive_force_n == pytest.approx(7000 * 9.81 * 0.5)
    assert select_units(3.5).endswith("constant motor")
    assert select_units(5.0).endswith("swashplate motor")
    assert select_units(12.0).endswith("bent axis motor")
    with pytest.raises(ValueError, match="mass_kg"):
        design(replace(BASE, mass_kg=float("nan")))


def test_cli_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--json", "--grade-pct", "25", "--vmax-kmh", "35"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["input"]["grade_pct"] == 25.0 and out["result"]["r_hst"] > 1.0
    assert main(["--params", "/nonexistent.yaml"]) == 2
