"""The desk as a commander: the operator's controls and the environment, validated (no ROS).

The page sets one field at a time (:meth:`Commander.set_operator`,
:meth:`Commander.set_environment`); the node publishes what :meth:`Commander.operator_input`
and :meth:`Commander.environment` return.

Validation is the one every other input gets:

- operator_input: the ranges of ``mwm_hst_controller.control.OPERATOR_RANGES`` (the ranges
  the controller's ``validate_operator`` accepts); a value outside saturates to the range, a
  value that is not a finite number is rejected (counted, the last good value kept), and every
  message is checked by ``validate_operator`` itself before it goes out.
- work_environment: the plant's own ranges (``mwm_plant.physics.plant.environment_ranges``),
  its envelope (``body.max_payload_kg``, ``body.max_slope_rad``) and its standing condition
  (``limits.max_standing_slope``) for the plant parameters in use; a value outside saturates
  (a slope to the steepest the machine can stand on with that payload on that surface), a
  surface not in the plant's table and a non-number are rejected, and the result is checked by
  ``limits.check_environment``, the plant's check.

Loss of the commander: the page sends a heartbeat (:meth:`beat`) every 0.1 s while it is open.
Without one for ``timeout_s`` (the browser closed, the network gone, the page frozen)
:meth:`operator_input` returns None: the node stops publishing operator_input, and the
controller's operator watchdog (``operator_timeout_s``) holds the machine with the park brake,
as for every other lost commander. The controls are then put back to their held state
(direction neutral, pedals and joystick released), so that a page coming back does not drive
off with the old pedal position.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mwm_common.messages import OperatorInput, WorkEnvironment
from mwm_hst_controller.control.controller import OPERATOR_RANGES, validate_operator
from mwm_plant.physics import layout as L
from mwm_plant.physics.limits import check_environment, max_standing_slope
from mwm_plant.physics.packing import pack
from mwm_plant.physics.params import load_params
from mwm_plant.physics.plant import environment_ranges
from mwm_plant.physics.surfaces import DEFAULT_TERRAIN, TERRAINS

GEAR_PULSE_S = 0.3  # a gear button holds gear_up / gear_down this long (a rising edge counts)
HELD = OperatorInput()  # direction neutral, pedals and joystick released, normal mode
BOOL_OPERATOR = ("work_mode", "gear_up", "gear_down", "diff_lock")
CHOICES_OPERATOR: dict[str, tuple[int, ...]] = {
    "drive_mode": (OperatorInput.DRIVE_MODE_NORMAL, OperatorInput.DRIVE_MODE_OPTIMAL),
    "direction": (
        OperatorInput.DIRECTION_REVERSE,
        OperatorInput.DIRECTION_NEUTRAL,
        OperatorInput.DIRECTION_FORWARD,
    ),
}
OPERATOR_CONTROLS: tuple[str, ...] = OperatorInput.field_names(stamp=False)
ENVIRONMENT_CONTROLS: tuple[str, ...] = tuple(
    n for n in WorkEnvironment.field_names(stamp=False) if n != "faults"
)  # faults: the fault panel (plant_node's inject_fault service)


def _number(value: Any) -> float | None:
    """A finite float, else None."""
    if isinstance(value, bool):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class Outcome:
    """What became of one request: ``applied`` the value used (after saturation), ``note`` ''
    when taken as asked, else what was done (saturated to ..., rejected: ...)."""

    accepted: bool
    applied: Any
    note: str = ""


class EnvironmentLimits:
    """The plant's environment ranges and envelope for one plant parameter set."""

    def __init__(self, plant_params: str = "") -> None:
        values = load_params(*([plant_params] if plant_params else []))
        self.p: np.ndarray = pack(values)
        ranges = environment_ranges(self.p)
        cap = min(ranges["slope"][1], float(self.p[L.P_LIM_SLOPE]))
        self.ranges = dict(ranges)
        self.ranges["slope"] = (-cap, cap)
        lo, hi = ranges["payload_mass"]
        self.ranges["payload_mass"] = (lo, min(hi, float(self.p[L.P_LIM_PAYLOAD])))
        self.surfaces: tuple[str, ...] = tuple(sorted(TERRAINS))

    def standing_slope(self, surface: str, payload: float, sign: float) -> float:
        return max_standing_slope(surface, payload, self.p, sign)

    def check(self, env: WorkEnvironment) -> None:
        """The plant's check of the combination (ValueError naming the limit)."""
        check_environment(env.slope, env.surface, env.payload_mass, self.p)


