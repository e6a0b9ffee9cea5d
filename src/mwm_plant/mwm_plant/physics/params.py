"""Plant parameters: the one schema (defaults of thesis Table A.1), validation, files.

The parameter file is a ROS 2 parameter YAML (``plant_node: ros__parameters: ...``) so that the
plant node loads the very same file as the offline library. Keys are grouped like the thesis'
masked Simulink blocks (engine, hst, actuators, gearbox, differential, wheels, body, sim). Each
key carries its unit in its name (``_rpm``, ``_bar``, ``_cc``, ...): the unit and the factor to
SI of every parameter follow from that suffix (``UNITS``). Everything else is derived from
:data:`SCHEMA` (an ``mwm_common.schema.Schema``): the kernel's parameter slots
(``layout.P_*``, in schema order), the packed SI vector (``packing.pack``), the shipped
``config/plant.yaml`` and the README table (both generated, ``ros2_ws/gen_docs.py``), the
plant node's ROS declarations. Adding a parameter is one entry below (and, where the kernel
uses it, its ``layout`` name and the kernel code).

Errors: an unknown key, a missing key, a non-numeric value, a value out of its range or values
that contradict each other raise :class:`ParameterError` whose message names the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from mwm_common.schema import Param, ParameterError, Schema, find_section, flatten, parse_yaml

__all__ = ["ParameterError", "SCHEMA", "load_file", "load_params", "to_yaml", "validate"]

RAD_PER_S_PER_RPM = 2.0 * math.pi / 60.0
BAR = 1.0e5
CC_REV = 1.0e-6 / (2.0 * math.pi)  # cm^3/rev -> m^3/rad
LPM_BAR = 1.0e-3 / 60.0 / 1.0e5  # (l/min)/bar -> m^3/(s Pa)

NODE_NAME = "plant_node"

# key suffix -> (unit, factor to SI); the longest matching suffix applies, none = [1]
UNITS: dict[str, tuple[str, float]] = {
    "_s": ("s", 1.0),
    "_kw": ("kW", 1e3),
    "_rpm": ("rpm", RAD_PER_S_PER_RPM),
    "_kgm2": ("kg m^2", 1.0),
    "_pct": ("%", 0.01),
    "_g_kwh": ("g/kWh", 1e-3 / 3.6e6),
    "_mj_kg": ("MJ/kg", 1e6),
    "_kg_l": ("kg/l", 1e3),
    "_cc": ("cm^3/rev", CC_REV),
    "_bar": ("bar", BAR),
    "_l": ("l", 1e-3),
    "_lpm_bar": ("(l/min)/bar", LPM_BAR),
    "_rad_s": ("rad/s", 1.0),
    "_ma": ("mA", 1e-3),
    "_per_s": ("1/s", 1.0),
    "_nm": ("N m", 1.0),
    "_m": ("m", 1.0),
    "_kg": ("kg", 1.0),
    "_m2": ("m^2", 1.0),
    "_kg_m3": ("kg/m^3", 1.0),
    "_m_s2": ("m/s^2", 1.0),
    "_rad": ("rad", 1.0),
}


def unit_of(key: str) -> tuple[str, float]:
    """(unit, factor to SI) of a key from its suffix: 'engine.max_power_kw' -> ('kW', 1000.0)."""
    suffixes = [s for s in UNITS if key.endswith(s)]
    return UNITS[max(suffixes, key=len)] if suffixes else ("", 1.0)


# The schema, in the order of the parameter file, one row per parameter: its name within the
# group, default, allowed range, source and description (continued on indented lines). The unit
# is in the name (UNITS). Sources: [A.1] thesis Table A.1, [T5.1]/[T5.2] thesis Tables 5.1/5.2,
# [cat] Sauer-Danfoss H1/S51 catalogue values quoted in the thesis, [est] our estimate (the
# thesis gives none; see README "Parameters"). Groups: "[group] title", as the thesis' blocks.
_TABLE = """
# name                           value min    max    src      description
[sim] simulation
step_s                           0.001 0.0001 0.005  [est]    fixed integration step
[engine] diesel engine (thesis 4.3, Table A.1, mask Fig. 4.7)
max_power_kw                     75    5      1000   [A.1]    maximum power at rated speed
max_speed_rpm                    2400  1000   5000   [A.1]    rated = maximum speed n_max
idle_speed_rpm                   850   300    1500   [A.1]    idle speed n_idl
min_speed_rpm                    650   200    1200   [A.1]    minimum speed; below it the engine
                                                              stalls
peak_torque_speed_rpm            1600  800    3000   [est]    speed of the torque peak
torque_rise                      0.155 0      0.6    [est]    T_peak/T_rated - 1; <= 0.166 keeps the
                                                              power peak at rated speed
