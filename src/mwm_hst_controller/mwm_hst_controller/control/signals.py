"""Plain data types at the controller's boundary (mirror the mwm_interfaces messages)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

DRIVE_MODE_NORMAL = 0
DRIVE_MODE_OPTIMAL = 1
DIRECTION_REVERSE = -1
DIRECTION_NEUTRAL = 0
DIRECTION_FORWARD = 1


@dataclass(frozen=True)
class OperatorCommand:
    """Mirror of ``mwm_interfaces/OperatorInput`` (ratios in [1])."""

    drive_mode: int = DRIVE_MODE_NORMAL  # 0 normal, 1 optimal
    work_mode: bool = False  # blocks the automatic gear shift in optimal mode
    direction: int = DIRECTION_NEUTRAL  # -1 reverse, 0 neutral, 1 forward
    accelerator_pedal: float = 0.0  # [1] 0..1
    joystick: float = 0.0  # [1] -1..1
    brake_pedal: float = 0.0  # [1] 0..1
    gear_up: bool = False  # rising edge counts
    gear_down: bool = False  # rising edge counts
    diff_lock: bool = False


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
    def from_state(cls, st: Mapping[str, Any]) -> PlantFeedback:
        """From a MachineState-like dict (field names of the message)."""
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
class ControllerStatusData:
    """Mirror of ``mwm_interfaces/ControllerStatus`` (without the header)."""

    drive_mode: int = DRIVE_MODE_NORMAL
    direction: int = DIRECTION_NEUTRAL
    engine_speed_demand: float = 0.0  # [rad/s]
    pump_displacement_demand: float = 0.0  # [1] -1..1
    motor_displacement_demand: float = 1.0  # [1]
    gear_demand: int = 1
    hst_brake_fraction: float = 0.0  # [1]
    pwm_frequency_pump: float = 100.0  # [Hz]
    pwm_frequency_motor: float = 100.0  # [Hz]
    duty_pump_a: float = 0.0
    duty_pump_b: float = 0.0
    duty_motor: float = 0.0
    supply_limited: bool = False
    plant_state_stale: bool = False
    rejected_inputs: int = 0


@dataclass(frozen=True)
class ControllerOutput:
    """One controller step: the ``ActuatorCommand`` fields plus the status and some internals."""

    pump_current_a: float  # [A]
    pump_current_b: float  # [A]
    motor_current: float  # [A]
    engine_speed_request: float  # [rad/s]
    gear_request: int  # 1 / 2; 0 = keep
    brake_torque_front: float  # [N m]
    brake_torque_rear: float  # [N m]
    diff_lock: bool
    # True: hydraulic release pressure on the spring-applied park brake (normal control);
    # False: the park brake applies (every safe state). Default False: the safe value.
    park_brake_release: bool = False
    status: ControllerStatusData = field(default_factory=ControllerStatusData)
    # internals (not in the messages; reported in diagnostics)
    direction_change_pending: bool = False
    hold_brake_active: bool = False
    safe_state: bool = False
    shift_event: str = ""

    def command_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``Plant.set_command`` / fields of ``ActuatorCommand``."""
        return {
            "pump_current_a": self.pump_current_a,
            "pump_current_b": self.pump_current_b,
            "motor_current": self.motor_current,
            "engine_speed_request": self.engine_speed_request,
            "gear_request": self.gear_request,
            "brake_torque_front": self.brake_torque_front,
            "brake_torque_rear": self.brake_torque_rear,
            "diff_lock": self.diff_lock,
            "park_brake_release": self.park_brake_release,
        }
