"""Plain data types at the controller's boundary.

The operator command and the controller status are the message dataclasses of
``mwm_common.messages`` themselves (OperatorInput, ControllerStatus); the output is an
``ActuatorCommand`` with the status and some internals; the feedback is the part of a
MachineState the control law uses.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mwm_common.messages import ActuatorCommand, ControllerStatus, MachineState, OperatorInput

DRIVE_MODE_NORMAL = OperatorInput.DRIVE_MODE_NORMAL
DRIVE_MODE_OPTIMAL = OperatorInput.DRIVE_MODE_OPTIMAL
DIRECTION_REVERSE = OperatorInput.DIRECTION_REVERSE
DIRECTION_NEUTRAL = OperatorInput.DIRECTION_NEUTRAL
DIRECTION_FORWARD = OperatorInput.DIRECTION_FORWARD

OperatorCommand = OperatorInput
"""The operator's command: ``mwm_interfaces/OperatorInput`` (ratios in [1]; validated by
``validate_operator``; its ``stamp_ns`` is not used by the control law)."""

ControllerStatusData = ControllerStatus
"""``mwm_interfaces/ControllerStatus`` (its ``stamp_ns`` is set by the node)."""


@dataclass(frozen=True)
class PlantFeedback:
    """The part of ``mwm_interfaces/MachineState`` the controller uses (SI)."""

    engine_speed: float  # [rad/s] measured crankshaft speed n_CE
    velocity: float  # [m/s] vehicle speed, forward positive
    gear: int = 1  # engaged gear 1 / 2; 0 while shifting
    engine_stalled: bool = False
    pump_ratio: float | None = None  # [1] measured pump displacement ratio, optional
    motor_ratio: float | None = None  # [1] measured motor displacement ratio, optional

    @classmethod
    def from_state(cls, st: Mapping[str, Any] | MachineState) -> PlantFeedback:
        """From a MachineState (the message dataclass) or a dict with its field names
        (``Plant.state()``)."""
        if isinstance(st, MachineState):
            st = st.__dict__
        return cls(
            engine_speed=float(st["engine_speed"]),
            velocity=float(st["velocity"]),
            gear=int(st.get("gear", 1)),
            engine_stalled=bool(st.get("engine_stalled", False)),
            pump_ratio=_opt_float(st.get("pump_displacement_ratio")),
            motor_ratio=_opt_float(st.get("motor_displacement_ratio")),
        )


def _opt_float(v: Any) -> float | None:
    return None if v is None else float(v)


@dataclass(frozen=True)
class ControllerOutput(ActuatorCommand):
    """One controller step: the ``ActuatorCommand`` (``stamp_ns`` unused: the node stamps it)
    plus the status and some internals. ``park_brake_release`` True: hydraulic release
    pressure on the spring-applied park brake (normal control); False (the default, the safe
    value): the park brake applies (every safe state)."""

    status: ControllerStatus = field(default_factory=ControllerStatus)
    # internals (not in the messages; reported in diagnostics)
    direction_change_pending: bool = False
    hold_brake_active: bool = False
    safe_state: bool = False
    shift_event: str = ""
    sensor_fault: str = ""  # the plausibility monitor tripped: the sensor and why ('' = none)
    stroke_fault: str = ""  # the stroke monitor tripped: the unit and its stroke ('' = none)

    def command_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``Plant.set_command``: the ``ActuatorCommand`` fields."""
        values = self.__dict__
        return {name: values[name] for name in _COMMAND_FIELDS}


_COMMAND_FIELDS = ActuatorCommand.field_names(stamp=False)