overspeed_rpm                    2800  1000   8000   [est]    engine speed above which diagnostics
                                                              report overspeed (rated + about 15 %)
inertia_kgm2                     1     0.05   20     [A.1]    engine + pump rotating inertia J_CE
rack_time_constant_s             0.1   0.001  2      [A.1]    fuel rack delay t_fr, eq. 4.7
brake_power_max_pct              60    0      100    [A.1]    shuffle (braking) power at max speed,
                                                              % of P_max
brake_power_min_pct              10    0      100    [A.1]    shuffle power at min speed, % of P_max
friction_power_max_pct           19    0      100    [est]    friction power while firing at max
                                                              speed, % of P_max (FMEP 1.6 bar)
friction_power_min_pct           3.5   0      100    [est]    friction power while firing at min
                                                              speed, % of P_max (FMEP 1.1 bar)
bsfc_min_g_kwh                   210   150    400    [A.1]    minimum specific fuel consumption
bsfc_best_speed_rpm              1500  600    4000   [est]    speed of best indicated efficiency
bsfc_speed_falloff               0.5   0      3      [est]    indicated efficiency fall-off: 1 -
                                                              k((n-n_best)/n_max)^2
fuel_lhv_mj_kg                   42.7  30     50     [est]    diesel lower heating value (EN 590)
fuel_density_kg_l                0.835 0.7    1      [est]    diesel density (EN 590: 0.820-0.845)
governor_demand_low_rpm          850   300    5000   [est]    allowed-speed-difference map point 1
                                                              (Fig. 4.4)
governor_demand_mid_rpm          1600  300    5000   [est]    map point 2
governor_demand_high_rpm         2400  300    5000   [est]    map point 3
governor_allowed_low_rpm         60    5      600    [est]    allowed speed difference e_alw at
                                                              point 1
governor_allowed_mid_rpm         90    5      600    [est]    e_alw at point 2
governor_allowed_high_rpm        120   5      600    [est]    e_alw at point 3
[hst] hydrostatic transmission (thesis 4.4)
pump_displacement_cc             78    5      500    [cat]    H1 pump maximum displacement
motor_displacement_cc            110   5      500    [cat]    S51 motor maximum displacement
motor_min_ratio                  0.4   0.05   1      [est]    motor minimum-displacement stop,
                                                              fraction of max
pump_max_speed_rpm               3400  500    10000  [est]    pump maximum speed, H1 078 class (data
                                                              sheet figure as recalled, not checked)
motor_max_speed_rpm              5000  500    10000  [est]    motor maximum speed at reduced
                                                              displacement, S51 110 class
bulk_modulus_bar                 12000 1000   20000  [est]    effective bulk modulus of oil + hoses
line_volume_l                    1     0.05   20     [est]    oil volume of each loop line A, B
charge_pressure_bar              25    5      50     [cat]    charge pressure
charge_pump_cc                   17    0      100    [cat]    charge pump displacement
charge_pump_efficiency           0.8   0.1    1      [est]    charge pump total efficiency
check_valve_conductance_lpm_bar  50    1      1000   [est]    charge check valve conductance
relief_pressure_bar              420   100    500    [cat]    high-pressure relief setting,
                                                              differential
relief_conductance_lpm_bar       30    0.5    200    [est]    relief conductance above cracking
rated_pressure_bar               300   50     500    [est]    rating point pressure of the
                                                              efficiencies below
rated_speed_rpm                  2000  500    5000   [est]    rating point speed of the efficiencies
                                                              below
pump_volumetric_efficiency       0.97  0.7    1      [est]    pump eta_v at the rating point (eq.
                                                              4.12)
pump_mh_efficiency               0.95  0.7    1      [est]    pump eta_mh at the rating point (eq.
                                                              4.11)
motor_volumetric_efficiency      0.97  0.7    1      [est]    motor eta_v at the rating point (eq.
                                                              4.16)
motor_mh_efficiency              0.95  0.7    1      [cat]    motor eta_mh, thesis range 0.93-0.98
                                                              (eq. 3.8)
internal_leak_share              0.7   0      1      [est]    share of the volumetric loss that is
                                                              cross-port leakage
pressure_friction_share          0.6   0      1      [est]    share of the torque loss proportional
                                                              to pressure
viscous_friction_share           0.3   0      1      [est]    share of the torque loss proportional
                                                              to speed
friction_speed_scale_rad_s       0.5   0.01   20     [est]    smoothing of the friction sign near
                                                              zero speed
[actuators] displacement actuators (thesis 5.4, 5.5)
edc_threshold_current_ma         350   0      2000   [T5.1]   EDC threshold current
edc_end_current_ma               820   0      2000   [T5.1]   EDC end current (full displacement)
edc_max_current_ma               920   0      2000   [T5.1]   EDC maximum current
edc_time_constant_s              0.15  0.001  5      [est]    swashplate servo time constant
edc_rate_limit_per_s             2     0.05   100    [est]    swashplate rate limit, full strokes
                                                              per second
