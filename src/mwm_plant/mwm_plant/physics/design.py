"""HST powertrain design calculator of thesis Section 3.5 (eqs. 3.1-3.15, Table 3.1).

A first sizing of pump, motor and gear ratios from the machine data and the customer demands
(maximum tractive force or grade ability, maximum speed). Run it over the plant's parameter
set with ``mwm-hst-design`` (see ``main``); every quantity is printed with its equation.

Notes on the thesis' equations:
* (3.11) uses v_max in km/h: 0.377 = 2 pi 60 / 1000 turns km/h and rpm into each other.
* (3.15) as printed defines V_min^P by itself; it is the minimum MOTOR displacement that the
  pump's maximum flow needs at the maximum motor speed: V_min^M = V_max^P n_max^P eta_v / n_max^M.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from .params import ParameterError, load_params

G = 9.81


@dataclass(frozen=True)
class DesignInput:
    mass_kg: float  # m_CoG (loaded)
    wheel_radius_m: float  # r_w
    engine_power_w: float  # P_max
    engine_speed_rpm: float  # n_max^P (pump speed = engine speed)
    grade_pct: float  # delta, maximum grade ability
    rolling_resistance: float  # f_r
    adhesion: float  # mu_L
    v_max_kmh: float  # maximum vehicle speed
    v_max_first_kmh: float  # maximum speed in first gear (two-speed gearbox)
    gears: int  # Z
    eta_gearbox: float  # eta_GB
    eta_hst: float  # eta_HST
    motor_displacement_cc: float  # V_max^M of the chosen motor frame
    delta_p_bar: float  # design pressure difference
    eta_mh_motor: float  # eta_mh^M
    eta_v_pump: float  # eta_v^P
    motor_ratio_range: float  # R^M = V_max^M / V_min^M
    second_gear_ratio: float  # i_2 (including the final drive)


@dataclass(frozen=True)
class DesignResult:
    slope_rad: float  # (3.1)
    tractive_force_n: float  # (3.2), adhesion-limited
    adhesion_limited: bool
    corner_power_w: float  # (3.3)
    r_gm: float  # (3.4)
    r_hst: float  # (3.5)
    selection: str  # Table 3.1
    motor_corner_power_w: float  # (3.7)
    motor_max_torque_nm: float  # (3.8)
    wheel_max_torque_nm: float  # (3.9)
    first_gear_ratio: float  # (3.10), including the final drive
    motor_max_speed_rpm: float  # (3.11)
    pump_displacement_constant_cc: float  # (3.12)
    pump_displacement_variable_cc: float  # (3.13)
    pump_displacement_two_speed_cc: float  # (3.14)
    motor_min_displacement_cc: float  # (3.15), see module note


def select_units(r_hst: float) -> str:
    """Table 3.1: rules for pump and motor selection."""
    if r_hst <= 3.5:
        return "variable displacement pump + constant motor"
    if r_hst <= 7.0:
        return "variable displacement pump + swashplate motor"
    if r_hst <= 12.0:
        return "variable displacement pump + bent axis motor"
    return "beyond Table 3.1 (R_HST > 12): more gears needed"


def design(d: DesignInput) -> DesignResult:
    for name, val in asdict(d).items():
        if not math.isfinite(float(val)) or float(val) < 0.0:
            raise ValueError(f"design input '{name}' must be finite and >= 0, got {val}")
    if d.gears < 1:
        raise ValueError("design input 'gears' must be >= 1")
    theta = math.atan(d.grade_pct / 100.0)  # (3.1)
    fw = d.mass_kg * G * (math.sin(theta) + math.cos(theta) * d.rolling_resistance)  # (3.2)
    f_adh = d.mass_kg * G * d.adhesion
    limited = fw > f_adh
    fw = min(fw, f_adh)
    v_max = d.v_max_kmh / 3.6
    pc = fw * v_max  # (3.3)
    r_gm = pc / (d.engine_power_w * d.eta_gearbox * d.eta_hst)  # (3.4)
    r_hst = r_gm ** (1.0 / d.gears)  # (3.5)
    pcm = r_hst * d.engine_power_w  # (3.7)
    vm = d.motor_displacement_cc * 1e-6
    t_m = vm * d.delta_p_bar * 1e5 * d.eta_mh_motor / (2.0 * math.pi)  # (3.8)
    t_w = d.mass_kg * G * d.adhesion * d.wheel_radius_m  # (3.9)
    i1 = t_w / (t_m * d.eta_gearbox)  # (3.10)
    n_m = d.v_max_kmh * d.second_gear_ratio / (0.377 * d.wheel_radius_m)  # (3.11)
    n_p = d.engine_speed_rpm
    vp_const = d.motor_displacement_cc * n_m / (n_p * (1.0 / d.eta_v_pump))  # (3.12) as printed
    vp_var = d.motor_displacement_cc * n_m / (d.motor_ratio_range * n_p) / d.eta_v_pump  # (3.13)
    vp_two = vp_var * d.v_max_first_kmh / d.v_max_kmh  # (3.14)
    vm_min = vp_two * n_p * d.eta_v_pump / n_m  # (3.15), see module note
    return DesignResult(
        theta,
        fw,
        limited,
        pc,
        r_gm,
        r_hst,
        select_units(r_hst),
        pcm,
        t_m,
        t_w,
        i1,
        n_m,
        vp_const,
        vp_var,
        vp_two,
        vm_min,
    )


def input_from_params(
    values: dict[str, float], grade_pct: float, v_max_kmh: float, adhesion: float, payload_kg: float
) -> DesignInput:
    """Machine data from a plant parameter set; the demands come from the caller."""
    i_f = values["differential.final_ratio"]
    i1 = values["gearbox.ratio_1"] * i_f
    i2 = values["gearbox.ratio_2"] * i_f
    return DesignInput(
        mass_kg=values["body.mass_kg"] + payload_kg,
        wheel_radius_m=values["wheels.radius_m"],
        engine_power_w=values["engine.max_power_kw"] * 1e3,
        engine_speed_rpm=values["engine.max_speed_rpm"],
        grade_pct=grade_pct,
        rolling_resistance=0.05,
        adhesion=adhesion,
        v_max_kmh=v_max_kmh,
        v_max_first_kmh=v_max_kmh * i2 / i1,
        gears=2,
        eta_gearbox=values["gearbox.efficiency"] * values["differential.efficiency"],
        eta_hst=0.85,
        motor_displacement_cc=values["hst.motor_displacement_cc"],
        delta_p_bar=values["hst.relief_pressure_bar"],
        eta_mh_motor=values["hst.motor_mh_efficiency"],
        eta_v_pump=values["hst.pump_volumetric_efficiency"],
        motor_ratio_range=1.0 / values["hst.motor_min_ratio"],
        second_gear_ratio=i2,
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="mwm-hst-design", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--params", action="append", default=[], help="plant parameter YAML (repeatable)"
    )
    ap.add_argument("--grade-pct", type=float, default=30.0, help="grade ability demand [%%]")
    ap.add_argument("--vmax-kmh", type=float, default=40.0, help="maximum speed demand [km/h]")
    ap.add_argument("--adhesion", type=float, default=0.6, help="longitudinal friction mu_L")
    ap.add_argument("--payload-kg", type=float, default=0.0)
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    a = ap.parse_args(argv)
    try:
        values = load_params(*a.params)
        d = input_from_params(values, a.grade_pct, a.vmax_kmh, a.adhesion, a.payload_kg)
        res = design(d)
    except (ParameterError, ValueError) as exc:
        print(f"mwm-hst-design: {exc}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps({"input": asdict(d), "result": asdict(res)}))
        return 0
    for k, v in asdict(res).items():
        print(f"{k:34s} {v:.4g}" if isinstance(v, float) else f"{k:34s} {v}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
