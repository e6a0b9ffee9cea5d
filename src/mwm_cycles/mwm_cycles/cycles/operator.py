"""The operator model and the scenario driver: (scenario, machine state, time) -> (cab inputs,
work environment). The one function that both the offline runner and the live driver node call.

The operator is a human model. It sees only what a driver sees (:class:`OperatorView`): the
tachometer (engine speed), the speedometer (vehicle speed), where it is along the route (the
marks on the ground: path length driven), the gear indicator and the engine warning lamp. It
knows nothing of pressures, displacements or the controller's characteristics; its only
knowledge of the machine is the lever scale it has learnt (lever 0 = idle, lever 1 = rated
speed: ``operator.idle_rpm``/``max_rpm``).

What it does, per 10 ms tick:

* **Lever** (accelerator pedal in the normal mode, joystick in the optimal mode): moves towards
  the segment's demand at a finite rate (full travel in ``ramp_s``); the demand is the segment's
  ``pedal``, or the lever position that its scale gives for ``engine_speed_rpm``. With
  ``tachometer_trim`` the operator slowly trims the lever until the tachometer shows the demand.
* **Stopping at a mark**: a target speed over the distance left, ``v_t = sqrt(v_a^2 +
  2 a_c (d - d_a))`` (comfortable deceleration ``a_c``, final approach at creep speed ``v_a``
  over the last ``d_a`` metres), tracked by easing the lever (rate proportional to the speed
  excess) and by the brake pedal when the speed is above the target; full brake within
  ``stop_tolerance_m`` of the mark or past it. The segment's stop is done when the machine has
  stood still for 0.3 s; the operator then holds the brake for ``dwell_s``.
* **Stopping after a duration**: the same, with the target falling at ``a_c`` over time.
* **Direction**: a different direction is engaged only at standstill (the operator stops first
  if need be) and after ``reverse_pause_s``.
* **Gear**: normal mode, the operator shifts with the gear buttons: ``gear: 1|2`` is shifted
  ``shift_at_s`` after the segment start; ``gear: auto`` means the operator shifts up
  ``shift_at_s`` after starting off (the thesis' Mode A driver: "in the 4th second") and back to
  first at standstill. Optimal mode: ``auto`` is the controller's automatic shift (work mode
  off); ``1``/``2`` switch the work mode on (blocks the automatic shift) and use the buttons.

Work events (loading force, payload) are evaluated at the *route position*: path driven within
the current segment added to the segment's start; when a stop at a mark is done, the route
position is set to the mark itself, so a machine standing 0.2 m short of the heap has loaded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mwm_common.messages import OperatorInput, WorkEnvironment

from .scenario import OperatorSettings, Scenario, Segment

DRIVE_MODE_CODES = {
    "normal": OperatorInput.DRIVE_MODE_NORMAL,
    "optimal": OperatorInput.DRIVE_MODE_OPTIMAL,
}
STANDSTILL_HOLD_S = 0.3  # standing this long counts as stopped
SHIFT_RETRY_S = 2.0  # a refused shift is requested again after this


@dataclass(frozen=True)
class OperatorView:
    """What the operator sees of the machine (a subset of MachineState)."""

    engine_speed: float  # [rad/s] tachometer
    velocity: float  # [m/s] speedometer, forward positive
    distance: float  # [m] path driven (the marks along the route)
    gear: int  # gear indicator (0 while shifting)
    engine_stalled: bool  # warning lamp

    @classmethod
    def from_state(cls, st: Mapping[str, Any]) -> OperatorView:
        return cls(
            engine_speed=float(st["engine_speed"]),
            velocity=float(st["velocity"]),
            distance=float(st["distance"]),
            gear=int(st["gear"]),
            engine_stalled=bool(st["engine_stalled"]),
        )


OperatorInputData = OperatorInput
"""The cab inputs: ``mwm_interfaces/OperatorInput`` (the message dataclass)."""

EnvironmentData = WorkEnvironment
"""The work environment: ``mwm_interfaces/WorkEnvironment`` (``Plant.set_environment``
keywords: ``as_dict(stamp=False)``)."""


@dataclass(frozen=True)
class StopRecord:
    segment: int
    mark_m: float  # route position of the mark
    stopped_at_m: float  # route position where the machine came to rest
    t: float  # [s] since the scenario start

    @property
    def error_m(self) -> float:
        return self.stopped_at_m - self.mark_m


@dataclass(frozen=True)
class DriverStep:
    """One tick of the scenario driver."""

    op: OperatorInputData
    env: EnvironmentData
    t: float  # [s] since the scenario start
    route_s: float  # [m] route position
    segment: int  # index of the active segment (len(segments) when done)
    phase: str  # drive | stop | dwell | wait | done
    target_speed: float  # [m/s] the operator's target speed (inf: none)
    done: bool
    status: str  # running | completed | failed: <reason>


def _lever_for_rpm(rpm: float, s: OperatorSettings) -> float:
    return min(max((rpm - s.idle_rpm) / (s.max_rpm - s.idle_rpm), 0.0), 1.0)


@dataclass
class _Progress:
    seg: int = 0
    seg_t0: float = 0.0  # time the segment started
    seg_d0: float = 0.0  # plant distance at the segment start
    seg_s0: float = 0.0  # route position at the segment start
    phase: str = "drive"
    stop_t0: float = 0.0  # start of the duration stop
    stop_v0: float = 0.0
    still_since: float | None = None
    dwell_until: float = 0.0
    stopped_s: float = 0.0  # route position while dwelling (the mark)


@dataclass
class _Hands:
    """The operator's controls and memory."""

    direction: int = 0
    lever: float = 0.0
    trim: float = 0.0
    brake: float = 0.0
    lever_v: float = 1.0  # speed-tracking limit of the lever
    reverse_wait_since: float | None = None
    moving_since: float | None = None  # start of the current drive from standstill
    button_until: float = -math.inf
    button: str = ""
    last_shift_t: float = -math.inf
    shifted_in_segment: bool = False
    first: bool = True


