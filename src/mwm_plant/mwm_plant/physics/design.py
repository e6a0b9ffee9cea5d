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
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from .params import ParameterError, load_params

G = 9.81


def _f(what: str, unit: str = "") -> Any:
    """A field with its name in words and its unit: what ``mwm-hst-design`` prints."""
    return field(metadata={"what": what, "unit": unit})


@dataclass(frozen=True)
class DesignInput:
    mass_kg: float = _f("loaded mass m_CoG", "kg")
    wheel_radius_m: float = _f("wheel radius r_w (dynamic)", "m")
    engine_power_w: float = _f("engine maximum power P_max", "W")
    engine_speed_rpm: float = _f("maximum pump (engine) speed n_max^P", "rpm")
    grade_pct: float = _f("grade ability demand delta", "%")
    rolling_resistance: float = _f("rolling resistance coefficient f_r")
    adhesion: float = _f("longitudinal friction (adhesion) coefficient mu_L")
    v_max_kmh: float = _f("maximum vehicle speed demand v_max", "km/h")
    v_max_first_kmh: float = _f("maximum speed in first gear v_max^1", "km/h")
    gears: int = _f("number of speed gears Z")
    eta_gearbox: float = _f("gearbox efficiency eta_GB (with the differential)")
    eta_hst: float = _f("HST efficiency eta_HST")
    motor_displacement_cc: float = _f("maximum motor displacement V_max^M", "cm3")
    delta_p_bar: float = _f("design pressure difference Delta p (relief setting)", "bar")
    eta_mh_motor: float = _f("motor mechanical-hydraulic efficiency eta_mh^M")
    eta_v_pump: float = _f("pump volumetric efficiency eta_v^P")
    motor_ratio_range: float = _f("motor ratio range R^M = V_max^M / V_min^M")
    second_gear_ratio: float = _f("second gear ratio i_2 (with the final drive)")


@dataclass(frozen=True)
class DesignResult:
    slope_rad: float = _f("(3.1) slope angle theta", "rad")
    tractive_force_n: float = _f("(3.2) tractive force needed F_W", "N")
    adhesion_limited: bool = _f("(3.2) F_W limited by adhesion (m_CoG g mu_L)")
    corner_power_w: float = _f("(3.3) corner power P_C = F_W v_max", "W")
    r_gm: float = _f("(3.4) ratio range of gearbox and HST together R_GM")
    r_hst: float = _f("(3.5) HST ratio range per gear R_HST")
    selection: str = _f("Table 3.1 pump and motor")
    motor_corner_power_w: float = _f("(3.7) motor corner power P_C^M", "W")
    motor_max_torque_nm: float = _f("(3.8) maximum motor torque T_max^M", "N m")
    wheel_max_torque_nm: float = _f("(3.9) maximum wheel torque T_max^W", "N m")
    first_gear_ratio: float = _f("(3.10) first gear ratio i_1 (with the final drive)")
    motor_max_speed_rpm: float = _f("(3.11) maximum motor speed n_max^M", "rpm")
    pump_displacement_constant_cc: float = _f(
        "(3.12) pump displacement V_max^P, constant pump", "cm3"
    )
    pump_displacement_variable_cc: float = _f(
        "(3.13) pump displacement V_max^P, variable pump", "cm3"
    )
    pump_displacement_two_speed_cc: float = _f(
        "(3.14) pump displacement V_max^P, variable pump + 2-speed gearbox", "cm3"
    )
    motor_min_displacement_cc: float = _f(
        "(3.15) minimum motor displacement V_min^M (see the module note)", "cm3"
    )


def describe(obj: DesignInput | DesignResult) -> list[str]:
    """One line per field: its name in words, value and unit (the key in brackets)."""
    lines = []
    for f in fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool):
            text = "yes" if v else "no"
        elif isinstance(v, float):
            text = f"{v:.0f}" if abs(v) >= 1000.0 else f"{v:.4g}"  # 75000 W, not 7.5e+04 W
        else:
            text = str(v)
        unit = f.metadata["unit"]
        lines.append(f"  {f.metadata['what']:<66s} {text}{' ' + unit if unit else ''}  [{f.name}]")
    return lines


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


def build_parser() -> argparse.ArgumentParser:
    from mwm_common.cli import ArgumentParser

    ap = ArgumentParser(prog="mwm-hst-design", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--params",
        action="append",
        default=[],
        metavar="FILE",
        help="plant parameter YAML over the built-in defaults (repeatable, applied in order)",
    )
    ap.add_argument("--grade-pct", type=float, default=30.0, help="grade ability demand [%%]")
    ap.add_argument("--vmax-kmh", type=float, default=40.0, help="maximum speed demand [km/h]")
    ap.add_argument(
        "--adhesion", type=float, default=0.6, help="longitudinal friction coefficient mu_L [-]"
    )
    ap.add_argument(
        "--payload-kg", type=float, default=0.0, help="payload added to the body mass [kg]"
    )
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    from mwm_common.errors import UserError, check_number

    a = build_parser().parse_args(argv)
    try:
        check_number("--grade-pct", a.grade_pct, 0.0, 200.0)
        check_number("--vmax-kmh", a.vmax_kmh, 1.0, 200.0)
        check_number("--adhesion", a.adhesion, 0.05, 1.5)
        check_number("--payload-kg", a.payload_kg, 0.0, 1e5)
        values = load_params(*a.params)
        d = input_from_params(values, a.grade_pct, a.vmax_kmh, a.adhesion, a.payload_kg)
        res = design(d)
    except (ParameterError, ValueError, UserError) as exc:
        print(f"mwm-hst-design: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps({"input": asdict(d), "result": asdict(res)}))
        return 0
    source = ", ".join(a.params) if a.params else "the built-in plant parameters (plant.yaml)"
    print(f"HST design calculator, thesis Section 3.5 (eqs. 3.1-3.15), machine data from {source}")
    print(
        f"inputs (demands: --grade-pct {a.grade_pct:g} --vmax-kmh {a.vmax_kmh:g} "
        f"--adhesion {a.adhesion:g} --payload-kg {a.payload_kg:g}; f_r, eta_HST and Z fixed):"
    )
    print("\n".join(describe(d)))
    print("results:")
    print("\n".join(describe(res)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    from mwm_common.cli import run_tool

    sys.exit(run_tool("mwm-hst-design", main))
