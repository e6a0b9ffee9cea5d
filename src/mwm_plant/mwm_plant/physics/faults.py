"""Physical faults in the plant: a fault-set text -> the kernel inputs and parameters in force.

Plain Python, no ROS import. The text is that of :mod:`mwm_common.faults` (``TARGET.MODE[=VALUE]``
joined by ``;``); this module applies the groups the plant owns (solenoid, servo, hydraulic,
engine) and passes over the others (the sensor faults are applied by who reads the sensors, the
CAN faults by the bridge). What each fault does to the kernel:

======================  ===========================================================================
``edc_a.open``          no current reaches EDC coil A (``u[U_IA]`` = 0, whatever is commanded)
``edc_a.short``         coil A carries ``actuators.edc_max_current_ma`` whatever is commanded
``edc_b.*``, ``d8.*``   the same for EDC coil B (``actuators.edc_max_current_ma``) and the D8 coil
                        (``actuators.d8_max_current_ma``)
``pump_servo.stuck``    the swashplate stays where it is: servo rate limit 0
                        (``actuators.edc_rate_limit_per_s`` = 0 in the copy of ``p``)
``motor_servo.stuck``   the same for the motor servo (``actuators.d8_rate_limit_per_s`` = 0)
``leakage.factor=K``    the cross-port (internal) leakage conductances of pump and motor times K
``relief.drift=D``      relief setting ``hst.relief_pressure_bar`` + D [Pa] (never below 0)
``charge.lost=S``       charge pressure ``hst.charge_pressure_bar`` times S (and the charge pump's
                        torque with it: it delivers against S times the setting)
``engine.derate=P``     full-load torque curve times P / 100 (the rack still reaches 1, so the
                        fuel follows the torque)
``engine.stall``        the engine stalls when the fault starts, as the kernel's own stall:
                        speed 0, its flywheel energy booked as engine friction, stall counted;
                        it stays stalled until the plant is reset (clearing the fault does not
                        restart it)
======================  ===========================================================================

Everything else of the machine is unchanged; with no physical fault the kernel runs on the very
arrays it runs on without this module (bit-identical results).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mwm_common.faults import Fault, of_group

from . import layout as L

PLANT_GROUPS: tuple[str, ...] = ("solenoid", "servo", "hydraulic", "engine")

# coil target -> (input slot of its current, parameter slot of its maximum current)
COILS: dict[str, tuple[int, int]] = {
    "edc_a": (L.U_IA, L.P_A_EDC_IMAX),
    "edc_b": (L.U_IB, L.P_A_EDC_IMAX),
    "d8": (L.U_IM, L.P_A_D8_IMAX),
}
SERVO_RATE: dict[str, int] = {"pump_servo": L.P_A_EDC_RATE, "motor_servo": L.P_A_D8_RATE}


def physical(text: str) -> tuple[Fault, ...]:
    """The faults of ``text`` the plant applies (solenoid, servo, hydraulic, engine)."""
    return of_group(text, *PLANT_GROUPS) if text else ()


@dataclass(frozen=True)
class Effective:
    """What a fault set changes: coil currents forced, and a parameter copy (None = ``p``)."""

    currents: tuple[tuple[int, float], ...]  # (input slot, current [A]) forced
    p: np.ndarray | None  # the parameters in force, None when no parameter changes
    stall: bool  # engine.stall is in the set


def effective(faults: tuple[Fault, ...], p: np.ndarray) -> Effective:
    """The inputs forced and the parameters in force under ``faults`` (physical ones) on ``p``."""
    currents: list[tuple[int, float]] = []
    q: np.ndarray | None = None
    stall = False

    def params() -> np.ndarray:
        nonlocal q
        if q is None:
            q = p.copy()
        return q

    for f in faults:
        if f.target in COILS:
            slot, imax = COILS[f.target]
            currents.append((slot, 0.0 if f.mode == "open" else float(p[imax])))
        elif f.target in SERVO_RATE:
            params()[SERVO_RATE[f.target]] = 0.0
        elif f.key == "leakage.factor":
            params()[L.P_H_KLP] = p[L.P_H_KLP] * f.value
            params()[L.P_H_KLM] = p[L.P_H_KLM] * f.value
        elif f.key == "relief.drift":
            params()[L.P_H_PREL] = max(p[L.P_H_PREL] + f.value, 0.0)
        elif f.key == "charge.lost":
            params()[L.P_H_PCH] = p[L.P_H_PCH] * f.value
        elif f.key == "engine.derate":
            params()[L.P_E_TQ_FACTOR] = f.value / 100.0
        elif f.key == "engine.stall":
            stall = True
    return Effective(tuple(currents), q, stall)


def stall_engine(x: np.ndarray, p: np.ndarray) -> None:
    """The kernel's own stall, now: speed 0, flywheel energy to engine friction, counted."""
    if x[L.X_STALLED] > 0.5:
        return
    e = 0.5 * p[L.P_E_J] * x[L.X_WE] * x[L.X_WE]
    x[L.X_E_ENG] -= e
    x[L.X_E_ENGFR] += e
    x[L.X_WE] = 0.0
    x[L.X_STALLED] = 1.0
    x[L.X_STALL_COUNT] += 1.0
