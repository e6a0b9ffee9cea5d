"""`pack`: a validated parameter dict -> the SI parameter vector ``p`` of the kernel.

Slot ``layout.P_INDEX[key]`` of ``p`` holds every schema parameter in SI (its value times the
factor of its unit, ``params.unit_of``), in schema order; the slots after them hold the
coefficients derived here (leakage and friction coefficients from the rated efficiencies, the
indicated efficiency from the BSFC minimum, the park brake rates).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from . import layout as L
from .engine import friction_torque, full_load_torque, indicated_efficiency
from .params import SCHEMA, ParameterError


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
    si = {q.key: values[q.key] * q.scale for q in SCHEMA}
    p = np.zeros(L.NP)
    for key, value in si.items():
        p[L.P_INDEX[key]] = value
    # Loss coefficients from the rated efficiencies (README "HST loss model"):
    # volumetric loss at the rating point Q_L = (1 - eta_v) D w_r, split into cross-port
    # (internal) and case (external) leakage, both laminar (proportional to pressure).
    dp, dm = si["hst.pump_displacement_cc"], si["hst.motor_displacement_cc"]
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
    p[L.P_PB_RATE_ON] = p[L.P_PB_TMAX] / si["wheels.park_brake_engage_time_s"]
    p[L.P_PB_RATE_OFF] = p[L.P_PB_TMAX] / si["wheels.park_brake_release_time_s"]
    p[L.P_E_TQ_FACTOR] = 1.0  # the full-load curve as it is (faults.effective: engine.derate)
    p[L.P_E_ETA0] = indicated_efficiency_peak(p, si["engine.bsfc_min_g_kwh"])
    return p
