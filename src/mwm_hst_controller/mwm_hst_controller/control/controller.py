"""HstController: one control step from operator input and plant feedback to actuator commands."""

from __future__ import annotations

import math
from dataclasses import asdict, replace

from .law import (
    DirectionSelector,
    GearSelector,
    ShiftInputs,
    brake_map,
    engine_speed_demand,
    regulation,
    speed_lever,
)
from .output_stage import OutputStage
from .params import RPM, ControllerParams, RegulationLine
from .sensors import PlausibilityMonitor, sensor_ranges
from .signals import (
    DIRECTION_NEUTRAL,
    DRIVE_MODE_NORMAL,
    DRIVE_MODE_OPTIMAL,
    ControllerOutput,
    ControllerStatusData,
    OperatorCommand,
    PlantFeedback,
)
from .stroke import StrokeMonitor

# the continuous operator inputs and their ranges [1]: what validate_operator accepts (and what
# a commander such as mwm_desk saturates its inputs to before it publishes them)
OPERATOR_RANGES: dict[str, tuple[float, float]] = {
    "accelerator_pedal": (0.0, 1.0),
    "joystick": (-1.0, 1.0),
    "brake_pedal": (0.0, 1.0),
}


def validate_operator(op: OperatorCommand) -> None:
    """Raise ``ValueError`` for NaN/inf or out-of-range operator inputs."""
    for name, (lo, hi) in OPERATOR_RANGES.items():
        v = getattr(op, name)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"operator input '{name}' is not a finite number: {v!r}")
        if not lo <= v <= hi:
            raise ValueError(f"operator input '{name}' = {v} outside [{lo:g}, {hi:g}]")
    if op.direction not in (-1, 0, 1):
        raise ValueError(f"operator input 'direction' = {op.direction} not in -1/0/1")
    if op.drive_mode not in (DRIVE_MODE_NORMAL, DRIVE_MODE_OPTIMAL):
        raise ValueError(f"operator input 'drive_mode' = {op.drive_mode} not in 0/1")


def validate_feedback(fb: PlantFeedback) -> None:
    """Raise ``ValueError`` for a plant feedback the law cannot use (NaN/inf speeds)."""
    if not math.isfinite(fb.engine_speed) or not math.isfinite(fb.velocity):
        raise ValueError("plant feedback engine_speed/velocity not finite")


def safe_output(
    params: ControllerParams, *, stale: bool = False, rejected_inputs: int = 0
) -> ControllerOutput:
    """The safe state: pump solenoids off (swashplate centred: neutral), D8 off (motor at maximum
    displacement), service brakes at the hold torque on both axles, park brake applied (release
    pressure off), engine idle, gear kept."""
    n_idl = params.engine.n_idl_rpm * RPM
    hold = params.brake.hold_torque
    status = ControllerStatusData(
        drive_mode=DRIVE_MODE_NORMAL,
        direction=DIRECTION_NEUTRAL,
        engine_speed_demand=n_idl,
        pump_displacement_demand=0.0,
        motor_displacement_demand=1.0,
        gear_demand=0,
        hst_brake_fraction=0.0,
        pwm_frequency_pump=params.edc.pwm_frequency_hz,
        pwm_frequency_motor=params.d8.pwm_frequency_hz,
        plant_state_stale=stale,
        rejected_inputs=rejected_inputs,
    )
    return ControllerOutput(
        pump_current_a=0.0,
        pump_current_b=0.0,
        motor_current=0.0,
        engine_speed_request=n_idl,
        gear_request=0,
        brake_torque_front=hold,
        brake_torque_rear=hold,
        diff_lock=False,
        park_brake_release=False,
        status=status,
        hold_brake_active=True,
        safe_state=True,
    )