class Commander:
    def __init__(
        self,
        limits: EnvironmentLimits,
        timeout_s: float = 1.0,
        now: Callable[[], float] | None = None,
    ) -> None:
        import time

        self.limits = limits
        self.timeout_s = timeout_s
        self._now = now or time.monotonic
        self._lock = threading.Lock()
        self._op = HELD
        self._env = WorkEnvironment(surface=DEFAULT_TERRAIN, rolling_resistance=-1.0)
        self._pulse_end: dict[str, float] = {}
        self._last_beat = -math.inf
        self._was_commanding = False
        self.generation = 0  # +1 whenever the controls change other than by a request
        self.env_generation = 0  # +1 whenever the environment changes
        self.rejected = 0
        self.saturated = 0
        self.losses = 0  # commander losses (heartbeat timeouts)

    # ------------------------------------------------------------------ heartbeat
    def beat(self) -> None:
        with self._lock:
            self._last_beat = self._now()

    def commanding(self) -> bool:
        """A page is open and beating: the desk commands the machine."""
        with self._lock:
            return self._commanding_locked(self._now())

    def _commanding_locked(self, now: float) -> bool:
        alive = now - self._last_beat <= self.timeout_s
        if self._was_commanding and not alive:
            # the commander is lost: the controls go back to held (the page shows it)
            self.losses += 1
            self._op = replace(HELD, drive_mode=self._op.drive_mode)
            self._pulse_end.clear()
            self.generation += 1
        self._was_commanding = alive
        return alive

    # ------------------------------------------------------------------ operator
    @property
    def operator(self) -> OperatorInput:
        with self._lock:
            return self._op

    def set_operator(self, name: str, value: Any) -> Outcome:
        with self._lock:
            out = self._set_operator(name, value)
            if not out.accepted:
                self.rejected += 1
            elif out.note:
                self.saturated += 1
            return out

    def _set_operator(self, name: str, value: Any) -> Outcome:
        if name not in OPERATOR_CONTROLS:
            return Outcome(False, None, f"rejected: {name!r} is no operator input")
        applied: Any
        if name in OPERATOR_RANGES:
            v = _number(value)
            if v is None:
                return Outcome(False, getattr(self._op, name), f"rejected: {value!r} is no number")
            lo, hi = OPERATOR_RANGES[name]
            applied = min(max(v, lo), hi)
            note = "" if applied == v else f"saturated to {applied:g} (range [{lo:g}, {hi:g}])"
        elif name in CHOICES_OPERATOR:
            v = _number(value)
            allowed = CHOICES_OPERATOR[name]
            if v is None or v not in allowed:
                return Outcome(
                    False, getattr(self._op, name), f"rejected: {value!r} not in {list(allowed)}"
                )
            applied, note = int(v), ""
        else:  # a switch
            if not isinstance(value, bool):
                return Outcome(False, getattr(self._op, name), f"rejected: {value!r} is no bool")
            applied, note = value, ""
        change: dict[str, Any] = {name: applied}
        op = replace(self._op, **change)
        try:
            validate_operator(op)  # the controller's own check (cannot fail after the above)
        except ValueError as exc:
            return Outcome(False, getattr(self._op, name), f"rejected: {exc}")
        self._op = op
        return Outcome(True, applied, note)

    def pulse(self, name: str) -> Outcome:
        """A gear button: ``gear_up`` / ``gear_down`` true for GEAR_PULSE_S (one rising edge)."""
        if name not in ("gear_up", "gear_down"):
            return Outcome(False, None, f"rejected: {name!r} is no gear button")
        out = self.set_operator(name, True)
        with self._lock:
            self._pulse_end[name] = self._now() + GEAR_PULSE_S
        return out

    def operator_input(self, stamp_ns: int = 0) -> OperatorInput | None:
        """What to publish now; None while no page commands (publish nothing: the controller's
        watchdog holds the machine)."""
        with self._lock:
            now = self._now()
            if not self._commanding_locked(now):
                return None
            for name, end in list(self._pulse_end.items()):
                if now >= end:
                    off: dict[str, Any] = {name: False}
                    self._op = replace(self._op, **off)
                    del self._pulse_end[name]
                    self.generation += 1
            return replace(self._op, stamp_ns=stamp_ns)

    # ------------------------------------------------------------------ environment
    @property
    def environment_now(self) -> WorkEnvironment:
        with self._lock:
            return self._env

    def environment(self, stamp_ns: int = 0) -> WorkEnvironment:
        with self._lock:
            return replace(self._env, stamp_ns=stamp_ns)

    def set_environment(self, name: str, value: Any) -> Outcome:
        with self._lock:
            out = self._set_environment(name, value)
            if not out.accepted:
                self.rejected += 1
            elif out.note:
                self.saturated += 1
            if out.accepted:
                self.env_generation += 1
            return out

    def _set_environment(self, name: str, value: Any) -> Outcome:
        lim = self.limits
        env = self._env
        if name not in ENVIRONMENT_CONTROLS:
            return Outcome(False, None, f"rejected: {name!r} is no environment control")
        note = ""
        if name == "surface":
            if value not in lim.surfaces:
                return Outcome(
                    False, env.surface, f"rejected: surface {value!r} not in the plant's table"
                )
            applied: Any = value
        else:
            v = _number(value)
            if v is None:
                return Outcome(False, getattr(env, name), f"rejected: {value!r} is no number")
            lo, hi = lim.ranges[name]
            applied = min(max(v, lo), hi)
            if applied != v:
                note = f"saturated to {applied:g} (range [{lo:g}, {hi:g}])"
        new = replace(env, **{name: applied})
        # the standing condition: the slope saturates to the steepest the machine stands on
        sign = 1.0 if new.slope >= 0.0 else -1.0
        steepest = lim.standing_slope(new.surface, new.payload_mass, sign)
        if abs(new.slope) > steepest:
            new = replace(new, slope=sign * steepest)
            note = (
                f"slope saturated to {sign * steepest:.3f} rad: the steepest the machine with "
                f"{new.payload_mass:g} kg stands on on {new.surface}"
            )
            if name == "slope":
                applied = new.slope
        try:
            lim.check(new)  # the plant's own check (passes after the saturation above)
        except ValueError as exc:
            return Outcome(False, getattr(env, name), f"rejected: {exc}")
        self._env = new
        return Outcome(True, applied, note)
