"""The HST control law (thesis 5.2, 5.6, Figures 5.2-5.5, Table 5.3, eq. 4.6).

Pure functions for the static maps and two small state machines (travel direction, gear).
All speeds in rad/s, ratios in [1], torques in N m, times in s.

* Engine speed demand (eq. 4.6): ``n_DE = n_idl + (n_max - n_idl) * lever``; the lever is the
  accelerator pedal in the normal mode and the positive part of the joystick in the optimal mode.
* Regulation (Figures 5.3 / 5.5) from the MEASURED engine speed n: pump ratio 0 -> 1 linearly
  between n_pump_start and n_ps (primary regulation, motor at maximum), then motor ratio
  1 -> motor_min_ratio linearly between n_ps and n_motor_end (secondary regulation, pump at
  maximum).  Primary and secondary regulation are never active together.
* Brake pedal: 0 .. inching_end takes the pump back linearly (inching, HST braking; pump at zero
  from inching_end on); inching_end .. 1 adds the service brakes linearly up to their maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import AutoShiftParams, ControllerParams, ManualShiftParams, RegulationLine
from .signals import (
    DIRECTION_NEUTRAL,
    DRIVE_MODE_NORMAL,
    DRIVE_MODE_OPTIMAL,
    OperatorCommand,
    PlantFeedback,
)


def clip(x: float, lo: float, hi: float) -> float:
    """Clamp ``x`` to [lo, hi] (NaN -> lo)."""
    if not x >= lo:  # also catches NaN
        return lo
    return hi if x > hi else x


def engine_speed_demand(lever: float, n_idl: float, n_max: float) -> float:
    """[rad/s] demanded engine speed n_DE for a lever position 0..1 (eq. 4.6)."""
    return n_idl + (n_max - n_idl) * clip(lever, 0.0, 1.0)


def speed_lever(op: OperatorCommand) -> float:
    """The lever that sets n_DE: accelerator pedal (normal) or joystick forward part (optimal)."""
    if op.drive_mode == DRIVE_MODE_OPTIMAL:
        return clip(op.joystick, 0.0, 1.0)
    return clip(op.accelerator_pedal, 0.0, 1.0)


def regulation(n: float, line: RegulationLine) -> tuple[float, float]:
    """(pump ratio 0..1, motor ratio motor_min..1) for the measured engine speed n [rad/s]."""
    if n <= line.n_ps:
        pump = clip((n - line.n_pump_start) / (line.n_ps - line.n_pump_start), 0.0, 1.0)
        return pump, 1.0
    x = clip((n - line.n_ps) / (line.n_motor_end - line.n_ps), 0.0, 1.0)
    return 1.0, 1.0 - x * (1.0 - line.motor_min_ratio)


def brake_map(pedal: float, inching_end: float) -> tuple[float, float]:
    """(HST brake fraction 0..1, service brake fraction 0..1) for the brake pedal 0..1.

    The HST brake fraction is the share of the pump displacement taken back (inching).
    """
    p = clip(pedal, 0.0, 1.0)
    hst = clip(p / inching_end, 0.0, 1.0)
    service = clip((p - inching_end) / (1.0 - inching_end), 0.0, 1.0)
    return hst, service


class DirectionSelector:
    """Forward / neutral / reverse with a speed-guarded change.

    * Neutral is always engaged at once (zero pump displacement: HST braking).
    * A change to forward or reverse is engaged when ``|v| <= change_max_speed`` or the vehicle
      already moves in the requested direction.  Otherwise it is refused for now: the old
      direction stays engaged, ``pending`` is set and the controller takes the pump displacement
      to zero (destroke, HST braking) until the speed is low enough; then the change is made.
    """

    def __init__(self) -> None:
        self.engaged: int = DIRECTION_NEUTRAL
        self.pending: bool = False

    def reset(self) -> None:
        self.engaged = DIRECTION_NEUTRAL
        self.pending = False

    def update(self, requested: int, velocity: float, change_max_speed: float) -> int:
        if requested == self.engaged:
            self.pending = False
        elif requested == DIRECTION_NEUTRAL:
            self.engaged = DIRECTION_NEUTRAL
            self.pending = False
        elif abs(velocity) <= change_max_speed or velocity * requested > 0.0:
            self.engaged = requested
            self.pending = False
        else:
            self.pending = True
        return self.engaged


@dataclass(frozen=True)
class ShiftInputs:
    """What the automatic gear shift looks at besides the plant feedback."""

    engine_speed_up: float  # engine speed above which an upshift may happen [rad/s]
    pump_demand: float  # signed pump displacement ratio demanded
    motor_demand: float  # motor displacement ratio demanded
    lever_active: bool  # the driver asks for traction
    braking: bool  # the brake pedal is pressed


class GearSelector:
    """Gear demand: manual shifts (normal mode) and the automatic shift (optimal mode).

    Manual (normal mode; optimal mode with work mode on, buttons only): a rising edge of gear_up /
    gear_down, or in the normal mode the joystick moved beyond +/- joystick_threshold (it must
    come back inside +/- joystick_rearm before the next one), shifts one gear.  A downshift is
    refused above ``manual_shift.downshift_max_speed`` (motor overspeed in gear 1).

    Automatic (optimal mode, work mode off):
      * 1 -> 2 when the motor ratio (the larger of demand and measurement) is at or below
        ``upshift_motor_ratio`` and the engine speed at or above ``upshift_engine_speed_rpm``,
        with a speed demand and the brake pedal released;
      * 2 -> 1 when the motor demand is back at maximum, the pump demand at or below
        ``downshift_pump_ratio`` and ``|v| <= downshift_max_speed``;
      each condition must hold for ``dwell_s`` without a break, no shift is requested while the
      plant is still shifting (feedback gear differs from the demand) and two shift requests are
      at least ``min_interval_s`` apart.  Together with the gap between the two conditions
      (after an upshift the engine lands above the downshift point, after a downshift below the
      upshift point) this keeps the shift from hunting.
    Work mode in the optimal mode blocks the automatic shift: the current gear is kept.
    """

    def __init__(self) -> None:
        self.demand: int = 0  # 0 = not known yet (taken from the first feedback)
        self.last_shift_t: float = -math.inf
        self._up_since: float | None = None
        self._down_since: float | None = None
        self._prev_up: bool | None = None
        self._prev_down: bool | None = None
        self._joy_up_armed = False
        self._joy_down_armed = False

    def reset(self) -> None:
        """Forget everything (gear demand re-read from the next feedback)."""
        self.demand = 0
        self.last_shift_t = -math.inf
        self.reset_timers()
        self._prev_up = None
        self._prev_down = None
        self._joy_up_armed = False
        self._joy_down_armed = False

    def reset_timers(self) -> None:
        self._up_since = None
        self._down_since = None

    def on_mode_change(self) -> None:
        self.reset_timers()
        self._joy_up_armed = False
        self._joy_down_armed = False

    def _edges(self, op: OperatorCommand, manual: ManualShiftParams) -> tuple[bool, bool]:
        up = self._prev_up is not None and op.gear_up and not self._prev_up
        down = self._prev_down is not None and op.gear_down and not self._prev_down
        self._prev_up = op.gear_up
        self._prev_down = op.gear_down
        if op.drive_mode == DRIVE_MODE_NORMAL:
            j = op.joystick
            if abs(j) <= manual.joystick_rearm:
                self._joy_up_armed = True
                self._joy_down_armed = True
            if j > manual.joystick_threshold and self._joy_up_armed:
                up = True
                self._joy_up_armed = False
            if j < -manual.joystick_threshold and self._joy_down_armed:
                down = True
                self._joy_down_armed = False
        return up, down

    def update(
        self,
        t: float,
        op: OperatorCommand,
        fb: PlantFeedback,
        params: ControllerParams,
        demand: ShiftInputs,
    ) -> str:
        """Advance the gear logic; returns a short event text ('' when nothing happened)."""
        if self.demand == 0:
            self.demand = fb.gear if fb.gear in (1, 2) else 1
        up, down = self._edges(op, params.manual_shift)
        manual = op.drive_mode == DRIVE_MODE_NORMAL or op.work_mode
        if manual:
            self.reset_timers()
            if up and self.demand < 2:
                self.demand = 2
                self.last_shift_t = t
                return "manual upshift"
            if down and self.demand > 1:
                if abs(fb.velocity) > params.manual_shift.downshift_max_speed:
                    return "manual downshift refused (speed)"
                self.demand = 1
                self.last_shift_t = t
                return "manual downshift"
            return ""
        return self._auto(t, fb, params.auto_shift, demand)

    def _auto(self, t: float, fb: PlantFeedback, a: AutoShiftParams, d: ShiftInputs) -> str:
        if fb.gear != self.demand or t - self.last_shift_t < a.min_interval_s:
            self.reset_timers()
            return ""
        motor = d.motor_demand
        if fb.motor_ratio is not None and math.isfinite(fb.motor_ratio):
            motor = max(motor, fb.motor_ratio)
        up_cond = (
            self.demand == 1
            and motor <= a.upshift_motor_ratio + 1e-9
            and fb.engine_speed >= d.engine_speed_up
            and d.lever_active
            and not d.braking
        )
        down_cond = (
            self.demand == 2
            and d.motor_demand >= 1.0 - 1e-9
            and abs(d.pump_demand) <= a.downshift_pump_ratio + 1e-9
            and abs(fb.velocity) <= a.downshift_max_speed
        )
        self._up_since = (self._up_since if self._up_since is not None else t) if up_cond else None
        self._down_since = (
            (self._down_since if self._down_since is not None else t) if down_cond else None
        )
        if self._up_since is not None and t - self._up_since >= a.dwell_s:
            self.demand = 2
            self.last_shift_t = t
            self.reset_timers()
            return "auto upshift"
        if self._down_since is not None and t - self._down_since >= a.dwell_s:
            self.demand = 1
            self.last_shift_t = t
            self.reset_timers()
            return "auto downshift"
        return ""
