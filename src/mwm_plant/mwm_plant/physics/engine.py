"""Diesel engine with RQV-type proportional governor (thesis 4.3, eqs. 4.1-4.9).

* Full-load torque: a parabola through the rated point (P_max at n_max) with its peak
  ``torque_rise`` above the rated torque at ``peak_torque_speed``; above n_max it falls to
  zero within 8 % (governor breakaway).
* Friction torque T_FE while firing: linear in speed between friction_power_min_pct of P_max at
  the minimum speed and friction_power_max_pct at the maximum speed (3.5 % ... 19 %: an FMEP of
  1.1 ... 1.6 bar for a 4.4 l engine).
* Shuffle (braking) torque T_SH: linear in speed between brake_power_min_pct and
  brake_power_max_pct of P_max (Table A.1: 10 % ... 60 %), the most the engine absorbs when
  motored with its engine brake. The engine brake is "controlled by the control unit" (thesis
  4.3): it acts only above the demanded speed, proportionally to the overspeed over the same
  allowed speed difference as the governor, from T_FE up to T_SH (eq. 4.9).
  The thesis used the Table A.1 values as the friction while firing too; that burns 2-3 times
  the fuel of a real engine at idle and part load. Setting friction_power_* = brake_power_*
  gives the thesis' assumption back.
* Combustion torque T_CO = fr (T_full + T_FE), so T_ID = T_CO - T_FE - T_EB (eq. 4.2) gives the
  full-load curve at fr = 1 and the shuffle torque at fr = 0 with full overspeed.
* Governor (eqs. 4.4-4.8): fr_PD = clip((n_DE - n) / e_alw(n_DE), 0, 1), e_alw from a
  three-point allowed-speed-difference map (Fig. 4.4); the rack follows with the first-order
  delay of eq. 4.7.
* Fuel: indicated efficiency eta_i(n) = eta_0 (1 - k ((n - n_best)/n_max)^2), fuel mass flow
  = T_CO w / (eta_i LHV). eta_0 is set (packing.indicated_efficiency_peak) so that the effective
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
def _power_share_torque(w: float, share_min: float, share_max: float, p: np.ndarray) -> float:
    """Torque whose power is share_min resp. share_max of the rated power at the idle resp.
    rated speed, the torque linear in between (and beyond), never negative."""
    wmax = p[L.P_E_WMAX]
    wmin = p[L.P_E_WMIN]
    t1 = share_min * p[L.P_E_PMAX] / wmin
    t2 = share_max * p[L.P_E_PMAX] / wmax
    return max(t1 + (t2 - t1) * (w - wmin) / (wmax - wmin), 0.0)


@njit
def friction_torque(w: float, p: np.ndarray) -> float:
    return _power_share_torque(w, p[L.P_E_FRMIN], p[L.P_E_FRMAX], p)


@njit
def engine_brake_torque(w: float, w_de: float, p: np.ndarray) -> float:
    """Engine-brake torque on top of friction: 0 at the demanded speed, T_SH - T_FE at an
    overspeed of the allowed speed difference and above."""
    over = w - w_de
    if over <= 0.0:
        return 0.0
    extra = shuffle_torque(w, p) - friction_torque(w, p)
    if extra <= 0.0:
        return 0.0
    return extra * min(over / allowed_speed_difference(w_de, p), 1.0)


@njit
def shuffle_torque(w: float, p: np.ndarray) -> float:
    return _power_share_torque(w, p[L.P_E_BRMIN], p[L.P_E_BRMAX], p)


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