d8_start_current_ma              320   0      2000   [T5.2]   D8 start current (maximum
                                                              displacement)
d8_end_current_ma                594   0      2000   [T5.2]   D8 end current (minimum displacement)
d8_max_current_ma                750   0      2000   [T5.2]   D8 maximum current
d8_time_constant_s               0.2   0.001  5      [est]    bent-axis servo time constant
d8_rate_limit_per_s              1.5   0.05   100    [est]    bent-axis rate limit
pcor_start_pressure_bar          330   110    370    [cat]    PCOR start pressure, settable 110-370
                                                              bar
pcor_band_bar                    15    1      100    [est]    pressure rise over which PCOR drives
                                                              the motor to max
[gearbox] gearbox (thesis 4.5)
ratio_1                          3.5   0.5    20     [A.1]    first gear ratio
ratio_2                          1     0.2    20     [A.1]    second gear ratio
efficiency                       0.9   0.5    1      [A.1]    gearbox efficiency, driving and
                                                              braking
neutral_time_s                   0.2   0      5      [est]    torque interruption before
                                                              synchronising
synchroniser_torque_nm           400   1      5000   [est]    synchroniser friction torque at the
                                                              input
input_inertia_kgm2               0.05  0.001  5      [est]    motor + gearbox input inertia
[differential] central differential (thesis 4.6)
final_ratio                      20    1      100    [A.1]    central differential (final) ratio
efficiency                       0.9   0.5    1      [A.1]    differential efficiency
front_torque_share               0.5   0.05   0.95   [A.1]    front share of the torque, open mode
lock_speed_tolerance_rad_s       0.5   0.001  50     [est]    axle speed difference below which the
                                                              lock engages
[wheels] wheels / axles (thesis 4.7), one equivalent wheel per axle
radius_m                         0.5   0.1    2      [A.1]    wheel radius r_w
inertia_kgm2                     100   1      2000   [A.1]    wheel/axle moment of inertia, per axle
relaxation_length_m              0.3   0.02   3      [est]    longitudinal relaxation length of the
                                                              tyre
deflection_damping_ratio         0.7   0      3      [est]    damping of the tyre deflection,
                                                              fraction of critical
max_brake_torque_nm              20000 100    200000 [est]    largest accepted service brake torque
                                                              per axle
park_brake_torque_nm             20000 0      200000 [est]    park brake (spring-applied,
                                                              hydraulically released) holding torque
                                                              per axle; holds the maximum mass on
                                                              the maximum slope on one axle alone
                                                              (README)
park_brake_engage_time_s         0.5   0.01   10     [est]    park brake: time from release pressure
                                                              off to the full holding torque
park_brake_release_time_s        0.3   0.01   10     [est]    park brake: time from release pressure
                                                              on to zero torque
[body] vehicle body (thesis 4.8)
mass_kg                          7000  500    100000 [A.1]    vehicle mass m_CoG
cog_to_front_axle_m              1.5   0.1    10     [A.1]    l_F
cog_to_rear_axle_m               1.5   0.1    10     [A.1]    l_R
cog_height_m                     0.7   0.1    5      [A.1]    h_CoG
drag_coefficient                 0.9   0      3      [A.1]    C_X
frontal_area_m2                  5     0      50     [A.1]    S_X
air_density_kg_m3                1.2   0.5    1.5    [est]    rho_A
gravity_m_s2                     9.81  9.7    9.9    [thesis] g
payload_ahead_of_front_axle_m    1     -10    10     [est]    payload CoG ahead of the front axle
                                                              (forks)
payload_height_m                 1     0      10     [est]    payload CoG height
max_payload_kg                   2500  0      100000 [est]    largest accepted payload: rated load
                                                              of the thesis' GTH-5519 (5,500 lb, its
                                                              name)
