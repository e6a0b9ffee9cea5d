"""Diesel engine with RQV-type proportional governor (thesis 4.3, eqs. 4.1-4.9).

* Full-load torque: a parabola through the rated point (P_max at n_max) with its peak
  ``torque_rise`` above the rated torque at ``peak_torque_speed``; above n_max it falls to
  zero within 8 % (governor breakaway).
* Friction / shuffle torque T_FE: linear in speed between brake_power_min_pct of P_max at the
  minimum speed and brake_power_max_pct at the maximum speed (Table A.1: 10 % ... 60 %).
* Combustion torque T_CO = fr (T_full + T_FE), so T_ID = T_CO - T_FE (eq. 4.2) gives the
  full-load curve at fr = 1 and the shuffle torque (engine braking) at fr = 0.
* Governor (eqs. 4.4-4.8): fr_PD = clip((n_DE - n) / e_alw(n_DE), 0, 1), e_alw from a
  three-point allowed-speed-difference map (Fig. 4.4); the rack follows with the first-order
  delay of eq. 4.7.
* Fuel: indicated efficiency eta_i(n) = eta_0 (1 - k ((n - n_best)/n_max)^2), fuel mass flow
  = T_CO w / (eta_i LHV). eta_0 is set (params.indicated_efficiency_peak) so that the effective
  map g_CE(n, T_ID) = fuel / (T_ID w) has its minimum exactly at bsfc_min (210 g/kWh).
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import njit


@njit
def full_load_torque(w: float, p: np.ndarray) -> float:
    wmax = p[L.P_E_WMAX]
    trat = p[L.P_E_PMAX] / wmax
    if w <= wmax:
        wpk = p[L.P_E_WPEAK]
        tpk = trat * (1.0 + p[L.P_E_TRISE])
        k = (1.0 - trat / tpk) / ((wmax - wpk) * (wmax - wpk))
        t = tpk * (1.0 - k * (w - wpk) * (w - wpk))
    else:
        t = trat * (1.0 - (w - wmax) / (0.08 * wmax))
    return max(t, 0.0)


@njit
def shuffle_torque(w: float, p: np.ndarray) -> float:
    wmax = p[L.P_E_WMAX]
    wmin = p[L.P_E_WMIN]
    t1 = p[L.P_E_BRMIN] * p[L.P_E_PMAX] / wmin
    t2 = p[L.P_E_BRMAX] * p[L.P_E_PMAX] / wmax
    return max(t1 + (t2 - t1) * (w - wmin) / (wmax - wmin), 0.0)


@njit
def allowed_speed_difference(w_de: float, p: np.ndarray) -> float:
    w0, w1, w2 = p[L.P_E_GOV_W0], p[L.P_E_GOV_W1], p[L.P_E_GOV_W2]
    e0, e1, e2 = p[L.P_E_GOV_E0], p[L.P_E_GOV_E1], p[L.P_E_GOV_E2]
    if w_de <= w0:
        return e0
    if w_de <= w1:
        return e0 + (e1 - e0) * (w_de - w0) / (w1 - w0)
    if w_de <= w2:
        return e1 + (e2 - e1) * (w_de - w1) / (w2 - w1)
    return e2


@njit
def governor_rack(w: float, w_de: float, p: np.ndarray) -> float:
    """Demanded rack fr_PD of the RQV proportional governor (eq. 4.8)."""
    e = w_de - w
    if e <= 0.0:
        return 0.0
    ealw = allowed_speed_difference(w_de, p)
    if e >= ealw:
        return 1.0
    return e / ealw


@njit
def indicated_efficiency(w: float, p: np.ndarray) -> float:
    d = (w - p[L.P_E_WBEST]) / p[L.P_E_WMAX]
    return max(p[L.P_E_ETA0] * (1.0 - p[L.P_E_ETAK] * d * d), 0.05)


@njit
def fuel_mass_rate(w: float, t_co: float, p: np.ndarray) -> float:
    """Fuel mass flow [kg/s] for combustion torque t_co at speed w."""
    if t_co <= 0.0 or w <= 0.0:
        return 0.0
    return t_co * w / (indicated_efficiency(w, p) * p[L.P_E_LHV])