@dataclass
class ScenarioDriver:
    """Drives a :class:`Scenario`: ``step(t, state)`` once per tick (100 Hz) gives the cab inputs
    and the work environment for that state. Stateful; one instance per run."""

    scenario: Scenario
    dt: float = 0.01
    stops: list[StopRecord] = field(default_factory=list)
    t0: float | None = None
    d0: float = 0.0
    _p: _Progress = field(default_factory=_Progress)
    _h: _Hands = field(default_factory=_Hands)
    _last: DriverStep | None = None
    _t_prev: float | None = None
    status: str = "running"

    @property
    def settings(self) -> OperatorSettings:
        return self.scenario.operator

    @property
    def mode(self) -> int:
        return DRIVE_MODE_CODES[self.scenario.drive_mode]

    @property
    def done(self) -> bool:
        return self.status != "running"

    # -- the environment ------------------------------------------------------------------------

    def environment(self, seg: Segment, route_s: float, t: float) -> EnvironmentData:
        force = 0.0
        payload = 0.0
        for ev in self.scenario.events:
            if ev.active(route_s, t):
                force += ev.loading_force_n
                payload += ev.payload_kg
        return EnvironmentData(
            slope=seg.slope_rad,
            surface=seg.surface,
            rolling_resistance=seg.rolling_resistance,
            loading_force=force,
            payload_mass=payload,
        )

    def final_input(self) -> OperatorInputData:
        """Neutral, lever released, brake pedal down: what the driver leaves at the end."""
        return OperatorInputData(drive_mode=self.mode, direction=0, brake_pedal=1.0)

    # -- one tick -------------------------------------------------------------------------------

    def step(self, t_abs: float, state: Mapping[str, Any]) -> DriverStep:
        view = OperatorView.from_state(state)
        if self.t0 is None:
            self.t0 = t_abs
            self.d0 = view.distance
            self._p.seg_d0 = view.distance
        t = t_abs - self.t0
        # the integrators use the machine time since the last step (nominally 1/rate)
        if self._t_prev is not None and 0.0 < t - self._t_prev <= 0.1:
            self.dt = t - self._t_prev
        self._t_prev = t
        segs = self.scenario.segments
        if self.done:
            return self._finished(t, view)
        if view.engine_stalled:
            self.status = f"failed: engine stalled at t = {t:.2f} s"
            return self._finished(t, view)
        if t > self.scenario.time_limit_s:
            self.status = f"failed: time limit {self.scenario.time_limit_s:g} s reached"
            return self._finished(t, view)

        p = self._p
        # segment transitions (possibly several in one tick for zero-length work)
        for _ in range(len(segs) + 1):
            if not self._advance_segment(t, view):
                break
        if p.seg >= len(segs):
            self.status = "completed"
            return self._finished(t, view)
        seg = segs[p.seg]
        route_s = self._route_s(view)
        op, target = self._drive(t, view, seg, route_s)
        env = self.environment(seg, route_s, t)
        self._last = DriverStep(op, env, t, route_s, p.seg, p.phase, target, False, self.status)
        return self._last

    def _finished(self, t: float, view: OperatorView) -> DriverStep:
        segs = self.scenario.segments
        seg = segs[min(self._p.seg, len(segs) - 1)]
        route_s = self._route_s(view) if self._p.phase != "dwell" else self._p.stopped_s
        env = self.environment(seg, route_s, t)
        self._p.phase = "done"
        return DriverStep(
            self.final_input(), env, t, route_s, len(segs), "done", 0.0, True, self.status
        )

    def _route_s(self, view: OperatorView) -> float:
        p = self._p
        if p.phase == "dwell":
            return p.stopped_s
        return p.seg_s0 + (view.distance - p.seg_d0)

    def _next_segment(self, t: float, view: OperatorView, s0: float) -> None:
        p = self._p
        p.seg += 1
        p.seg_t0 = t
        p.seg_d0 = view.distance
        p.seg_s0 = s0
        p.phase = "drive"
        p.still_since = None
        self._h.shifted_in_segment = False

    def _advance_segment(self, t: float, view: OperatorView) -> bool:
        """Segment bookkeeping; True when the segment changed (check again)."""
        p = self._p
        segs = self.scenario.segments
        if p.seg >= len(segs):
            return False
        seg = segs[p.seg]
        s = self.settings
        standing = abs(view.velocity) < s.standstill_speed_m_s
        if p.phase in ("drive", "stop"):
            if standing:
                p.still_since = t if p.still_since is None else p.still_since
            else:
                p.still_since = None
        if p.phase == "dwell":
            if t >= p.dwell_until:
                self._next_segment(t, view, p.stopped_s)
                return True
            return False
        route_s = self._route_s(view)
        if seg.length_m is not None:
            mark = p.seg_s0 + seg.length_m
            if not seg.stop:
                if route_s >= mark:
                    # carry the overshoot of this tick into the next segment
                    self._next_segment(t, view, mark)
                    p.seg_d0 = view.distance - (route_s - mark)
                    return True
                return False
            if p.phase == "drive" and mark - route_s < s.approach_distance_m + 1e-9:
                p.phase = "stop"
            stood = p.still_since is not None and t - p.still_since >= STANDSTILL_HOLD_S
            if stood and (mark - route_s) <= s.stop_tolerance_m + 0.05:
                self.stops.append(StopRecord(seg.index, mark, route_s, t))
                self._begin_dwell(t, view, seg, mark)
                return p.seg != seg.index
            return False
        # duration segment
        assert seg.duration_s is not None
        elapsed = t - p.seg_t0
        if p.phase == "drive" and elapsed >= seg.duration_s - 1e-9:
            if not seg.stop:
                self._next_segment(t, view, route_s)
                return True
            p.phase = "stop"
            p.stop_t0 = t
            p.stop_v0 = abs(view.velocity)
        if p.phase == "stop":
            stood = p.still_since is not None and t - p.still_since >= STANDSTILL_HOLD_S
            if stood and (abs(view.velocity) < s.standstill_speed_m_s):
                self._begin_dwell(t, view, seg, route_s)
                return p.seg != seg.index
        return False

    def _begin_dwell(self, t: float, view: OperatorView, seg: Segment, s_at: float) -> None:
        p = self._p
        p.stopped_s = s_at
        if seg.dwell_s > 0.0:
            p.phase = "dwell"
            p.dwell_until = t + seg.dwell_s
        else:
            self._next_segment(t, view, s_at)

    # -- the hands ------------------------------------------------------------------------------

    def _target_speed(self, t: float, seg: Segment, route_s: float) -> float:
        p, s = self._p, self.settings
        if p.phase == "dwell":
            return 0.0
        if seg.length_m is not None and seg.stop:
            d = p.seg_s0 + seg.length_m - route_s
            if d <= s.stop_tolerance_m:
                return 0.0
            if d <= s.approach_distance_m:
                return s.approach_speed_m_s
            return math.sqrt(
                s.approach_speed_m_s**2 + 2.0 * s.comfort_decel_m_s2 * (d - s.approach_distance_m)
            )
        if p.phase == "stop":
            return max(p.stop_v0 - s.comfort_decel_m_s2 * (t - p.stop_t0), 0.0)
        return math.inf

    def _drive(
        self, t: float, view: OperatorView, seg: Segment, route_s: float
    ) -> tuple[OperatorInputData, float]:
        s, h, p = self.settings, self._h, self._p
        dt = self.dt
        v_dir = view.velocity * (h.direction if h.direction != 0 else 1)
        speed = abs(view.velocity)
        standing = speed < s.standstill_speed_m_s
        v_t = self._target_speed(t, seg, route_s)

        # direction: change only at standstill, after a pause
        want_dir = seg.direction
        hold_for_direction = False
        if want_dir != h.direction:
            if h.direction == 0 or want_dir == 0:
                h.direction = want_dir
            elif standing:
                if h.reverse_wait_since is None:
                    h.reverse_wait_since = t
                if t - h.reverse_wait_since >= s.reverse_pause_s:
                    h.direction = want_dir
                    h.reverse_wait_since = None
                else:
                    hold_for_direction = True
            else:
                hold_for_direction = True
                v_t = 0.0
        else:
            h.reverse_wait_since = None

        # lever demand
        if seg.lever is not None:
            demand = seg.lever
        elif seg.engine_speed_rpm is not None:
            demand = _lever_for_rpm(seg.engine_speed_rpm, s)
        else:
            demand = 0.0
        if (
            s.tachometer_trim
            and seg.engine_speed_rpm is not None
            and math.isinf(v_t)
            and not standing
        ):
            rpm = view.engine_speed * 30.0 / math.pi
            err = (seg.engine_speed_rpm - rpm) / (s.max_rpm - s.idle_rpm)
            h.trim += max(min(err, s.trim_rate_per_s), -s.trim_rate_per_s) * dt
            h.trim = max(min(h.trim, 0.25), -0.25)
        demand = max(min(demand + (h.trim if s.tachometer_trim else 0.0), 1.0), 0.0)

        ramp = seg.ramp_s if seg.ramp_s is not None else s.ramp_s
        rate = 1.0 / ramp if ramp > 0.0 else math.inf
        brake = seg.brake
        if p.phase == "dwell" or hold_for_direction or h.direction == 0 and seg.direction != 0:
            target_lever = 0.0
            h.lever_v = 0.0
            brake = max(brake, 1.0 if standing or p.phase == "dwell" else 0.0)
            if hold_for_direction and not standing:
                brake = max(brake, min(s.brake_gain * speed, 1.0))
        elif math.isinf(v_t):
            h.lever_v = min(h.lever_v + rate * dt, demand) if h.lever_v < demand else demand
            target_lever = h.lever_v
        elif v_t <= 0.0:
            h.lever_v = 0.0
            target_lever = 0.0
            brake = 1.0
        else:
            err = v_dir - v_t  # > 0: too fast
            step = -s.lever_gain * err * dt
            h.lever_v = min(max(h.lever_v + max(min(step, rate * dt), -rate * dt), 0.0), demand)
            target_lever = h.lever_v
            if err > s.brake_threshold_m_s:
                brake = max(brake, min(s.brake_gain * (err - s.brake_threshold_m_s), 1.0))
        # the lever moves at the ramp rate
        if target_lever > h.lever:
            h.lever = min(h.lever + rate * dt, target_lever)
        else:
            h.lever = max(h.lever - rate * dt, target_lever)
        if brake >= 0.3:
            h.lever = min(h.lever, target_lever)
        lever = h.lever
        # the foot on the brake pedal: first order (a full brake or release is immediate)
        if brake >= 1.0 or brake <= 0.0:
            h.brake = brake
        else:
            h.brake += (brake - h.brake) * min(dt / s.brake_time_constant_s, 1.0)
        brake = h.brake

        # start of a drive from standstill (for the normal-mode automatic upshift)
        if standing and lever <= 0.01:
            h.moving_since = None
        elif h.moving_since is None and lever > 0.01:
            h.moving_since = t

        gear_up, gear_down, work_mode = self._gear(t, view, seg, standing)
        mode = self.mode
        op = OperatorInputData(
            drive_mode=mode,
            work_mode=work_mode,
            direction=h.direction,
            accelerator_pedal=lever if mode == 0 else 0.0,
            joystick=lever if mode == 1 else 0.0,
            brake_pedal=min(max(brake, 0.0), 1.0),
            gear_up=gear_up,
            gear_down=gear_down,
        )
        return op, v_t

    def _gear(
        self, t: float, view: OperatorView, seg: Segment, standing: bool
    ) -> tuple[bool, bool, bool]:
        """(gear_up, gear_down, work_mode) of the gear buttons."""
        s, h, p = self.settings, self._h, self._p
        if t < h.button_until:
            return h.button == "up", h.button == "down", self._work_mode(seg)
        if self.mode == 1 and seg.gear == "auto":
            return False, False, False
        want = 0
        if seg.gear == "auto":  # normal mode: the operator is the automatic
            driving = h.moving_since is not None and t - h.moving_since >= seg.shift_at_s
            if driving and p.phase == "drive":
                want = 2
            elif standing and p.phase in ("dwell", "stop", "wait"):
                want = 1
            elif standing and h.moving_since is None:
                want = 1
        elif t - p.seg_t0 >= seg.shift_at_s:
            want = int(seg.gear)
        if want and view.gear in (1, 2) and view.gear != want:
            if t - h.last_shift_t >= SHIFT_RETRY_S:
                h.button = "up" if want > view.gear else "down"
                h.button_until = t + s.shift_pulse_s
                h.last_shift_t = t
                return h.button == "up", h.button == "down", self._work_mode(seg)
        # released buttons: at least one pulse length between two presses
        return False, False, self._work_mode(seg)

    def _work_mode(self, seg: Segment) -> bool:
        return self.mode == 1 and seg.gear != "auto"


def make_driver(scenario: Scenario, dt: float = 0.01) -> Any:
    """The driver of a scenario: a :class:`~.replay.ReplayDriver` for a ``replay:`` scenario,
    else the operator model (:class:`ScenarioDriver`). Both have ``step``/``status``/``stops``."""
    if scenario.replay is not None:
        from .replay import ReplayDriver

        return ReplayDriver(scenario, dt=dt)
    return ScenarioDriver(scenario, dt=dt)
