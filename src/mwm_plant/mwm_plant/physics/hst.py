"""Hydrostatic transmission from physics (thesis 4.4, eqs. 4.10-4.17) and its actuators.

Closed loop: H1 swashplate pump and S51 bent-axis motor joined by lines A and B.

* Line pressures are states: (V/beta) dp/dt = sum of flows into the line (compressibility).
* Pump ideal flow D_p zeta_p w_e (into A for zeta_p > 0), motor ideal flow D_m zeta_m w_m
  (out of A for w_m > 0). Signs come from the speeds and displacements alone, so forward /
  reverse and driving / braking (the motor pumping, the pump motoring the engine) follow from
  the physics: no mode switch anywhere.
* Laminar leakage: cross-port (A <-> B) and external to the case (each line to tank).
* Charge pump keeps the low side up through check valves (charge -> A, charge -> B).
* Cross-port high-pressure relief valves A -> B and B -> A (differential setting).
* Torque losses of each unit: T_loss = c_f D_max |dp| + c_v |w| + T_0, opposing the rotation
  (sign smoothed over friction_speed_scale). Coefficients are derived from the rated
  volumetric / mechanical-hydraulic efficiencies (packing.pack), so at the rating point the
  units give exactly the quoted efficiencies; away from it the losses follow the structure of
  the Wilson / Ivantysyn loss models.

The pressure update is linearly implicit (backward Euler with the piecewise-linear valves
solved by active-set iteration): stable for any valve conductance at the 1 ms step.

Actuators: EDC (two solenoids, threshold 350 mA = neutral, end 820 mA = full, Table 5.1) and
D8 (start 320 mA = maximum displacement, end 594 mA = minimum, Table 5.2), each a first-order
servo with a rate limit. With no current, or with no charge pressure (engine stopped), the
pump springs back to neutral; the motor with no current goes to maximum displacement. The
pressure compensator override (PCOR) raises the motor displacement when the high loop pressure
exceeds its start setting.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import njit


@njit
def edc_target(i_a: float, i_b: float, p: np.ndarray) -> float:
    i0, i1 = p[L.P_A_EDC_I0], p[L.P_A_EDC_I1]
    za = min(max((i_a - i0) / (i1 - i0), 0.0), 1.0)
    zb = min(max((i_b - i0) / (i1 - i0), 0.0), 1.0)
    return za - zb


@njit
def d8_target(i_m: float, p: np.ndarray) -> float:
    i0, i1 = p[L.P_A_D8_I0], p[L.P_A_D8_I1]
    f = min(max((i_m - i0) / (i1 - i0), 0.0), 1.0)
    return 1.0 - f * (1.0 - p[L.P_H_ZMMIN])


@njit
def servo(z: float, target: float, tau: float, rate: float, dt: float) -> float:
    dz = (target - z) * (1.0 - np.exp(-dt / tau))
    lim = rate * dt
    if dz > lim:
        dz = lim
    elif dz < -lim:
        dz = -lim
    return z + dz


@njit
def pcor_ratio(z_cmd: float, p_high: float, p: np.ndarray) -> float:
    over = (p_high - p[L.P_A_PCOR]) / p[L.P_A_PCOR_BAND]
    if over <= 0.0:
        return z_cmd
    if over >= 1.0:
        return 1.0
    return z_cmd + over * (1.0 - z_cmd)


@njit
def friction_sign(w: float, p: np.ndarray) -> float:
    return np.tanh(w / p[L.P_H_WEPS])


@njit
def unit_loss_torque(
    w: float, dp: float, cf: float, cv: float, t0: float, dmax: float, p: np.ndarray
) -> float:
    """Signed loss torque opposing rotation w (positive for w > 0)."""
    return friction_sign(w, p) * (cf * dmax * abs(dp) + t0) + cv * w


@njit
def solve_pressures(
    pa: float, pb: float, s_a: float, pc: float, dt: float, p: np.ndarray, out: np.ndarray
) -> None:
    """Backward-Euler step of the two line pressures.

    s_a: ideal volume flow into A from the displacements [m^3/s] (B receives -s_a).
    pc: charge pressure available at the check valves [Pa] (0 with the engine stopped).
    out: [pa', pb', q_relief_ab, q_relief_ba, q_check_a, q_check_b]
    """
    c = p[L.P_H_VLINE] / (p[L.P_H_BETA] * dt)
    gi = p[L.P_H_KLP] + p[L.P_H_KLM]
    ge = p[L.P_H_KEP] + p[L.P_H_KEM]
    kr, pr = p[L.P_H_KREL], p[L.P_H_PREL]
    kc = p[L.P_H_KCV]
    # initial active set from the present pressures
    r_ab = 1.0 if pa - pb > pr else 0.0
    r_ba = 1.0 if pb - pa > pr else 0.0
    c_a = 1.0 if pa < pc else 0.0
    c_b = 1.0 if pb < pc else 0.0
    na = pa
    nb = pb
    for _ in range(8):
        # c (na - pa) = s_a - ge na - (gi + kr r_ab + kr r_ba)(na - nb) + kr pr (r_ab - r_ba)
        #               + kc c_a (pc - na)
        g = gi + kr * (r_ab + r_ba)
        a11 = c + ge + g + kc * c_a
        a12 = -g
        b1 = c * pa + s_a + kr * pr * (r_ab - r_ba) + kc * c_a * pc
        a22 = c + ge + g + kc * c_b
        a21 = -g
        b2 = c * pb - s_a + kr * pr * (r_ba - r_ab) + kc * c_b * pc
        det = a11 * a22 - a12 * a21
        na = (b1 * a22 - a12 * b2) / det
        nb = (a11 * b2 - a21 * b1) / det
        n_rab = 1.0 if na - nb > pr else 0.0
        n_rba = 1.0 if nb - na > pr else 0.0
        n_ca = 1.0 if na < pc else 0.0
        n_cb = 1.0 if nb < pc else 0.0
        if n_rab == r_ab and n_rba == r_ba and n_ca == c_a and n_cb == c_b:
            break
        r_ab, r_ba, c_a, c_b = n_rab, n_rba, n_ca, n_cb
    if na < 0.0:
        na = 0.0
    if nb < 0.0:
        nb = 0.0
    out[0] = na
    out[1] = nb
    out[2] = kr * max(na - nb - pr, 0.0)
    out[3] = kr * max(nb - na - pr, 0.0)
    out[4] = kc * max(pc - na, 0.0)
    out[5] = kc * max(pc - nb, 0.0)