max_slope_rad                    0.4   0      0.6    [est]    largest accepted |slope| (42 %, a
                                                              telehandler's gradeability class)
"""

START_UP_ONLY = ("sim.step_s",)
"""Parameters that cannot change at run time (read-only on plant_node)."""


def _parse(table: str) -> tuple[list[Param], dict[str, str]]:
    rows: list[list[str]] = []
    titles: dict[str, str] = {}
    group = ""
    for line in table.splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        if line.startswith("["):
            group, _, titles[group] = line[1:].partition("] ")
        elif line[0].isspace():
            rows[-1][-1] += " " + line.strip()
        else:
            name, *fields = line.split(None, 5)
            rows.append([f"{group}.{name}", *fields])
    params = []
    for key, default, lo, hi, source, doc in rows:
        unit, scale = unit_of(key)
        params.append(
            Param(
                key,
                float(default),
                doc,
                unit,
                float(lo),
                float(hi),
                read_only=key in START_UP_ONLY,
                source=source,
                scale=scale,
            )
        )
    return params, titles


_PARAMS, GROUP_TITLES = _parse(_TABLE)
SCHEMA = Schema(
    NODE_NAME,
    _PARAMS,
    title="physics parameters of the emulated telehandler (thesis Table A.1 defaults)",
)


def defaults() -> dict[str, float]:
    """Default parameter values (engineering units as in the YAML keys)."""
    return SCHEMA.defaults()


def default_params_path() -> Path:
    """Path of the packaged default parameter file ``plant.yaml`` (generated from SCHEMA)."""
    return Path(str(resources.files("mwm_plant") / "config" / "plant.yaml"))


def validate(
    values: Mapping[str, Any], *, require_all: bool = True, source: str = "parameters"
) -> dict[str, float]:
    """Check names, types, ranges and consistency; return a complete dict of floats (the
    defaults where ``values`` has no key). Keys of a ``node`` group are passed over."""
    own = {k: v for k, v in values.items() if k.split(".")[0] != "node"}
    out = SCHEMA.validate(own, source=source, require_all=require_all)
    _check_consistency(out, source)
    return out


def _check_consistency(v: Mapping[str, float], source: str) -> None:
    def bad(key: str, why: str) -> None:
        raise ParameterError(f"{source}: parameter '{key}' {why}")

    def increasing(*keys: str) -> bool:
        return all(v[a] < v[b] for a, b in zip(keys, keys[1:], strict=False))

    if not increasing("engine.min_speed_rpm", "engine.idle_speed_rpm", "engine.max_speed_rpm"):
        bad(
            "engine.idle_speed_rpm",
            "must lie between engine.min_speed_rpm and engine.max_speed_rpm",
        )
    if not increasing(
        "engine.min_speed_rpm", "engine.peak_torque_speed_rpm", "engine.max_speed_rpm"
    ):
        bad("engine.peak_torque_speed_rpm", "must lie between the minimum and maximum speed")
    if not increasing(*(f"engine.governor_demand_{s}_rpm" for s in ("low", "mid", "high"))):
        bad(
            "engine.governor_demand_mid_rpm", "governor map speeds must increase (low < mid < high)"
        )
    for unit, first in (("edc", "threshold"), ("d8", "start")):
        a = f"actuators.{unit}_"
        if not v[f"{a}{first}_current_ma"] < v[f"{a}end_current_ma"] <= v[f"{a}max_current_ma"]:
            bad(f"{a}end_current_ma", f"needs {first} < end <= max current")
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
    """Read and validate a parameter YAML file (complete by default); the ``plant_node``
    section is found as ROS 2 finds it (``mwm_common.schema.find_section``)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParameterError(f"parameter file not found: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{p}: cannot read the parameter file ({exc})") from None
    section = find_section(parse_yaml(text, str(p)), NODE_NAME, str(p))
    return validate(flatten(section), require_all=require_all, source=str(p))


def load_params(*paths: str | Path, overrides: Mapping[str, Any] | None = None) -> dict[str, float]:
    """The defaults (those of the packaged ``plant.yaml``); each file overrides some keys.

    ``load_params()`` gives the Table A.1 defaults. Every key in any file is checked, each file
    over the defaults. ``overrides`` is a flat ``{"group.key": value}`` dict.
    """
    values = defaults()
    for path in paths:
        values.update(load_file(path, require_all=False))
    if overrides:
        values.update(validate({**values, **overrides}, source="overrides"))
    return validate(values, source="parameters")


def to_yaml(values: Mapping[str, float] | None = None) -> str:
    """A complete parameter set (default: the defaults) in the ROS 2 parameter-file layout,
    every key with its unit, range and source as a comment: ``config/plant.yaml`` is this."""
    header = (
        "Plant parameters of the emulated telehandler (thesis Table A.1 defaults).",
        "Loaded by plant_node (ROS 2 parameter file layout) and by the offline library alike.",
        "Units are in the key names; sources: [A.1] thesis Table A.1, [T5.1]/[T5.2] thesis",
        "Tables 5.1/5.2, [cat] Sauer-Danfoss catalogue values quoted in the thesis, [est] our",
        "estimate (see the README). Generated from mwm_plant.physics.params.SCHEMA: do not edit,",
        "run python ros2_ws/gen_docs.py --write.",
    )
    vals = None if values is None else {k: float(values[k]) for k in SCHEMA.keys()}
    return SCHEMA.to_yaml(vals, header=header, group_titles=GROUP_TITLES)
