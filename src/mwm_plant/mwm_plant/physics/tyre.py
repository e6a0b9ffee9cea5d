"""Wheel / tyre per axle (thesis 4.7, eqs. 4.29-4.35) with a transient-slip tyre.

The thesis computed slip from eqs. 4.33/4.34, whose denominator vanishes at standstill: the
cause of its start-up slip and torque oscillations. Here the slip is a state. The tyre's
longitudinal deflection u obeys (relaxation-length model, Pacejka / Bernard & Clover):

    du/dt = (w r - v) - max(|v|, |w r|) * u / sigma,      slip s = u / sigma

so that in steady state s = (w r - v) / max(|v|, |w r|): eq. 4.34 when driving, eq. 4.33
when braking, bounded to [-1, 1], and at standstill the tyre is a stiff spring instead of a
singular division. A damper on the deflection rate (zero in steady state, so it leaves the
Burckhardt curve untouched) settles the spring at standstill: brakes hold the machine on a
slope without creeping. The update of u is implicit (stable at any speed).

Force: F_L = F_Z mu(s) + d du/dt with the Burckhardt curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s
(eq. 4.32, made odd in s), limited to |F_L| <= c1 F_Z.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import njit


@njit
def burckhardt(s: float, c1: float, c2: float, c3: float) -> float:
    a = min(abs(s), 1.0)
    m = c1 * (1.0 - np.exp(-c2 * a)) - c3 * a
    return m if s >= 0.0 else -m


@njit
def tyre_step(
    u: float,
    w: float,
    v: float,
    fz: float,
    c1: float,
    c2: float,
    c3: float,
    j_wheel: float,
    m_share: float,
    dt: float,
    p: np.ndarray,
    out: np.ndarray,
) -> None:
    """Advance the deflection; out = [u', slip, force]."""
    r = p[L.P_W_R]
    sigma = p[L.P_W_SIGMA]
    wr = w * r
    den = max(abs(v), abs(wr))
    un = (u + dt * (wr - v)) / (1.0 + dt * den / sigma)
    dudt = (un - u) / dt
    s = un / sigma
    fzp = max(fz, 0.0)
    # damping: fraction of critical of the tyre spring k = F_Z c1 c2 / sigma against the
    # body's share of the mass (the mode that rings when a braked wheel stops the machine);
    # stable with the explicit wheel update as long as dt d r^2 / J < 2 (about 0.4 here)
    k = fzp * c1 * c2 / sigma
    d = 2.0 * p[L.P_W_DAMP] * np.sqrt(k * m_share)
    f = fzp * burckhardt(s, c1, c2, c3) + d * dudt
    fmax = c1 * fzp
    if f > fmax:
        f = fmax
    elif f < -fmax:
        f = -fmax
    out[0] = un
    out[1] = min(max(s, -1.0), 1.0)
    out[2] = f
