"""The machine's facts that the other packages need, derived from the plant's parameter set.

The plant's parameter set (``mwm_plant.physics.params``, ``config/plant.yaml``) is the
description of the machine. What the controller, the CAN bridge and the cycle metrics must know
of the machine is read from it here, by key, and nowhere written again:

================================  =====================================  ======================
fact                              plant key(s)                           used by
================================  =====================================  ======================
``idle_speed_rpm``                ``engine.idle_speed_rpm``              controller, bridge,
                                                                         scenario lever scale
``max_speed_rpm``                 ``engine.max_speed_rpm``               controller, bridge,
                                                                         scenario lever scale
``motor_min_ratio``               ``hst.motor_min_ratio``                controller (D8 map,
                                                                         regulation lines)
``reference_torque_nm``           ``engine.max_power_kw``,               bridge (J1939 SPN 544,
                                  ``engine.max_speed_rpm``,              EEC1 percent torque)
                                  ``engine.torque_rise``
``fuel_density_kg_l``             ``engine.fuel_density_kg_l``           cycle metrics
``bsfc_min_g_kwh``                ``engine.bsfc_min_g_kwh``              cycle metrics
``edc_time_constant_s``           ``actuators.edc_time_constant_s``      controller (stroke
                                                                         monitor's servo model)
``edc_rate_limit_per_s``          ``actuators.edc_rate_limit_per_s``     controller (idem)
``d8_time_constant_s``            ``actuators.d8_time_constant_s``       controller (idem)
``d8_rate_limit_per_s``           ``actuators.d8_rate_limit_per_s``      controller (idem)
``relief_pressure_bar``           ``hst.relief_pressure_bar``            cycle metrics (the
                                                                         pressure peak)
``relief_conductance_lpm_bar``    ``hst.relief_conductance_lpm_bar``     cycle metrics (idem)
``charge_pressure_bar``           ``hst.charge_pressure_bar``            cycle metrics (idem)
================================  =====================================  ======================

:class:`NoLoadModel` (:func:`no_load_model`) gives the torques the engine turns against with no
load (its friction, the charge pump, the pump's spin loss) and the no-load fuel rates, from the
plant's own kernel functions: the cycle metrics' fuel split.

The reference torque is the peak of the plant's full-load curve, ``(1 + torque_rise) *
P_max / n_max`` (``physics/engine.py``), rounded to the 1 N m resolution of SPN 544.

:func:`mismatch` is the one wording of a disagreement between a node's value and the plant's,
naming both keys: ``"controller normal.motor_min_ratio 0.4 is below plant hst.motor_min_ratio
0.45"``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from mwm_common.errors import UserError

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
"""[rad/s] per [1/min]."""
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
"""[1/min] per [rad/s]."""

PLANT_KEYS: dict[str, tuple[str, ...]] = {
    "idle_speed_rpm": ("engine.idle_speed_rpm",),
    "max_speed_rpm": ("engine.max_speed_rpm",),
    "motor_min_ratio": ("hst.motor_min_ratio",),
    "reference_torque_nm": ("engine.max_power_kw", "engine.max_speed_rpm", "engine.torque_rise"),
    "fuel_density_kg_l": ("engine.fuel_density_kg_l",),
    "bsfc_min_g_kwh": ("engine.bsfc_min_g_kwh",),
    "edc_time_constant_s": ("actuators.edc_time_constant_s",),
    "edc_rate_limit_per_s": ("actuators.edc_rate_limit_per_s",),
    "d8_time_constant_s": ("actuators.d8_time_constant_s",),
    "d8_rate_limit_per_s": ("actuators.d8_rate_limit_per_s",),
    "relief_pressure_bar": ("hst.relief_pressure_bar",),
    "relief_conductance_lpm_bar": ("hst.relief_conductance_lpm_bar",),
    "charge_pressure_bar": ("hst.charge_pressure_bar",),
}
"""Fact -> the plant keys it is derived from (the first one names it in messages)."""


@dataclass(frozen=True)
class MachineFacts:
    """What other packages need to know of the machine (units in the names)."""

    idle_speed_rpm: float
    max_speed_rpm: float
    motor_min_ratio: float
    reference_torque_nm: float
    fuel_density_kg_l: float
    bsfc_min_g_kwh: float
    edc_time_constant_s: float  # the pump's swashplate servo: first-order lag ...
    edc_rate_limit_per_s: float  # ... and rate limit [full strokes/s]
    d8_time_constant_s: float  # the motor's servo, the same
    d8_rate_limit_per_s: float
    relief_pressure_bar: float  # the relief valves crack at this difference A - B ...
    relief_conductance_lpm_bar: float  # ... and pass this flow per bar above it
    charge_pressure_bar: float  # the low line's pressure (check valves)

    @property
    def idle_speed_rad_s(self) -> float:
        return self.idle_speed_rpm * RPM_TO_RAD_S

    @property
    def max_speed_rad_s(self) -> float:
        return self.max_speed_rpm * RPM_TO_RAD_S


def peak_torque_nm(values: Mapping[str, Any]) -> float:
    """Peak of the plant's full-load torque curve [N m]: the rated torque P_max / n_max raised
    by ``engine.torque_rise`` (the parabola of ``physics/engine.py`` peaks there)."""
    rated = (
        float(values["engine.max_power_kw"])
        * 1e3
        / (float(values["engine.max_speed_rpm"]) * RPM_TO_RAD_S)
    )
    return rated * (1.0 + float(values["engine.torque_rise"]))


def machine_facts(plant_values: Mapping[str, Any] | None = None) -> MachineFacts:
    """The facts of the machine whose plant parameters are ``plant_values`` (dotted keys as in
    ``plant.yaml``; default: the packaged plant parameters)."""
    if plant_values is None:
        return default_facts()
    v = plant_values
    return MachineFacts(
        idle_speed_rpm=float(v["engine.idle_speed_rpm"]),
        max_speed_rpm=float(v["engine.max_speed_rpm"]),
        motor_min_ratio=float(v["hst.motor_min_ratio"]),
        reference_torque_nm=float(round(peak_torque_nm(v))),
        fuel_density_kg_l=float(v["engine.fuel_density_kg_l"]),
        bsfc_min_g_kwh=float(v["engine.bsfc_min_g_kwh"]),
        edc_time_constant_s=float(v["actuators.edc_time_constant_s"]),
        edc_rate_limit_per_s=float(v["actuators.edc_rate_limit_per_s"]),
        d8_time_constant_s=float(v["actuators.d8_time_constant_s"]),
        d8_rate_limit_per_s=float(v["actuators.d8_rate_limit_per_s"]),
        relief_pressure_bar=float(v["hst.relief_pressure_bar"]),
        relief_conductance_lpm_bar=float(v["hst.relief_conductance_lpm_bar"]),
        charge_pressure_bar=float(v["hst.charge_pressure_bar"]),
    )


@lru_cache(maxsize=1)
def default_facts() -> MachineFacts:
    """The facts of the packaged plant parameters (``load_params()``)."""
    from .physics.params import load_params

    return machine_facts(load_params())


def plant_key(fact: str) -> str:
    """The plant key that names ``fact`` in messages (``idle_speed_rpm`` ->
    ``engine.idle_speed_rpm``)."""
    return PLANT_KEYS[fact][0]


def mismatch(node: str, key: str, value: float, relation: str, fact: str, plant: float) -> str:
    """One line naming both keys: ``controller engine.n_idl_rpm 900.0 differs from plant
    engine.idle_speed_rpm 850.0``. ``relation``: 'differs from', 'is below', 'is above'."""
    return f"{node} {key} {value:g} {relation} plant {plant_key(fact)} {plant:g}"


class MachineMismatch(UserError, ValueError):
    """A node's value contradicts the plant's machine description (message: :func:`mismatch`):
    a user error (one line, exit code 2)."""


def _py(fn: Any) -> Any:
    """The plain-Python body of a kernel function (numba's ``py_func``): the same code, no
    compilation, for a few thousand calls from the analysis."""
    return getattr(fn, "py_func", fn)


@dataclass(frozen=True)
class NoLoadModel:
    """What the engine turns against when the machine does no work, at a given speed: the
    plant's own kernel functions over its packed parameters (``physics/engine.py``,
    ``physics/hst.py``, ``physics/kernel.py``), nothing written again.

    * engine's own losses: friction while firing (``engine.friction_power_*_pct``) plus the
      engine brake above the demanded speed;
    * charge pump: ``hst.charge_pump_cc`` x ``hst.charge_pressure_bar`` /
      ``hst.charge_pump_efficiency``, at any speed while the engine runs;
    * pump spin loss: the pump's torque loss at zero pressure difference (its constant and
      speed-proportional parts, from the rated efficiencies, ``packing.pack``).

    The charge pump and the pump spin loss together are the HST's drag on the engine.
    """

    p: Any  # the packed parameter vector (numpy)

    def engine_own_nm(self, w: float, w_de: float) -> float:
        """Friction + engine brake torque [N m] at engine speed ``w``, demand ``w_de`` [rad/s]."""
        from .physics import engine

        return float(_py(engine.friction_torque)(w, self.p)) + float(
            _py(engine.engine_brake_torque)(w, w_de, self.p)
        )

    def charge_pump_nm(self) -> float:
        from .physics import layout as L

        return float(self.p[L.P_H_DCH] * self.p[L.P_H_PCH] / self.p[L.P_H_ETACH])

    def pump_spin_nm(self, w: float) -> float:
        """Pump torque loss at zero pressure difference [N m] at shaft speed ``w`` [rad/s]."""
        from .physics import hst
        from .physics import layout as L

        p = self.p
        return float(
            _py(hst.unit_loss_torque)(w, 0.0, p[L.P_H_CFP], p[L.P_H_CVP], p[L.P_H_T0P], 0.0, p)
        )

    def hst_drag_nm(self, w: float) -> float:
        return self.charge_pump_nm() + self.pump_spin_nm(w)

    def fuel_rate_l_h(self, w: float, load_nm: float) -> float:
        """Steady fuel rate [l/h] at engine speed ``w`` [rad/s] with ``load_nm`` on the shaft
        (the governor holding the speed: combustion torque = friction + load)."""
        from .physics import engine
        from .physics import layout as L

        t_co = float(_py(engine.friction_torque)(w, self.p)) + load_nm
        mdot = float(_py(engine.fuel_mass_rate)(w, t_co, self.p))
        return mdot / float(self.p[L.P_E_RHO]) * 1e3 * 3600.0


def no_load_model(plant_values: Mapping[str, Any] | None = None) -> NoLoadModel:
    """The :class:`NoLoadModel` of the machine whose plant parameters are ``plant_values``
    (default: the packaged ones)."""
    if plant_values is None:
        return _default_no_load()
    from .physics.packing import pack

    return NoLoadModel(pack(dict(plant_values)))


@lru_cache(maxsize=1)
def _default_no_load() -> NoLoadModel:
    from .physics.packing import pack
    from .physics.params import load_params

    return NoLoadModel(pack(load_params()))
