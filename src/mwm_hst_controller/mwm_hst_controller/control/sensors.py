"""What the controller's sensors read, and the plausibility monitor on them.

Plain Python, no ROS import.

* :class:`SensorReader` applies the sensor faults active in the plant
  (``MachineState.active_faults``, ``mwm_common.faults.SensorFaults``) to the MachineState
  fields the controller reads: the feedback the control law gets is what a faulty sensor
  would read (NaN for a dropout or a "not available"). One reader per controller (node or
  offline runner); the tick of the noise and dropout draws is ``round(sim_time / 0.01)``, so
  live and offline runs read the same.
* :class:`PlausibilityMonitor` (inside ``HstController.update``) checks each monitored
  sensor (:data:`MONITORED`: engine speed, wheel speed, pump and motor displacement) every
  step: a reading without a valid value (NaN, inf) or outside
  its physical range is *implausible*. While implausible for less than :data:`DEBOUNCE_S` the
  law uses the last plausible reading (with none yet: the safe output for that step). Implausible
  for :data:`DEBOUNCE_S` or longer: the monitor trips and the controller goes to its safe state
  (pump solenoids 0 mA: swashplate to neutral, D8 off, hold brakes, park brake applied, engine
  to idle), latched until every monitored sensor has been plausible again for
  :data:`RECOVER_S`, or the plant was reset (machine time going backwards).

What it cannot detect it drives through: an offset, a gain, a stuck sensor or noise within the
physical range give a plausible (wrong) reading; the law acts on it as on a true one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from mwm_common.faults import SensorFaults, tick_of
from mwm_common.messages import MachineState

from .signals import PlantFeedback

DEBOUNCE_S = 0.1  # [s] implausible this long -> safe state
RECOVER_S = 1.0  # [s] plausible again this long -> the latch releases

# PlantFeedback attribute -> (MachineState field, sensor name in the fault catalogue, range)
# The ranges are physical: the engine cannot run backwards nor reach twice its rated speed
# (the limit is a factor of the controller's n_max), the machine's top speed is about 11 m/s.
ENGINE_SPEED_RANGE_FACTOR = 2.0  # [1] upper bound = this x n_max
VELOCITY_LIMIT = 20.0  # [m/s] |velocity| above this is implausible
DISPLACEMENT_MARGIN = 0.05  # [1] a displacement ratio beyond its stops by more is implausible
MONITORED: tuple[tuple[str, str], ...] = (
    ("engine_speed", "engine_speed"),  # (PlantFeedback attribute, catalogue sensor)
    ("velocity", "wheel_speed"),
    ("pump_ratio", "pump_displacement"),  # not checked when the state has no such field (None)
    ("motor_ratio", "motor_displacement"),
)


def sensor_ranges(n_max: float) -> dict[str, tuple[float, float]]:
    """The physical range of each monitored feedback attribute (n_max: rated speed [rad/s])."""
    m = DISPLACEMENT_MARGIN
    return {
        "engine_speed": (0.0, ENGINE_SPEED_RANGE_FACTOR * n_max),
        "velocity": (-VELOCITY_LIMIT, VELOCITY_LIMIT),
        "pump_ratio": (-1.0 - m, 1.0 + m),
        "motor_ratio": (0.0, 1.0 + m),
    }


def recovered(
    since: float | None, t: float, good: bool, recover_s: float
) -> tuple[bool, float | None]:
    """One step of a tripped monitor's latch (plausibility and stroke monitor): (released now,
    the time since which it has been good). It releases once good for ``recover_s``."""
    if not good:
        return False, None
    since = t if since is None else since
    if t - since >= recover_s - 1e-9:
        return True, None
    return False, since


class SensorReader:
    """MachineState -> the PlantFeedback the controller's sensors give under the active faults."""

    def __init__(self) -> None:
        self.faults = SensorFaults()
        self._faulty = False  # the last state had faults (a stuck value to forget)

    def feedback(self, state: Mapping[str, Any] | MachineState) -> PlantFeedback:
        """The feedback of ``state`` (a dict with MachineState's field names, or the message
        dataclass) as the sensors read it."""
        if isinstance(state, MachineState):
            state = state.__dict__
        text = str(state.get("active_faults", "") or "")
        if not text:
            if self._faulty:
                self.faults.apply("", state, 0)
                self._faulty = False
            return PlantFeedback.from_state(state)
        self._faulty = True
        tick = tick_of(state["sim_time"])
        readings, _status = self.faults.apply(text, state, tick)
        return PlantFeedback.from_state({**state, **readings})


@dataclass
class PlausibilityMonitor:
    """Debounced plausibility of the monitored sensors, latching the safe state."""

    ranges: dict[str, tuple[float, float]]
    debounce_s: float = DEBOUNCE_S
    recover_s: float = RECOVER_S
    trips: int = 0  # times the monitor tripped (counted, reported)
    tripped: bool = False
    reason: str = ""  # the sensor and why, while tripped
    _bad_since: dict[str, float] = field(default_factory=dict)
    _good_since: float | None = None
    _last_good: dict[str, float] = field(default_factory=dict)
    _t: float = -math.inf

    def reset(self) -> None:
        """The plant was reset: forget everything but the trip count."""
        self.tripped = False
        self.reason = ""
        self._bad_since.clear()
        self._good_since = None
        self._last_good.clear()
        self._t = -math.inf

    def check(self, t: float, fb: PlantFeedback) -> tuple[PlantFeedback | None, str]:
        """(feedback for the law, reason). The feedback is None for the safe output (tripped,
        or implausible with no plausible reading yet); reason names the tripped sensor."""
        if t < self._t:
            self.reset()
        self._t = t
        bad: list[str] = []
        subst: dict[str, float] = {}
        for attr, sensor in MONITORED:
            x = getattr(fb, attr)
            if x is None:  # not in the state
                continue
            lo, hi = self.ranges[attr]
            if math.isfinite(x) and lo <= x <= hi:
                self._bad_since.pop(attr, None)
                self._last_good[attr] = x
                continue
            since = self._bad_since.setdefault(attr, t)
            what = "no valid value" if not math.isfinite(x) else f"{x:g} outside [{lo:g}, {hi:g}]"
            bad.append(attr)
            if not self.tripped and t - since >= self.debounce_s - 1e-9:
                self.tripped = True
                self.trips += 1
                self.reason = f"{sensor} implausible ({what}) for {self.debounce_s:g} s"
            if attr in self._last_good:
                subst[attr] = self._last_good[attr]
        if self.tripped:
            released, self._good_since = recovered(self._good_since, t, not bad, self.recover_s)
            if released:
                self.tripped = False
                self.reason = ""
            if self.tripped:
                return None, self.reason
        if not bad:
            return fb, ""
        if len(subst) < len(bad):
            return None, ""
        subst_any: dict[str, Any] = subst  # only float fields (MONITORED)
        return replace(fb, **subst_any), ""
