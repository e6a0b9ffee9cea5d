"""Vehicle body, 2D (thesis 4.8, eqs. 4.36-4.41).

m dv/dt = F_LF + F_LR - m g sin(theta) - F_AR - F_load   (4.36, plus the loading force)
F_ZF + F_ZR = m g cos(theta)                              (4.37)
F_ZF L = m g cos(theta) l_R' - (m g sin(theta) + m a + F_AR) h'   (4.38, moments about the
rear contact; drag taken at the CoG height, the loading force at ground level)

The payload is a point mass ahead of the front axle (on the forks) at a set height, so it
shifts the CoG (l_R', h') and loads the front axle, as on a real telehandler; the thesis
only raised the mass. Payload picked up while moving conserves momentum.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import njit


@njit
def normal_forces(
    m_payload: float, slope: float, acc: float, f_ar: float, p: np.ndarray
) -> tuple[float, float]:
    mb = p[L.P_B_M]
    m = mb + m_payload
    lf, lr, h = p[L.P_B_LF], p[L.P_B_LR], p[L.P_B_H]
    wb = lf + lr
    # combined CoG: distance behind the front axle and height
    xc = (mb * lf - m_payload * p[L.P_B_PX]) / m
    hc = (mb * h + m_payload * p[L.P_B_PH]) / m
    g = p[L.P_B_G]
    wn = m * g * np.cos(slope)
    fzf = (wn * (wb - xc) - (m * g * np.sin(slope) + m * acc + f_ar) * hc) / wb
    if fzf < 0.0:
        fzf = 0.0
    elif fzf > wn:
        fzf = wn
    return fzf, wn - fzf


@njit
def drag_force(v: float, p: np.ndarray) -> float:
    return 0.5 * p[L.P_B_RHO] * p[L.P_B_CX] * p[L.P_B_S] * v * abs(v)
