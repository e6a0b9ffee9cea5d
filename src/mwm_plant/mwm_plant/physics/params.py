"""Plant parameters: schema, defaults (thesis Table A.1), validation and packing to SI.

The parameter file is a ROS 2 parameter YAML (``plant_node: ros__parameters: ...``) so that the
plant node loads the very same file as the offline library. Keys are grouped like the thesis'
masked Simulink blocks (engine, hst, actuators, gearbox, differential, wheels, body, sim). Each
key carries its unit in its name (``_rpm``, ``_bar``, ``_cc``, ...); inside the library every
value is converted to SI once, here.

Errors: an unknown key, a missing key, a non-numeric value or a value out of its range raises
:class:`ParameterError` whose message names the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import layout as L
from .engine import friction_torque, full_load_torque, indicated_efficiency

RPM = 2.0 * math.pi / 60.0
BAR = 1.0e5
CC_REV = 1.0e-6 / (2.0 * math.pi)  # cm^3/rev -> m^3/rad
LPM_BAR = 1.0e-3 / 60.0 / 1.0e5  # (l/min)/bar -> m^3/(s Pa)

NODE_NAME = "plant_node"


class ParameterError(ValueError):
    """A plant parameter file or value is invalid; the message names the key."""


@dataclass(frozen=True)
class Spec:
    key: str  # "group.name"
    default: float
    lo: float
    hi: float
    scale: float  # multiply to get SI
    doc: str


def _s(key: str, default: float, lo: float, hi: float, scale: float, doc: str) -> Spec:
    return Spec(key, float(default), float(lo), float(hi), float(scale), doc)


# The schema. Sources: [A.1] thesis Table A.1, [T5.1]/[T5.2] thesis Tables 5.1/5.2,
# [cat] Sauer-Danfoss H1/S51 catalogue values quoted in the thesis, [est] our estimate
# (the thesis gives none; see README "Parameters").
SCHEMA: tuple[Spec, ...] = (
    _s("sim.step_s", 0.001, 1e-4, 0.005, 1.0, "fixed integration step [s] [est]"),
    # --- diesel engine (thesis 4.3, Table A.1, mask Fig. 4.7)
    _s("engine.max_power_kw", 75.0, 5.0, 1000.0, 1e3, "maximum power at rated speed [A.1]"),
    _s("engine.max_speed_rpm", 2400.0, 1000.0, 5000.0, RPM, "rated = maximum speed n_max [A.1]"),
    _s("engine.idle_speed_rpm", 850.0, 300.0, 1500.0, RPM, "idle speed n_idl [A.1]"),
    _s(
        "engine.min_speed_rpm",
        650.0,
        200.0,
        1200.0,
        RPM,
        "minimum speed; below it the engine stalls [A.1]",
    ),
    _s(
        "engine.peak_torque_speed_rpm", 1600.0, 800.0, 3000.0, RPM, "speed of the torque peak [est]"
    ),
    _s(
        "engine.torque_rise",
        0.155,
        0.0,
        0.6,
        1.0,
        "T_peak/T_rated - 1; <= 0.166 keeps the power peak at rated speed [est]",
    ),
    _s(
        "engine.overspeed_rpm",
        2800.0,
        1000.0,
        8000.0,
        RPM,
        "engine speed above which diagnostics report overspeed (rated + about 15 %) [est]",
    ),
    _s("engine.inertia_kgm2", 1.0, 0.05, 20.0, 1.0, "engine + pump rotating inertia J_CE [A.1]"),
    _s("engine.rack_time_constant_s", 0.1, 0.001, 2.0, 1.0, "fuel rack delay t_fr, eq. 4.7 [A.1]"),
    _s(
        "engine.brake_power_max_pct",
        60.0,
        0.0,
        100.0,
        0.01,
        "shuffle (braking) power at max speed, % of P_max [A.1]",
    ),
    _s(
        "engine.brake_power_min_pct",
        10.0,
        0.0,
        100.0,
        0.01,
        "shuffle power at min speed, % of P_max [A.1]",
    ),
    _s(
        "engine.friction_power_max_pct",
        19.0,
        0.0,
        100.0,
        0.01,
        "friction power while firing at max speed, % of P_max (FMEP 1.6 bar) [est]",
    ),
    _s(
        "engine.friction_power_min_pct",
        3.5,
        0.0,
        100.0,
        0.01,
        "friction power while firing at min speed, % of P_max (FMEP 1.1 bar) [est]",
    ),
    _s(
        "engine.bsfc_min_g_kwh",
        210.0,
        150.0,
        400.0,
        1e-3 / 3.6e6,
        "minimum specific fuel consumption [A.1]",
    ),
    _s(
        "engine.bsfc_best_speed_rpm",
        1500.0,
        600.0,
        4000.0,
        RPM,
        "speed of best indicated efficiency [est]",
    ),
    _s(
        "engine.bsfc_speed_falloff",
        0.5,
        0.0,
        3.0,
        1.0,
        "indicated efficiency fall-off: 1 - k((n-n_best)/n_max)^2 [est]",
    ),
    _s("engine.fuel_lhv_mj_kg", 42.7, 30.0, 50.0, 1e6, "diesel lower heating value (EN 590) [est]"),
    _s(
        "engine.fuel_density_kg_l",
        0.835,
        0.7,
        1.0,
        1e3,
        "diesel density (EN 590: 0.820-0.845) [est]",
    ),
    _s(
        "engine.governor_demand_low_rpm",
        850.0,
        300.0,
        5000.0,
        RPM,
        "allowed-speed-difference map point 1 (Fig. 4.4) [est]",
    ),
    _s("engine.governor_demand_mid_rpm", 1600.0, 300.0, 5000.0, RPM, "map point 2 [est]"),
    _s("engine.governor_demand_high_rpm", 2400.0, 300.0, 5000.0, RPM, "map point 3 [est]"),
    _s(
        "engine.governor_allowed_low_rpm",
        60.0,
        5.0,
        600.0,
        RPM,
        "allowed speed difference e_alw at point 1 [est]",
    ),
    _s("engine.governor_allowed_mid_rpm", 90.0, 5.0, 600.0, RPM, "e_alw at point 2 [est]"),
    _s("engine.governor_allowed_high_rpm", 120.0, 5.0, 600.0, RPM, "e_alw at point 3 [est]"),
    # --- hydrostatic transmission (thesis 4.4)
    _s("hst.pump_displacement_cc", 78.0, 5.0, 500.0, CC_REV, "H1 pump maximum displacement [cat]"),
    _s(
        "hst.motor_displacement_cc",
        110.0,
        5.0,
        500.0,
        CC_REV,
        "S51 motor maximum displacement [cat]",
    ),
    _s(
        "hst.motor_min_ratio",
        0.4,
        0.05,
        1.0,
        1.0,
        "motor minimum-displacement stop, fraction of max [est]",
    ),
    _s(
        "hst.pump_max_speed_rpm",
        3400.0,
        500.0,
        10000.0,
        RPM,
        "pump maximum speed, H1 078 class (data sheet 'maximum speed') [cat]",
    ),
    _s(
        "hst.motor_max_speed_rpm",
        5000.0,
        500.0,
        10000.0,
        RPM,
        "motor maximum speed at reduced displacement, S51 110 class [est]",
    ),
    _s(
        "hst.bulk_modulus_bar",
        12000.0,
        1000.0,
        20000.0,
        BAR,
        "effective bulk modulus of oil + hoses [est]",
    ),
    _s("hst.line_volume_l", 1.0, 0.05, 20.0, 1e-3, "oil volume of each loop line A, B [est]"),
    _s("hst.charge_pressure_bar", 25.0, 5.0, 50.0, BAR, "charge pressure [cat]"),
    _s("hst.charge_pump_cc", 17.0, 0.0, 100.0, CC_REV, "charge pump displacement [cat]"),
    _s("hst.charge_pump_efficiency", 0.8, 0.1, 1.0, 1.0, "charge pump total efficiency [est]"),
    _s(
        "hst.check_valve_conductance_lpm_bar",
        50.0,
        1.0,
        1000.0,
        LPM_BAR,
        "charge check valve conductance [est]",
    ),
    _s(
        "hst.relief_pressure_bar",
        420.0,
        100.0,
        500.0,
        BAR,
        "high-pressure relief setting, differential [cat]",
    ),
    _s(
        "hst.relief_conductance_lpm_bar",
        30.0,
        0.5,
        200.0,
        LPM_BAR,
        "relief conductance above cracking [est]",
    ),
    _s(
        "hst.rated_pressure_bar",
        300.0,
        50.0,
        500.0,
        BAR,
        "rating point pressure of the efficiencies below [est]",
    ),
    _s(
        "hst.rated_speed_rpm",
        2000.0,
        500.0,
        5000.0,
        RPM,
        "rating point speed of the efficiencies below [est]",
    ),
    _s(
        "hst.pump_volumetric_efficiency",
        0.97,
        0.7,
        1.0,
        1.0,
        "pump eta_v at the rating point (eq. 4.12) [est]",
    ),
    _s(
        "hst.pump_mh_efficiency",
        0.95,
        0.7,
        1.0,
        1.0,
        "pump eta_mh at the rating point (eq. 4.11) [est]",
    ),
    _s(
        "hst.motor_volumetric_efficiency",
        0.97,
        0.7,
        1.0,
        1.0,
        "motor eta_v at the rating point (eq. 4.16) [est]",
    ),
    _s(
        "hst.motor_mh_efficiency",
        0.95,
        0.7,
        1.0,
        1.0,
        "motor eta_mh, thesis range 0.93-0.98 (eq. 3.8) [cat]",
    ),
    _s(
        "hst.internal_leak_share",
        0.7,
        0.0,
        1.0,
        1.0,
        "share of the volumetric loss that is cross-port leakage [est]",
    ),
    _s(
        "hst.pressure_friction_share",
        0.6,
        0.0,
        1.0,
        1.0,
        "share of the torque loss proportional to pressure [est]",
    ),
    _s(
        "hst.viscous_friction_share",
        0.3,
        0.0,
        1.0,
        1.0,
        "share of the torque loss proportional to speed [est]",
    ),
    _s(
        "hst.friction_speed_scale_rad_s",
        0.5,
        0.01,
        20.0,
        1.0,
        "smoothing of the friction sign near zero speed [est]",
    ),
    # --- displacement actuators (thesis 5.4, 5.5)
    _s(
        "actuators.edc_threshold_current_ma",
        350.0,
        0.0,
        2000.0,
        1e-3,
        "EDC threshold current [T5.1]",
    ),
    _s(
        "actuators.edc_end_current_ma",
        820.0,
        0.0,
        2000.0,
        1e-3,
        "EDC end current (full displacement) [T5.1]",
    ),
    _s("actuators.edc_max_current_ma", 920.0, 0.0, 2000.0, 1e-3, "EDC maximum current [T5.1]"),
    _s(
        "actuators.edc_time_constant_s",
        0.15,
        0.001,
        5.0,
        1.0,
        "swashplate servo time constant [est]",
    ),
    _s(
        "actuators.edc_rate_limit_per_s",
        2.0,
        0.05,
        100.0,
        1.0,
        "swashplate rate limit, full strokes per second [est]",
    ),
    _s(
        "actuators.d8_start_current_ma",
        320.0,
        0.0,
        2000.0,
        1e-3,
        "D8 start current (maximum displacement) [T5.2]",
    ),
    _s(
        "actuators.d8_end_current_ma",
        594.0,
        0.0,
        2000.0,
        1e-3,
        "D8 end current (minimum displacement) [T5.2]",
    ),
    _s("actuators.d8_max_current_ma", 750.0, 0.0, 2000.0, 1e-3, "D8 maximum current [T5.2]"),
    _s("actuators.d8_time_constant_s", 0.2, 0.001, 5.0, 1.0, "bent-axis servo time constant [est]"),
    _s("actuators.d8_rate_limit_per_s", 1.5, 0.05, 100.0, 1.0, "bent-axis rate limit [est]"),
    _s(
        "actuators.pcor_start_pressure_bar",
        330.0,
        110.0,
        370.0,
        BAR,
        "PCOR start pressure, settable 110-370 bar [cat]",
    ),
    _s(
        "actuators.pcor_band_bar",
        15.0,
        1.0,
        100.0,
        BAR,
        "pressure rise over which PCOR drives the motor to max [est]",
    ),
    # --- gearbox (thesis 4.5) and central differential (4.6)
    _s("gearbox.ratio_1", 3.5, 0.5, 20.0, 1.0, "first gear ratio [A.1]"),
    _s("gearbox.ratio_2", 1.0, 0.2, 20.0, 1.0, "second gear ratio [A.1]"),
    _s("gearbox.efficiency", 0.9, 0.5, 1.0, 1.0, "gearbox efficiency, driving and braking [A.1]"),
    _s(
        "gearbox.neutral_time_s",
        0.2,
        0.0,
        5.0,
        1.0,
        "torque interruption before synchronising [est]",
    ),
    _s(
        "gearbox.synchroniser_torque_nm",
        400.0,
        1.0,
        5000.0,
        1.0,
        "synchroniser friction torque at the input [est]",
    ),
    _s("gearbox.input_inertia_kgm2", 0.05, 0.001, 5.0, 1.0, "motor + gearbox input inertia [est]"),
    _s(
        "differential.final_ratio",
        20.0,
        1.0,
        100.0,
        1.0,
        "central differential (final) ratio [A.1]",
    ),
    _s("differential.efficiency", 0.9, 0.5, 1.0, 1.0, "differential efficiency [A.1]"),
    _s(
        "differential.front_torque_share",
        0.5,
        0.05,
        0.95,
        1.0,
        "front share of the torque, open mode [A.1]",
    ),
    _s(
        "differential.lock_speed_tolerance_rad_s",
        0.5,
        0.001,
        50.0,
        1.0,
        "axle speed difference below which the lock engages [est]",
    ),
    # --- wheels / axles (thesis 4.7), one equivalent wheel per axle
    _s("wheels.radius_m", 0.5, 0.1, 2.0, 1.0, "wheel radius r_w [A.1]"),
    _s(
        "wheels.inertia_kgm2",
        100.0,
        1.0,
        2000.0,
        1.0,
        "wheel/axle moment of inertia, per axle [A.1]",
    ),
    _s(
        "wheels.relaxation_length_m",
        0.3,
        0.02,
        3.0,
        1.0,
        "longitudinal relaxation length of the tyre [est]",
    ),
    _s(
        "wheels.deflection_damping_ratio",
        0.7,
        0.0,
        3.0,
        1.0,
        "damping of the tyre deflection, fraction of critical [est]",
    ),
    _s(
        "wheels.max_brake_torque_nm",
        20000.0,
        100.0,
        200000.0,
        1.0,
        "largest accepted service brake torque per axle [est]",
    ),
    _s(
        "wheels.park_brake_torque_nm",
        20000.0,
        0.0,
        200000.0,
        1.0,
        "park brake (spring-applied, hydraulically released) holding torque per axle; holds"
        " the maximum mass on the maximum slope on one axle alone (README) [est]",
    ),
    _s(
        "wheels.park_brake_engage_time_s",
        0.5,
        0.01,
        10.0,
        1.0,
        "park brake: time from release pressure off to the full holding torque [est]",
    ),
    _s(
        "wheels.park_brake_release_time_s",
        0.3,
        0.01,
        10.0,
        1.0,
        "park brake: time from release pressure on to zero torque [est]",
    ),
    # --- vehicle body (thesis 4.8)
    _s("body.mass_kg", 7000.0, 500.0, 100000.0, 1.0, "vehicle mass m_CoG [A.1]"),
    _s("body.cog_to_front_axle_m", 1.5, 0.1, 10.0, 1.0, "l_F [A.1]"),
    _s("body.cog_to_rear_axle_m", 1.5, 0.1, 10.0, 1.0, "l_R [A.1]"),
    _s("body.cog_height_m", 0.7, 0.1, 5.0, 1.0, "h_CoG [A.1]"),
    _s("body.drag_coefficient", 0.9, 0.0, 3.0, 1.0, "C_X [A.1]"),
    _s("body.frontal_area_m2", 5.0, 0.0, 50.0, 1.0, "S_X [A.1]"),
    _s("body.air_density_kg_m3", 1.2, 0.5, 1.5, 1.0, "rho_A [est]"),
    _s("body.gravity_m_s2", 9.81, 9.7, 9.9, 1.0, "g [thesis]"),
    _s(
        "body.payload_ahead_of_front_axle_m",
        1.0,
        -10.0,
        10.0,
        1.0,
        "payload CoG ahead of the front axle (forks) [est]",
    ),
    _s("body.payload_height_m", 1.0, 0.0, 10.0, 1.0, "payload CoG height [est]"),
    _s(
        "body.max_payload_kg",
        2500.0,
        0.0,
        100000.0,
        1.0,
        "largest accepted payload: rated load of the thesis' GTH-5519 class (5,500 lb) [cat]",
    ),
    _s(
        "body.max_slope_rad",
        0.4,
        0.0,
        0.6,
        1.0,
        "largest accepted |slope| (42 %, a telehandler's gradeability class) [est]",
    ),
)

SPECS: dict[str, Spec] = {s.key: s for s in SCHEMA}
GROUPS: tuple[str, ...] = tuple(dict.fromkeys(s.key.split(".")[0] for s in SCHEMA))


def defaults() -> dict[str, float]:
    """Default parameter values (engineering units as in the YAML keys)."""
    return {s.key: s.default for s in SCHEMA}


def default_params_path() -> Path:
    """Path of the packaged default parameter file ``plant.yaml``."""
    return Path(str(resources.files("mwm_plant") / "config" / "plant.yaml"))


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _section(doc: Any, source: str) -> Mapping[str, Any]:
    if not isinstance(doc, Mapping):
        raise ParameterError(f"{source}: expected a mapping at the top level")
    if NODE_NAME in doc or "/**" in doc:
        node = doc.get(NODE_NAME, doc.get("/**"))
        if not isinstance(node, Mapping) or "ros__parameters" not in node:
            raise ParameterError(f"{source}: '{NODE_NAME}' needs a 'ros__parameters' mapping")
        sect = node["ros__parameters"]
    else:
        sect = doc.get("ros__parameters", doc)
    if not isinstance(sect, Mapping):
        raise ParameterError(f"{source}: 'ros__parameters' must be a mapping")
    return sect


def validate(
    values: Mapping[str, Any], *, require_all: bool = True, source: str = "parameters"
) -> dict[str, float]:
    """Check names, types and ranges; return a complete dict of floats.

    Keys of the ``node`` group (the ROS node's own settings) are passed over.
    """
    out = defaults()
    seen: set[str] = set()
    for key, raw in values.items():
        if key.split(".")[0] == "node":
            continue
        spec = SPECS.get(key)
        if spec is None:
            raise ParameterError(f"{source}: unknown parameter '{key}'")
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ParameterError(f"{source}: parameter '{key}' must be a number, got {raw!r}")
        val = float(raw)
        if not math.isfinite(val) or not (spec.lo <= val <= spec.hi):
            raise ParameterError(
                f"{source}: parameter '{key}' = {val} is out of range [{spec.lo}, {spec.hi}]"
            )
        out[key] = val
        seen.add(key)
    if require_all:
        missing = [s.key for s in SCHEMA if s.key not in seen]
        if missing:
            raise ParameterError(
                f"{source}: missing parameter '{missing[0]}'"
                + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else "")
            )
    _check_consistency(out, source)
    return out


def _check_consistency(v: Mapping[str, float], source: str) -> None:
    def bad(key: str, why: str) -> None:
        raise ParameterError(f"{source}: parameter '{key}' {why}")

    if not v["engine.min_speed_rpm"] < v["engine.idle_speed_rpm"] < v["engine.max_speed_rpm"]:
        bad(
            "engine.idle_speed_rpm",
            "must lie between engine.min_speed_rpm and engine.max_speed_rpm",
        )
    if (
        not v["engine.min_speed_rpm"]
        < v["engine.peak_torque_speed_rpm"]
        < v["engine.max_speed_rpm"]
    ):
        bad("engine.peak_torque_speed_rpm", "must lie between the minimum and maximum speed")
    g = [v[f"engine.governor_demand_{s}_rpm"] for s in ("low", "mid", "high")]
    if not g[0] < g[1] < g[2]:
        bad(
            "engine.governor_demand_mid_rpm", "governor map speeds must increase (low < mid < high)"
        )
    if (
        not v["actuators.edc_threshold_current_ma"]
        < v["actuators.edc_end_current_ma"]
        <= v["actuators.edc_max_current_ma"]
    ):
        bad("actuators.edc_end_current_ma", "needs threshold < end <= max current")
    if (
        not v["actuators.d8_start_current_ma"]
        < v["actuators.d8_end_current_ma"]
        <= v["actuators.d8_max_current_ma"]
    ):
        bad("actuators.d8_end_current_ma", "needs start < end <= max current")
    for end in ("min", "max"):
        if v[f"engine.friction_power_{end}_pct"] > v[f"engine.brake_power_{end}_pct"]:
            bad(
                f"engine.friction_power_{end}_pct",
                f"must not exceed engine.brake_power_{end}_pct (engine braking includes friction)",
            )
    if v["hst.pressure_friction_share"] + v["hst.viscous_friction_share"] > 1.0:
        bad("hst.viscous_friction_share", "pressure + viscous friction shares must not exceed 1")
    if v["actuators.pcor_start_pressure_bar"] >= v["hst.relief_pressure_bar"]:
        bad("actuators.pcor_start_pressure_bar", "must be below hst.relief_pressure_bar")


def load_file(path: str | Path, *, require_all: bool = True) -> dict[str, float]:
    """Read and validate a parameter YAML file (complete by default)."""
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except FileNotFoundError:
        raise ParameterError(f"parameter file not found: {p}") from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"{p}: not valid YAML: {exc}") from None
    return validate(_flatten(_section(doc, str(p))), require_all=require_all, source=str(p))


def load_params(*paths: str | Path, overrides: Mapping[str, Any] | None = None) -> dict[str, float]:
    """Defaults from the packaged ``plant.yaml``; each further file overrides some keys.

    ``load_params()`` gives the Table A.1 defaults. The first file, if given, may be partial;
    every key in any file is checked. ``overrides`` is a flat ``{"group.key": value}`` dict.
    """
    values = load_file(default_params_path(), require_all=True)
    for path in paths:
        values.update(load_file(path, require_all=False))
    if overrides:
        values.update(validate({**values, **overrides}, source="overrides"))
    return validate(values, source="parameters")


def to_yaml(values: Mapping[str, float]) -> str:
    """Render a complete parameter set in the ROS 2 parameter-file layout."""
    tree: dict[str, dict[str, float]] = {}
    for s in SCHEMA:
        g, k = s.key.split(".", 1)
        tree.setdefault(g, {})[k] = float(values[s.key])
    return yaml.safe_dump({NODE_NAME: {"ros__parameters": tree}}, sort_keys=False)


# ----------------------------------------------------------------------------- packing
def indicated_efficiency_peak(p: np.ndarray, bsfc_min: float) -> float:
    """Indicated efficiency at the best speed so that the map's minimum is bsfc_min.

    ``p`` is the packed parameter vector (its eta_0 entry is not used), ``bsfc_min`` in kg/J.
    Effective BSFC at full load is (T_full + T_fe) / (T_full * eta_i(n) * LHV); partial rack
    only raises it (the friction share grows), so the map minimum lies on the full-load line.
    The curves are the kernel's own (engine.py).
    """
    shape_p = p.copy()
    shape_p[L.P_E_ETA0] = 1.0  # indicated_efficiency() then gives the speed shape alone
    best = math.inf
    for w in np.linspace(p[L.P_E_WMIN], p[L.P_E_WMAX], 2001):
        tf = full_load_torque(float(w), p)
        if tf <= 0.0:
            continue
        shape = indicated_efficiency(float(w), shape_p)
        best = min(best, (tf + friction_torque(float(w), p)) / (tf * shape))
    eta0 = best / (bsfc_min * p[L.P_E_LHV])
    if not 0.05 < eta0 < 0.75:
        raise ParameterError(
            f"parameters: 'engine.bsfc_min_g_kwh' gives an indicated efficiency of {eta0:.3f},"
            " outside 0.05-0.75 (check the shuffle torque and fuel settings)"
        )
    return eta0


def pack(values: Mapping[str, float]) -> np.ndarray:
    """Convert a validated parameter dict to the SI parameter vector of the kernel."""
    v = values
    si = {s.key: v[s.key] * s.scale for s in SCHEMA}
    p = np.zeros(L.NP)
    p[L.P_DT] = si["sim.step_s"]
    p[L.P_E_PMAX] = si["engine.max_power_kw"]
    p[L.P_E_WMAX] = si["engine.max_speed_rpm"]
    p[L.P_E_WIDL] = si["engine.idle_speed_rpm"]
    p[L.P_E_WMIN] = si["engine.min_speed_rpm"]
    p[L.P_E_WPEAK] = si["engine.peak_torque_speed_rpm"]
    p[L.P_E_TRISE] = si["engine.torque_rise"]
    p[L.P_E_J] = si["engine.inertia_kgm2"]
    p[L.P_E_TFR] = si["engine.rack_time_constant_s"]
    p[L.P_E_BRMAX] = si["engine.brake_power_max_pct"]
    p[L.P_E_BRMIN] = si["engine.brake_power_min_pct"]
    p[L.P_E_FRMAX] = si["engine.friction_power_max_pct"]
    p[L.P_E_FRMIN] = si["engine.friction_power_min_pct"]
    p[L.P_E_WBEST] = si["engine.bsfc_best_speed_rpm"]
    p[L.P_E_ETAK] = si["engine.bsfc_speed_falloff"]
    p[L.P_E_LHV] = si["engine.fuel_lhv_mj_kg"]
    p[L.P_E_RHO] = si["engine.fuel_density_kg_l"]
    for i, s in enumerate(("low", "mid", "high")):
        p[L.P_E_GOV_W0 + i] = si[f"engine.governor_demand_{s}_rpm"]
        p[L.P_E_GOV_E0 + i] = si[f"engine.governor_allowed_{s}_rpm"]
    dp, dm = si["hst.pump_displacement_cc"], si["hst.motor_displacement_cc"]
    p[L.P_H_DP] = dp
    p[L.P_H_DM] = dm
    p[L.P_H_ZMMIN] = si["hst.motor_min_ratio"]
    p[L.P_H_BETA] = si["hst.bulk_modulus_bar"]
    p[L.P_H_VLINE] = si["hst.line_volume_l"]
    p[L.P_H_PCH] = si["hst.charge_pressure_bar"]
    p[L.P_H_DCH] = si["hst.charge_pump_cc"]
    p[L.P_H_ETACH] = si["hst.charge_pump_efficiency"]
    p[L.P_H_KCV] = si["hst.check_valve_conductance_lpm_bar"]
    p[L.P_H_PREL] = si["hst.relief_pressure_bar"]
    p[L.P_H_KREL] = si["hst.relief_conductance_lpm_bar"]
    # Loss coefficients from the rated efficiencies (README "HST loss model"):
    # volumetric loss at the rating point Q_L = (1 - eta_v) D w_r, split into cross-port
    # (internal) and case (external) leakage, both laminar (proportional to pressure).
    pr, wr = si["hst.rated_pressure_bar"], si["hst.rated_speed_rpm"]
    s_int = si["hst.internal_leak_share"]
    for d, etav, k_int, k_ext in (
        (dp, si["hst.pump_volumetric_efficiency"], L.P_H_KLP, L.P_H_KEP),
        (dm, si["hst.motor_volumetric_efficiency"], L.P_H_KLM, L.P_H_KEM),
    ):
        ql = (1.0 - etav) * d * wr
        p[k_int] = s_int * ql / pr
        p[k_ext] = (1.0 - s_int) * ql / pr
    # torque loss at the rating point: pump T_id (1/eta_mh - 1), motor T_id (1 - eta_mh),
    # split into a part proportional to pressure, one to speed and a constant part.
    fs, vs = si["hst.pressure_friction_share"], si["hst.viscous_friction_share"]
    for d, tl, kf, kv, k0 in (
        (dp, dp * pr * (1.0 / si["hst.pump_mh_efficiency"] - 1.0), L.P_H_CFP, L.P_H_CVP, L.P_H_T0P),
        (dm, dm * pr * (1.0 - si["hst.motor_mh_efficiency"]), L.P_H_CFM, L.P_H_CVM, L.P_H_T0M),
    ):
        p[kf] = fs * tl / (d * pr)
        p[kv] = vs * tl / wr
        p[k0] = (1.0 - fs - vs) * tl
    p[L.P_H_WEPS] = si["hst.friction_speed_scale_rad_s"]
    p[L.P_A_EDC_I0] = si["actuators.edc_threshold_current_ma"]
    p[L.P_A_EDC_I1] = si["actuators.edc_end_current_ma"]
    p[L.P_A_EDC_IMAX] = si["actuators.edc_max_current_ma"]
    p[L.P_A_EDC_TAU] = si["actuators.edc_time_constant_s"]
    p[L.P_A_EDC_RATE] = si["actuators.edc_rate_limit_per_s"]
    p[L.P_A_D8_I0] = si["actuators.d8_start_current_ma"]
    p[L.P_A_D8_I1] = si["actuators.d8_end_current_ma"]
    p[L.P_A_D8_IMAX] = si["actuators.d8_max_current_ma"]
    p[L.P_A_D8_TAU] = si["actuators.d8_time_constant_s"]
    p[L.P_A_D8_RATE] = si["actuators.d8_rate_limit_per_s"]
    p[L.P_A_PCOR] = si["actuators.pcor_start_pressure_bar"]
    p[L.P_A_PCOR_BAND] = si["actuators.pcor_band_bar"]
    p[L.P_G_I1] = si["gearbox.ratio_1"]
    p[L.P_G_I2] = si["gearbox.ratio_2"]
    p[L.P_G_ETA] = si["gearbox.efficiency"]
    p[L.P_G_TNEUT] = si["gearbox.neutral_time_s"]
    p[L.P_G_TSYNC] = si["gearbox.synchroniser_torque_nm"]
    p[L.P_G_JIN] = si["gearbox.input_inertia_kgm2"]
    p[L.P_D_IF] = si["differential.final_ratio"]
    p[L.P_D_ETA] = si["differential.efficiency"]
    p[L.P_D_SHARE] = si["differential.front_torque_share"]
    p[L.P_D_LOCKTOL] = si["differential.lock_speed_tolerance_rad_s"]
    p[L.P_W_R] = si["wheels.radius_m"]
    p[L.P_W_J] = si["wheels.inertia_kgm2"]
    p[L.P_W_SIGMA] = si["wheels.relaxation_length_m"]
    p[L.P_W_DAMP] = si["wheels.deflection_damping_ratio"]
    p[L.P_W_TBMAX] = si["wheels.max_brake_torque_nm"]
    p[L.P_PB_TMAX] = si["wheels.park_brake_torque_nm"]
    p[L.P_PB_RATE_ON] = p[L.P_PB_TMAX] / si["wheels.park_brake_engage_time_s"]
    p[L.P_PB_RATE_OFF] = p[L.P_PB_TMAX] / si["wheels.park_brake_release_time_s"]
    p[L.P_LIM_PAYLOAD] = si["body.max_payload_kg"]
    p[L.P_LIM_SLOPE] = si["body.max_slope_rad"]
    p[L.P_B_M] = si["body.mass_kg"]
    p[L.P_B_LF] = si["body.cog_to_front_axle_m"]
    p[L.P_B_LR] = si["body.cog_to_rear_axle_m"]
    p[L.P_B_H] = si["body.cog_height_m"]
    p[L.P_B_CX] = si["body.drag_coefficient"]
    p[L.P_B_S] = si["body.frontal_area_m2"]
    p[L.P_B_RHO] = si["body.air_density_kg_m3"]
    p[L.P_B_G] = si["body.gravity_m_s2"]
    p[L.P_B_PX] = si["body.payload_ahead_of_front_axle_m"]
    p[L.P_B_PH] = si["body.payload_height_m"]
    p[L.P_E_ETA0] = indicated_efficiency_peak(p, si["engine.bsfc_min_g_kwh"])
    return p
