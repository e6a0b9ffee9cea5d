"""The lockstep contract as plain-Python state machines (no ROS import).

In lockstep the plant holds the clock. For k = 0, 1, ... it publishes ``/clock`` = t_k and
``machine_state`` stamped t_k; the driver answers with ``work_environment`` and
``operator_input`` stamped t_k, the controller with ``actuator_command`` stamped t_k; the plant
applies them and advances one tick. A lost message is asked for again (the plant publishes state
t_k again) and every node answers a repeated stamp with its cached answer. The offline runner
(``mwm-sim``) performs the same steps with the same floats, so that a live run equals the
offline one bit for bit. The pieces, each used by the nodes and the runner alike:

- time: :func:`tick_ns` (the integer nanoseconds the plant stamps tick k with),
  :func:`stamp_ns` / :func:`ns_to_sec_nsec` (a ROS stamp and back), :func:`ns_to_seconds`,
  :func:`stamp_seconds` and :func:`tick_time` (the float seconds every node computes from a
  stamp: ``ns * 1e-9``, not ``k * dt``);
- :class:`Responder`: the subscriber side (controller, driver): inputs of one stamp paired,
  one answer computed per stamp and cached, a repeated stamp answered from the cache, machine
  time going backwards (the plant restarted or was reset) detected and the caches cleared;
- :class:`PlantClock`: the plant side: wait for the graph, publish t_k, wait for the command
  (and the environment), ask again after ``retry_s``, go on without after ``timeout_s``,
  advance, stop after a duration; ``now`` is injected;
- :class:`Watchdog`: no valid command for ``timeout_s`` (wall time in real time, machine time in
  lockstep).
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

NS_PER_S = 1_000_000_000
TICK_S = 0.01  # the lockstep tick [s] (plant_node's default rate_hz 100; the runner's DT)
KEEP_NS = 50_000_000  # a Responder keeps the inputs and answers of the last 50 ms
TOLERANCE_S = 1e-9  # machine times are sums of ticks: 10 x 0.01 s must reach 0.1 s


class Stamp(Protocol):
    """What a ROS ``builtin_interfaces/Time`` has (and rosbags' decoded one)."""

    sec: int
    nanosec: int


# ---------------------------------------------------------------------------------- time


def stamp_ns(sec: int, nanosec: int) -> int:
    """A ROS time stamp (sec, nanosec) as integer nanoseconds."""
    return int(sec) * NS_PER_S + int(nanosec)


def ns_of(stamp: Stamp) -> int:
    """``stamp_ns`` of a stamp object (``msg.header.stamp``)."""
    return stamp_ns(stamp.sec, stamp.nanosec)


def ns_to_sec_nsec(ns: int) -> tuple[int, int]:
    """Integer nanoseconds (>= 0) as the (sec, nanosec) of a ROS time stamp."""
    if ns < 0:
        raise ValueError(f"a time stamp cannot be negative: {ns} ns")
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return sec, nanosec


def ns_to_seconds(ns: int) -> float:
    """The float seconds of a stamp, as every node computes them: ``ns * 1e-9``."""
    return ns * 1e-9


def stamp_seconds(sec: int, nanosec: int) -> float:
    """A ROS time stamp in float seconds (``ns_to_seconds(stamp_ns(sec, nanosec))``)."""
    return ns_to_seconds(stamp_ns(sec, nanosec))


def tick_ns(k: int, dt: float = TICK_S) -> int:
    """The stamp of tick k [ns]: ``round(k * dt * 1e9)`` (the plant's arithmetic)."""
    return round(k * dt * 1e9)


def tick_time(k: int, dt: float = TICK_S) -> float:
    """Machine time of tick k [s] as the lockstep graph sees it: the stamp of tick k turned
    into seconds by a subscriber. The offline runner passes these very floats to the controller
    and the driver (not ``k * dt``, which differs in the last bit for some k)."""
    return ns_to_seconds(tick_ns(k, dt))


# ---------------------------------------------------------------------------------- watchdog


class Watchdog:
    """No valid command for ``timeout_s`` -> expired, in whatever time it is given (wall time in
    real time, machine time in lockstep). It starts expired (nothing received yet).

    ``feed(t)`` books a valid command at t; ``due(t)`` tells that it is active and
    ``t - t_last >= timeout_s - 1e-9``; ``expire()`` puts it in the expired state (counted in
    ``expiries`` when it was active)."""

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = float(timeout_s)
        self.last = -math.inf
        self.expired = True
        self.expiries = 0

    def feed(self, t: float) -> bool:
        """A valid command at t. True when it releases an expired watchdog."""
        released = self.expired
        self.last = float(t)
        self.expired = False
        return released

    def due(self, t: float) -> bool:
        """True when the watchdog is active and no command came for ``timeout_s`` at t."""
        return not self.expired and t - self.last >= self.timeout_s - TOLERANCE_S

    def expire(self) -> bool:
        """Into the expired (safe) state. True when it was active (an expiry, counted)."""
        if self.expired:
            return False
        self.expired = True
        self.expiries += 1
        return True


# ---------------------------------------------------------------------------------- responder

A = TypeVar("A")


class Responder(Generic[A]):
    """The subscriber side of the lockstep: one answer per stamp, computed once, cached.

    ``inputs`` names what is paired by stamp; the first is the trigger (the machine state:
    its stamp is the machine time). ``required`` (default: all) must all have arrived for a stamp
    before ``compute(key, inputs)`` runs; the other inputs are passed when present. ``offer(name,
    key, value)`` returns what to publish: the new answer, the cached one for a repeated trigger
    stamp, or None (waiting, or an input for a stamp already answered). ``compute`` may return
    None: nothing is cached and the next offer of that stamp computes again.

    A trigger stamp below the last one means the machine time went backwards (the plant
    restarted or was reset): the cached answers and triggers are dropped, and the other inputs
    newer than the new stamp (the old run's; one of the new run may have come first), before
    ``on_backwards(last, key)`` is called; when it returns False the new stamp is not answered.
    Inputs and answers more than ``keep_ns`` older than the last answer are pruned.
    """

    def __init__(
        self,
        inputs: Sequence[str],
        compute: Callable[[int, dict[str, Any]], A | None],
        *,
        required: Sequence[str] | None = None,
        on_backwards: Callable[[int, int], bool] | None = None,
        keep_ns: int = KEEP_NS,
    ) -> None:
        if not inputs:
            raise ValueError("a Responder needs at least one input")
        self.trigger = inputs[0]
        self.required = tuple(inputs if required is None else required)
        if self.trigger not in self.required or not set(self.required) <= set(inputs):
            raise ValueError("required inputs must include the trigger and be among the inputs")
        self._compute = compute
        self._on_backwards = on_backwards
        self.keep_ns = keep_ns
        self._inputs: dict[str, dict[int, Any]] = {name: {} for name in inputs}
        self._answers: dict[int, A] = {}
        self.last_key: int | None = None  # the latest trigger stamp [ns]
        self.computed = 0  # answers computed
        self.repeats = 0  # trigger stamps answered from the cache
        self.resets = 0  # machine time went backwards

    def offer(self, name: str, key: int, value: Any) -> A | None:
        """One input ``name`` stamped ``key`` [ns]; returns the answer to publish or None."""
        if name not in self._inputs:
            raise KeyError(f"unknown input {name!r}; known: {', '.join(self._inputs)}")
        if name == self.trigger:
            last = self.last_key
            self.last_key = key
            if last is not None and key < last:
                self.resets += 1
                self._forget_after(key)
                if self._on_backwards is not None and not self._on_backwards(last, key):
                    return None
            cached = self._answers.get(key)
            if cached is not None:
                self.repeats += 1
                return cached
        self._inputs[name][key] = value
        return self._try(key)

    def cached(self, key: int) -> A | None:
        return self._answers.get(key)

    def _try(self, key: int) -> A | None:
        if key in self._answers:
            return None
        inputs = {name: d[key] for name, d in self._inputs.items() if key in d}
        if any(name not in inputs for name in self.required):
            return None
        answer = self._compute(key, inputs)
        if answer is None:
            return None
        self._answers[key] = answer
        self.computed += 1
        oldest = key - self.keep_ns
        for d in (*self._inputs.values(), self._answers):
            for k in [k for k in d if k < oldest]:
                del d[k]
        return answer

    def _forget_after(self, key: int) -> None:
        self._answers.clear()
        self._inputs[self.trigger].clear()
        for d in self._inputs.values():
            for k in [k for k in d if k > key]:
                del d[k]


# ---------------------------------------------------------------------------------- plant clock

C = TypeVar("C")
E = TypeVar("E")


class Publish(enum.Enum):
    """Publish /clock = t_k and machine_state(t_k): the first time, or asking again."""

    START = "start"
    RETRY = "retry"


@dataclass(frozen=True)
class Advance(Generic[C, E]):
    """Tick k is over: apply ``environment`` (when not None), then ``command`` (when not None),
    advance the plant one tick from ``t`` = k * dt, publish t_{k+1}; with ``done`` stop after
    that publication. ``forced``: the tick's answers did not come within the timeout."""

    k: int
    t: float
    command: C | None
    environment: E | None
    forced: bool
    done: bool


class PlantClock(Generic[C, E]):
    """The plant side of the lockstep, with an injected ``now`` (wall seconds) and ``ready``
    (the graph is connected: enough subscribers and a command publisher).

    ``poll()`` (a 10 ms timer) returns ``Publish.START`` once ``ready()`` (t = 0),
    ``Publish.RETRY`` when no publication for more than ``retry_s``, an ``Advance`` (forced,
    counted in ``timeouts``) when the tick waited more than ``timeout_s``; ``command(key, c)``
    and ``environment(key, e)`` return the ``Advance`` they complete. A command counts only with
    the stamp t_k; an environment with t_k completes the tick, one stamped later is kept (the
    latest) for its tick. With ``wait_environment`` a tick needs both; without, the command.
    After ``duration_s`` (> 0) of machine time the last ``Advance`` has ``done`` and the clock
    stops. ``restart()``: back to k = 0, waiting for the graph (the plant was reset).
    """

    def __init__(
        self,
        dt: float,
        *,
        retry_s: float,
        timeout_s: float,
        wait_environment: bool = False,
        duration_s: float = 0.0,
        now: Callable[[], float] = time.monotonic,
        ready: Callable[[], bool] = lambda: True,
    ) -> None:
        self.dt = float(dt)
        self.retry_s = float(retry_s)
        self.timeout_s = float(timeout_s)
        self.wait_environment = bool(wait_environment)
        self.duration_s = float(duration_s)
        self._now = now
        self._ready = ready
        self.k = 0
        self.started = False
        self.done = False
        self.timeouts = 0
        self.retries = 0
        self._pending_cmd: C | None = None
        self._pending_env: tuple[int, E] | None = None
        self._wait_since = 0.0
        self._last_publish = 0.0

    @property
    def t_ns(self) -> int:
        """The stamp of the current tick [ns]."""
        return tick_ns(self.k, self.dt)

    @property
    def t(self) -> float:
        """Machine time of the current tick [s] as the plant counts it: k * dt."""
        return self.k * self.dt

    def poll(self) -> Publish | Advance[C, E] | None:
        if self.done:
            return None
        now = self._now()
        if not self.started:
            if not self._ready():
                return None
            self.started = True
            self._wait_since = self._last_publish = now
            return Publish.START
        if now - self._wait_since > self.timeout_s:
            self.timeouts += 1
            return self._advance(forced=True)
        if now - self._last_publish > self.retry_s:
            self._last_publish = now
            self.retries += 1
            return Publish.RETRY
        return None

    def command(self, key: int, cmd: C) -> Advance[C, E] | None:
        if not self.started or self.done or key != self.t_ns:
            return None  # the answer to another tick (a duplicate or a late one)
        self._pending_cmd = cmd
        return self._try()

    def environment(self, key: int, env: E) -> Advance[C, E] | None:
        if not self.started or self.done:
            return None
        if key == self.t_ns:
            self._pending_env = (key, env)
            return self._try()
        if key > self.t_ns:  # ahead of the tick: applied when its tick comes
            self._pending_env = (key, env)
        return None

    def restart(self) -> None:
        self.k = 0
        self.started = False
        self.done = False
        self._pending_cmd = None
        self._pending_env = None

    def _try(self) -> Advance[C, E] | None:
        if self._pending_cmd is None:
            return None
        env = self._pending_env
        if self.wait_environment and (env is None or env[0] != self.t_ns):
            return None
        return self._advance(forced=False)

    def _advance(self, forced: bool) -> Advance[C, E]:
        env: E | None = None
        if self._pending_env is not None and self._pending_env[0] <= self.t_ns:
            env = self._pending_env[1]
            self._pending_env = None
        cmd, self._pending_cmd = self._pending_cmd, None
        k, t = self.k, self.t
        self.k += 1
        self.done = self.duration_s > 0.0 and self.t >= self.duration_s - TOLERANCE_S
        self._wait_since = self._last_publish = self._now()
        return Advance(k, t, cmd, env, forced, self.done)