class HstController:
    """The HST controller of thesis chapter 5 (normal and optimal drive modes).

    ``update(t, op, fb)`` is called at a fixed rate (100 Hz) with the machine time ``t`` [s], the
    operator command and the plant feedback.  The caller validates the operator input with
    :func:`validate_operator`; an invalid feedback gives the safe output.
    """

    def __init__(self, params: ControllerParams | None = None) -> None:
        self.direction = DirectionSelector()
        self.gear = GearSelector()
        self.rejected_inputs = 0
        self._last_t = -math.inf
        self._mode: int | None = None
        self.monitor = PlausibilityMonitor({})
        p = params if params is not None else ControllerParams()
        self.stroke = StrokeMonitor(p.stroke, p.edc, p.d8)
        self.set_params(p)

    # -- configuration ------------------------------------------------------------------------

    def set_params(self, params: ControllerParams) -> None:
        """Replace the parameter set (at run time too); the state machines keep their state."""
        self.params = params
        self._lines = {
            DRIVE_MODE_NORMAL: RegulationLine.from_params(params.normal),
            DRIVE_MODE_OPTIMAL: RegulationLine.from_params(params.optimal),
        }
        self._n_idl = params.engine.n_idl_rpm * RPM
        self._n_max = params.engine.n_max_rpm * RPM
        self._n_up = params.auto_shift.upshift_engine_speed_rpm * RPM
        self.stage = OutputStage(params.edc, params.d8, params.pwm_driver)
        self.monitor.ranges = sensor_ranges(self._n_max)
        self.stroke.set_params(params.stroke, params.edc, params.d8)

    def reset(self) -> None:
        """Back to the start-up state: neutral, gear taken from the next feedback."""
        self.direction.reset()
        self.gear.reset()
        self._last_t = -math.inf
        self._mode = None

    def note_rejected_input(self) -> int:
        """Count one rejected operator input (reported in the status)."""
        self.rejected_inputs += 1
        return self.rejected_inputs

    def safe_output(self, *, stale: bool = False) -> ControllerOutput:
        """Safe output; also resets direction (neutral) and gear sync, so that a recovery
        re-engages the direction under the speed guard and re-reads the gear from the plant.
        ``stale``: no plant state: the stroke monitor starts its models again from the next."""
        self.reset()
        if stale:
            self.stroke.forget()
        return safe_output(self.params, stale=stale, rejected_inputs=self.rejected_inputs)

    # -- the step ------------------------------------------------------------------------------

    def update(
        self, t: float, op: OperatorCommand, fb: PlantFeedback, *, operator_lost: bool = False
    ) -> ControllerOutput:
        """One control step. ``operator_lost``: the operator input timed out (the caller gives
        the neutral ``op``): the park brake is applied besides the hold brake; otherwise it is
        released (normal control). ``fb`` is what the sensors read (``sensors.SensorReader``);
        the plausibility monitor (``sensors.PlausibilityMonitor``) gives the safe output when
        a sensor has been implausible for its debounce time, latched; the stroke monitor
        (``stroke.StrokeMonitor``) gives it when a displacement has not followed the command
        for its debounce time, latched (``stroke_fault``)."""
        out = self._step(t, op, fb, operator_lost)
        self.stroke.commanded(out.pump_current_a, out.pump_current_b, out.motor_current)
        return out

    def _step(
        self, t: float, op: OperatorCommand, fb: PlantFeedback, operator_lost: bool
    ) -> ControllerOutput:
        checked, reason = self.monitor.check(t, fb)
        if checked is None:
            self.stroke.check(t, replace(fb, pump_ratio=None, motor_ratio=None))
            out = self.safe_output()
            return replace(out, sensor_fault=reason) if reason else out
        fb = checked
        try:
            validate_feedback(fb)
        except ValueError:
            self.stroke.check(t, replace(fb, pump_ratio=None, motor_ratio=None))
            return self.safe_output()
        stroke_fault = self.stroke.check(t, fb)
        if stroke_fault:
            return replace(self.safe_output(), stroke_fault=stroke_fault)
        p = self.params
        if t < self._last_t:  # time went backwards (plant reset): restart the timers
            self.gear.reset_timers()
            self.gear.last_shift_t = -math.inf
        self._last_t = t

        mode = DRIVE_MODE_OPTIMAL if op.drive_mode == DRIVE_MODE_OPTIMAL else DRIVE_MODE_NORMAL
        if mode != self._mode:
            if self._mode is not None:
                self.gear.on_mode_change()
            self._mode = mode
        line = self._lines[mode]

        # engine speed demand (eq. 4.6)
        lever = speed_lever(op)
        n_de = engine_speed_demand(lever, self._n_idl, self._n_max)

        # displacement from the measured engine speed (Figures 5.3 / 5.5)
        pump, motor = regulation(fb.engine_speed, line)

        # brake pedal: inching (pump taken back) then service brakes
        hst_frac, service_frac = brake_map(op.brake_pedal, p.brake.inching_end)
        pump *= 1.0 - hst_frac

        # direction
        direction = self.direction.update(op.direction, fb.velocity, p.direction.change_max_speed)
        if self.direction.pending or direction == DIRECTION_NEUTRAL or fb.engine_stalled:
            pump = 0.0
        pump_signed = pump * direction

        # gear
        lever_active = lever > p.brake.demand_zero
        shift = ShiftInputs(self._n_up, pump, motor, lever_active, op.brake_pedal > 0.0)
        event = self.gear.update(t, op, fb, p, shift)

        # brakes and standstill hold
        b = p.brake
        t_front = service_frac * b.front_max_torque
        t_rear = service_frac * b.rear_max_torque
        hold = abs(fb.velocity) < b.hold_speed and (
            direction == DIRECTION_NEUTRAL
            or not lever_active
            or abs(pump_signed) < b.hold_release_pump_ratio
        )
        if hold:
            t_front = max(t_front, b.hold_torque)
            t_rear = max(t_rear, b.hold_torque)

        # output stage
        ia, ib, im = self.stage.currents(pump_signed, motor)
        status = ControllerStatusData(
            **asdict(self.stage.pwm(ia, ib, im)),  # the PWM report's fields are status fields
            drive_mode=mode,
            direction=direction,
            engine_speed_demand=n_de,
            pump_displacement_demand=pump_signed,
            motor_displacement_demand=motor,
            gear_demand=self.gear.demand,
            hst_brake_fraction=hst_frac,
            plant_state_stale=False,
            rejected_inputs=self.rejected_inputs,
        )
        return ControllerOutput(
            pump_current_a=ia,
            pump_current_b=ib,
            motor_current=im,
            engine_speed_request=n_de,
            gear_request=self.gear.demand,
            brake_torque_front=t_front,
            brake_torque_rear=t_rear,
            diff_lock=bool(op.diff_lock),
            park_brake_release=not operator_lost,
            status=status,
            direction_change_pending=self.direction.pending,
            hold_brake_active=hold,
            safe_state=False,
            shift_event=event,
        )
