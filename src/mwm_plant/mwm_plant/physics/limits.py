"""The machine's physical limits, in one place: actuator ranges, environment envelope, ratings.

* :func:`clamp_command` saturates each actuator command field to its physical range, as a real
  actuator does (a valve cannot pass more than its maximum current, a brake cannot give more than
  its maximum torque, the governor's set point lies between idle and rated speed), keeps the rest
  of the command and names the fields it saturated. Only a field that is not a finite number
  rejects the command (``ValueError`` naming it): the caller then keeps its last command.
* :func:`check_environment` refuses an environment the machine cannot meaningfully be in: a
  payload above ``body.max_payload_kg``, a slope steeper than ``body.max_slope_rad``, or a slope
  on which the machine cannot stand on that surface with that payload (below).
* :func:`overspeed` names the shafts above their rated maximum speed.

Standing condition. Parked with the pump at neutral, the machine is held by its drive through
the open central differential, which gives both axles the same torque; the lighter axle's tyre
then limits the hold. The machine can stand on a slope when

    m g |sin(theta)| / 2 <= mu_peak * min(F_ZF, F_ZR)      (normal forces at rest, eq. 4.38)

Beyond it the lighter axle's wheel is spun backwards by the differential and the machine runs
away downhill through its counter-rotating axles (issue 11: 450 km/h at 0.6 rad / 35 t, where
the payload had also put the centre of gravity ahead of the front axle and lifted the rear).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import layout as L
from .body import normal_forces
from .surfaces import terrain

# fields of ActuatorCommand / Plant.set_command with a continuous physical range
RANGED_FIELDS: tuple[str, ...] = (
    "pump_current_a",
    "pump_current_b",
    "motor_current",
    "engine_speed_request",
    "brake_torque_front",
    "brake_torque_rear",
)
GEARS = (0, 1, 2)  # 0 = keep the engaged gear


def command_ranges(p: np.ndarray) -> dict[str, tuple[float, float]]:
    """Physical range of each ranged command field (SI) from the packed parameters."""
    return {
        "pump_current_a": (0.0, float(p[L.P_A_EDC_IMAX])),
        "pump_current_b": (0.0, float(p[L.P_A_EDC_IMAX])),
        "motor_current": (0.0, float(p[L.P_A_D8_IMAX])),
        "engine_speed_request": (float(p[L.P_E_WIDL]), float(p[L.P_E_WMAX])),
        "brake_torque_front": (0.0, float(p[L.P_W_TBMAX])),
        "brake_torque_rear": (0.0, float(p[L.P_W_TBMAX])),
    }


def finite(name: str, value: Any) -> float:
    """``value`` as a finite float, else ValueError naming ``name``."""
    if isinstance(value, bool):
        return float(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def clamp_command(
    fields: Mapping[str, Any], p: np.ndarray
) -> tuple[dict[str, Any], tuple[str, ...]]:
    """Saturate a command (``Plant.set_command`` keywords) to the physical ranges.

    Returns the command to apply and the names of the fields that were saturated. A gear
    request other than 0, 1, 2 becomes 0 (keep the engaged gear) and counts as saturated.
    Raises ValueError naming the first field that is NaN, infinite or not a number; nothing is
    applied then.
    """
    ranges = command_ranges(p)
    out: dict[str, Any] = {}
    clamped: list[str] = []
    for name, raw in fields.items():
        if raw is None:
            continue
        if name in ranges:
            v = finite(name, raw)
            lo, hi = ranges[name]
            c = min(max(v, lo), hi)
            if c != v:
                clamped.append(name)
            out[name] = c
        elif name == "gear_request":
            g = finite(name, raw)
            if g not in GEARS:
                clamped.append(name)
                g = 0.0
            out[name] = int(g)
        else:
            out[name] = raw
    return out, tuple(clamped)


def _standing_ratio(slope: float, payload: float, p: np.ndarray) -> float:
    """Friction coefficient the lighter axle needs to hold the machine at rest (see module)."""
    fzf, fzr = normal_forces(payload, slope, 0.0, 0.0, p)
    need = 0.5 * (p[L.P_B_M] + payload) * p[L.P_B_G] * abs(math.sin(slope))
    fz = min(fzf, fzr)
    if need == 0.0:
        return 0.0
    return math.inf if fz <= 0.0 else need / fz


def max_standing_slope(surface: str, payload: float, p: np.ndarray, sign: float) -> float:
    """Steepest slope (rad, >= 0) facing ``sign`` (+1 uphill, -1 downhill) on which the machine
    with ``payload`` can stand on ``surface``, capped at ``max_slope`` (bisection)."""
    mu = terrain(surface).burckhardt.peak()[1]
    cap = float(p[L.P_LIM_SLOPE])
    if _standing_ratio(sign * cap, payload, p) <= mu:
        return cap
    lo, hi = 0.0, cap
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _standing_ratio(sign * mid, payload, p) <= mu:
            lo = mid
        else:
            hi = mid
    return lo


def check_environment(slope: float, surface: str, payload: float, p: np.ndarray) -> None:
    """ValueError naming the field and the limit when the environment is outside the envelope."""
    max_pay = float(p[L.P_LIM_PAYLOAD])
    if payload > max_pay:
        raise ValueError(
            f"payload_mass = {payload:g} kg is above the machine's maximum payload"
            f" {max_pay:g} kg (body.max_payload_kg)"
        )
    cap = float(p[L.P_LIM_SLOPE])
    if abs(slope) > cap:
        raise ValueError(
            f"slope = {slope:g} rad is out of range [{-cap:g}, {cap:g}] (body.max_slope_rad)"
        )
    mu = terrain(surface).burckhardt.peak()[1]
    if _standing_ratio(slope, payload, p) > mu:
        sign = 1.0 if slope >= 0.0 else -1.0
        lim = max_standing_slope(surface, payload, p, sign)
        raise ValueError(
            f"slope = {slope:g} rad: the machine with {payload:g} kg payload cannot stand on"
            f" {surface} (peak friction {mu:.2f}); the steepest slope there is"
            f" {sign * lim:.3f} rad"
        )


def overspeed(state: Mapping[str, Any], params: Mapping[str, float]) -> list[str]:
    """Names of the shafts running above their rated maximum speed (engine, pump, motor)."""
    rpm = 30.0 / math.pi
    out = []
    we = abs(float(state["engine_speed"])) * rpm
    wm = abs(float(state["motor_speed"])) * rpm
    if we > params["engine.overspeed_rpm"]:
        out.append(f"engine {we:.0f} rpm > {params['engine.overspeed_rpm']:g}")
    if we > params["hst.pump_max_speed_rpm"]:  # the pump runs on the crankshaft
        out.append(f"pump {we:.0f} rpm > {params['hst.pump_max_speed_rpm']:g}")
    if wm > params["hst.motor_max_speed_rpm"]:
        out.append(f"motor {wm:.0f} rpm > {params['hst.motor_max_speed_rpm']:g}")
    return out
