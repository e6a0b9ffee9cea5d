"""Gearbox (thesis 4.5), central differential (4.6) and the axle dynamics with friction.

* Gearbox: ratios i_1, i_2, efficiency eta_GB applied by the direction of power flow
  (eq. 4.18 driving, 4.19 braking). A shift is a real torque interruption: the motor side
  is disconnected (neutral phase), then a synchroniser with bounded friction torque pulls the
  motor speed to the new ratio; the gear engages when the speeds match. Synchroniser slip
  work is a gearbox loss.
* Central differential: final ratio i_f, efficiency eta_D, open with a fixed torque split
  (eqs. 4.21-4.28: input speed s w_F + (1-s) w_R) or locked (w_F = w_R, eq. 4.25). The lock is
  a dog clutch: it engages only when the axle speeds agree within a tolerance.
* Axles: J_w dw/dt = T_T - T_B - F_L r - F_Z f_r r (eq. 4.29; the rolling-resistance term is a
  torque F_Z f_r r_w). Brakes and rolling resistance are Coulomb friction solved implicitly
  (projected Gauss-Seidel on the friction impulses), so a braked wheel stops exactly and
  holds; nothing creeps.
"""

from __future__ import annotations

from ._jit import njit


@njit
def coulomb_1(w: float, m: float, tau: float, bound: float, dt: float) -> tuple[float, float]:
    """One DOF: m (w' - w) = dt tau - lam, |lam| <= dt bound. Returns (w', lam)."""
    wf = w + dt * tau / m
    lam = wf * m
    lim = dt * bound
    if lam > lim:
        lam = lim
    elif lam < -lim:
        lam = -lim
    return wf - lam / m, lam


@njit
def coulomb_2(
    w1: float,
    w2: float,
    m11: float,
    m12: float,
    m22: float,
    t1: float,
    t2: float,
    b1: float,
    b2: float,
    dt: float,
) -> tuple[float, float, float, float]:
    """Two coupled DOFs with mass matrix [[m11, m12], [m12, m22]] and friction bounds b1, b2.

    Returns (w1', w2', lam1, lam2) with M (w' - w) = dt t - lam, |lam_i| <= dt b_i and
    lam_i opposing w_i' (stick when w_i' = 0).
    """
    det = m11 * m22 - m12 * m12
    i11 = m22 / det
    i12 = -m12 / det
    i22 = m11 / det
    wf1 = w1 + dt * (i11 * t1 + i12 * t2)
    wf2 = w2 + dt * (i12 * t1 + i22 * t2)
    l1 = 0.0
    l2 = 0.0
    lim1 = dt * b1
    lim2 = dt * b2
    for _ in range(30):
        n1 = wf1 - (i11 * l1 + i12 * l2)
        l1n = l1 + n1 / i11
        l1n = min(max(l1n, -lim1), lim1)
        n2 = wf2 - (i12 * l1n + i22 * l2)
        l2n = l2 + n2 / i22
        l2n = min(max(l2n, -lim2), lim2)
        if abs(l1n - l1) <= 1e-12 * (1.0 + lim1) and abs(l2n - l2) <= 1e-12 * (1.0 + lim2):
            l1, l2 = l1n, l2n
            break
        l1, l2 = l1n, l2n
    w1n = wf1 - (i11 * l1 + i12 * l2)
    w2n = wf2 - (i12 * l1 + i22 * l2)
    if l1 != 0.0 and abs(l1) < lim1 and abs(w1n) < 1e-9:
        w1n = 0.0
    if l2 != 0.0 and abs(l2) < lim2 and abs(w2n) < 1e-9:
        w2n = 0.0
    return w1n, w2n, l1, l2


@njit
def transmitted_torque(t_motor: float, w_motor: float, k: float, eta: float) -> float:
    """Torque delivered to the axles for motor torque t_motor through ratio k.

    Driving (power from the motor, t w >= 0): k eta T (eq. 4.18); braking: k T / eta (4.19).
    """
    if t_motor * w_motor >= 0.0:
        return k * eta * t_motor
    return k * t_motor / eta
