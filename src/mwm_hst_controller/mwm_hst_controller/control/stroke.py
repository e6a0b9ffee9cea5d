"""The stroke monitor: does the pump (and the motor) follow its command?

Plain Python, no ROS import. Inside ``HstController.update``, every step:

1. The controller's own commanded currents of the last step give the displacement ratio they
   command, through the controller's characteristics (``output_stage.edc_ratio``: EDC 350..820
   mA -> 0..1 per direction; ``output_stage.d8_ratio``: D8 320..594 mA -> 1..min ratio). With
   the engine stalled the commanded pump ratio is 0 (no charge pressure: the servo springs
   centre the swashplate, as in the plant).
2. A model of each servo follows that command: a first-order lag with a rate limit, the very
   form of the plant's servo (``mwm_plant.physics.hst.servo``), with the lag and rate of the
   ``stroke.*`` parameters (default: the plant's ``actuators.*``; the model may be slower,
   never faster: ``params.BOUNDED_BY_FACTS`` / ``CAPPED_BY_FACTS``).
3. The measured ratios (``PlantFeedback.pump_ratio`` / ``motor_ratio``: what the sensors read,
   through ``SensorReader``, so sensor faults apply) are compared with the model:

   * pump: ``|measured - model| > stroke.band`` (both ways: a swashplate at full stroke
     commanded to neutral, or one staying at neutral commanded to full stroke);
   * motor: ``measured < model - stroke.band`` only (the motor at a SMALLER displacement than
     commanded: faster than asked and with less braking torque). The other way is the motor's
     own pressure override (PCOR raises the displacement above the command under high
     pressure) and the fail-safe side; it is not a fault.

   Outside for ``stroke.debounce_s`` or longer: the monitor trips, the controller goes to its
   safe state (as the plausibility monitor's: pump solenoids 0 mA, D8 0 mA, hold brakes, park
   brake applied, engine to idle), latched until both units have followed the (safe) command
   for ``sensors.RECOVER_S`` with the engine running (a stalled engine centres the swashplate
   whatever the coils do: it proves nothing), or the plant was reset (machine time going
   backwards). The
   reason: ``"pump commanded 0.10, measured 1.00 for 0.2 s"``.

A sensor without a valid value is the plausibility monitor's (``sensors.MONITORED``): it hands
the last plausible reading on while it debounces, and trips itself after that. A state without
the displacement fields (``None``) is not checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .output_stage import d8_ratio, edc_ratio
from .params import D8Params, EdcParams, StrokeParams
from .sensors import RECOVER_S, recovered
from .signals import PlantFeedback

MAX_STEP_S = 0.1  # [s] a longer gap between two steps advances the model by this much only


def servo_step(z: float, target: float, tau: float, rate: float, dt: float) -> float:
    """One step of a first-order lag ``tau`` [s] with a rate limit ``rate`` [1/s] over ``dt``."""
    dz = (target - z) * (1.0 - math.exp(-dt / tau))
    lim = rate * dt
    return z + max(-lim, min(lim, dz))


@dataclass
class _Unit:
    """One displacement unit: its commanded ratio, the model and the deviation timer."""

    name: str
    tau: float
    rate: float
    one_sided: bool  # True: only measured BELOW the model is a deviation
    target: float | None = None  # commanded ratio of the last step
    model: float | None = None
    bad_since: float | None = None

    def deviates(self, measured: float, band: float) -> bool:
        assert self.model is not None
        d = measured - self.model
        return d < -band if self.one_sided else abs(d) > band


@dataclass
class StrokeMonitor:
    """Debounced check of the measured displacements against the servo models, latching."""

    params: StrokeParams
    edc: EdcParams
    d8: D8Params
    recover_s: float = RECOVER_S
    trips: int = 0  # times the monitor tripped (counted, reported)
    tripped: bool = False
    reason: str = ""  # "pump commanded 0.10, measured 1.00 for 0.2 s" while tripped
    max_deviation: dict[str, float] = field(default_factory=dict)  # [1] largest seen, per unit
    _units: tuple[_Unit, _Unit] = field(init=False)
    _t: float = -math.inf
    _good_since: float | None = None

    def __post_init__(self) -> None:
        self.set_params(self.params, self.edc, self.d8)

    def set_params(self, params: StrokeParams, edc: EdcParams, d8: D8Params) -> None:
        """New parameters (at run time too): the models keep their state."""
        self.params, self.edc, self.d8 = params, edc, d8
        old = getattr(self, "_units", None)
        self._units = (
            _Unit("pump", params.pump_time_constant_s, params.pump_rate_limit_per_s, False),
            _Unit("motor", params.motor_time_constant_s, params.motor_rate_limit_per_s, True),
        )
        if old is not None:
            for new, o in zip(self._units, old, strict=True):
                new.target, new.model, new.bad_since = o.target, o.model, o.bad_since

    def reset(self) -> None:
        """The plant was reset: forget the models and the latch, keep the trip count."""
        self.tripped = False
        self.reason = ""
        self._good_since = None
        self._t = -math.inf
        for u in self._units:
            u.target = u.model = u.bad_since = None

    def forget(self) -> None:
        """No state for a while (stale): the servos did what they did; start the models again
        from the next reading (the latch and the count stay)."""
        self._t = -math.inf
        for u in self._units:
            u.target = u.model = u.bad_since = None

    def commanded(self, current_a: float, current_b: float, current_motor: float) -> None:
        """The currents commanded in this step (they act until the next)."""
        pump, motor = self._units
        pump.target = edc_ratio(current_a, current_b, self.edc)
        motor.target = d8_ratio(current_motor, self.d8)

    def check(self, t: float, fb: PlantFeedback) -> str:
        """Advance the models to ``t``, compare ``fb`` (the plausibility-checked feedback; its
        ``pump_ratio`` / ``motor_ratio`` None: not measured, the model only advances); the
        reason while tripped ('' = follows)."""
        if t < self._t:
            self.reset()
        dt = min(t - self._t, MAX_STEP_S) if math.isfinite(self._t) else 0.0
        self._t = t
        band, deb = self.params.band, self.params.debounce_s
        all_good = True
        for u, measured in zip(self._units, (fb.pump_ratio, fb.motor_ratio), strict=True):
            valid = measured is not None and math.isfinite(measured)
            if u.model is None or u.target is None:  # the first state: start where it is
                u.model = measured if valid else None
                all_good = all_good and valid
                continue
            target = 0.0 if (u.name == "pump" and fb.engine_stalled) else u.target
            u.model = servo_step(u.model, target, u.tau, u.rate, dt)
            if measured is None or not valid:  # not measured: nothing to compare, no recovery
                u.bad_since = None
                all_good = False
                continue
            dev = measured - u.model
            self.max_deviation[u.name] = max(self.max_deviation.get(u.name, 0.0), abs(dev))
            if not u.deviates(measured, band):
                u.bad_since = None
                continue
            all_good = False
            if u.bad_since is None:
                u.bad_since = t
            if not self.tripped and t - u.bad_since >= deb - 1e-9:
                self.tripped = True
                self.trips += 1
                self.reason = (
                    f"{u.name} commanded {target:.2f}, measured {measured:.2f} for {deb:g} s"
                )
        if self.tripped:
            good = all_good and not fb.engine_stalled  # stalled: centred whatever the coils do
            released, self._good_since = recovered(self._good_since, t, good, self.recover_s)
            if released:
                self.tripped = False
                self.reason = ""
        return self.reason
