"""The real-time loop's parts: absolute deadlines, GC out of the loop, CPU affinity and priority.

Plain Python (no ROS import); clocks and system calls are injected, so every rule is tested
without timing.

- :class:`Deadlines`: tick k is due at ``t0 + k * period`` on CLOCK_MONOTONIC, ``t0`` a multiple
  of the period (every process of the graph ticks on the same grid: the CAN bridge sends its
  periodic frames a fixed phase after the plant's ticks). :meth:`Deadlines.wait` sleeps to the
  absolute target (``time.sleep`` is ``clock_nanosleep`` on Linux: no drift from the work
  done between ticks); a wake-up more than one period late skips the missed deadlines (never
  a burst of catch-up ticks), counted in ``missed``; ``late`` is the last wake-up's lateness.
- :class:`GcBetweenTicks`: the start-up objects frozen (``gc.freeze``: never scanned again), the
  automatic collector off, and the young generation collected by the loop right after its
  tick's work (the full collections every ``full_every`` ticks), so that a collection never
  lands inside a tick.
- :func:`set_affinity`, :func:`set_fifo_priority` (every thread of the process): each returns
  None or ONE warning line when the system refuses (no right to real-time scheduling: EPERM),
  and the caller goes on without.
- :func:`short_gil_switch`: a thread that wakes for its deadline waits 0.5 ms at most for the
  GIL (CPython's default switch interval is 5 ms).
"""

from __future__ import annotations

import errno
import gc
import math
import os
import time
from collections.abc import Callable

MAX_PRIORITY = 99  # SCHED_FIFO priorities on Linux: 1..99
# s: how long a thread that wants the GIL waits before the running thread must hand it over
# (CPython's default 5 ms: half a tick of delay for the tick or the transmit thread;
# benchmarks/bench_gil.py in mwm_bringup measures both)
SWITCH_INTERVAL_S = 0.0005


def short_gil_switch(interval: float = SWITCH_INTERVAL_S) -> None:
    """A waking real-time thread gets the GIL within ``interval`` (not CPython's 5 ms)."""
    import sys

    sys.setswitchinterval(interval)


def grid_start(now: float, period: float, phase: float = 0.0) -> float:
    """The first time ``n * period + phase`` (n whole) after ``now``: the shared tick grid."""
    t = (math.floor((now - phase) / period) + 1) * period + phase
    return t if t > now else t + period


class Deadlines:
    """Absolute deadlines every ``period`` on the shared grid (see the module docstring)."""

    def __init__(
        self,
        period: float,
        now: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        phase: float = 0.0,
    ) -> None:
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period}")
        self.period = period
        self._now = now
        self._sleep = sleep
        self.t0 = grid_start(now(), period, phase)
        self.k = 0  # index of the next deadline
        self.missed = 0  # deadlines skipped after a late wake-up
        self.late = 0.0  # s: the last wake-up after its deadline

    @property
    def next(self) -> float:
        return self.t0 + self.k * self.period

    def wait(self) -> float:
        """Sleep until the next deadline; return it (the tick's nominal time)."""
        target = self.next
        delay = target - self._now()
        if delay > 0:
            self._sleep(delay)
        woke = self._now()
        self.late = max(0.0, woke - target)
        self.k += 1
        behind = int((woke - target) // self.period)
        if behind >= 1:  # one or more deadlines passed while late: skip them, do not burst
            self.missed += behind
            self.k += behind
        return target


class GcBetweenTicks:
    """The collector out of the tick (see the module docstring); ``gc_module`` injectable."""

    def __init__(self, full_every: int = 6000, young_every: int = 1, gc_module: object = gc):
        self.gc = gc_module
        self.full_every = full_every
        self.young_every = young_every
        self.ticks = 0
        self.collections = 0
        self.started = False

    def start(self) -> None:
        """After start-up: collect once, freeze what survives, switch automatic collection off."""
        g = self.gc
        g.collect()  # type: ignore[attr-defined]
        g.freeze()  # type: ignore[attr-defined]
        g.disable()  # type: ignore[attr-defined]
        self.started = True

    def stop(self) -> None:
        if self.started:
            self.gc.enable()  # type: ignore[attr-defined]
            self.started = False

    def after_tick(self) -> None:
        """Called right after a tick's work: the collection this tick is due for, if any."""
        if not self.started:
            return
        self.ticks += 1
        if self.ticks % self.full_every == 0:
            self.gc.collect(2)  # type: ignore[attr-defined]
            self.collections += 1
        elif self.ticks % self.young_every == 0:
            self.gc.collect(0)  # type: ignore[attr-defined]
            self.collections += 1


def _threads() -> list[int]:
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        return [0]


def set_affinity(
    cpus: set[int],
    setter: Callable[[int, set[int]], None] = os.sched_setaffinity,
    threads: Callable[[], list[int]] = _threads,
) -> str | None:
    """Bind every thread of the process (and the threads started later) to ``cpus``; None,
    or one warning line when refused."""
    try:
        setter(0, cpus)  # the calling thread: the threads it starts inherit it
        for tid in threads():
            try:
                setter(tid, cpus)
            except ProcessLookupError:
                pass  # a thread that ended meanwhile
    except OSError as exc:
        return (
            f"cpu_affinity {','.join(map(str, sorted(cpus)))} refused "
            f"(sched_setaffinity: {exc.strerror or exc}); running on every CPU"
        )
    return None


def set_fifo_priority(
    priority: int,
    setter: Callable[[int, int, object], None] | None = None,
    threads: Callable[[], list[int]] = _threads,
) -> str | None:
    """SCHED_FIFO at ``priority`` (1..99) for every thread of the process (and the threads it
    starts later): a real-time thread waiting for the GIL held by a normal thread that the
    system preempted would gain nothing. None, or one warning line when refused (EPERM: no
    CAP_SYS_NICE and no rtprio limit, see the README)."""
    if setter is None:
        setter = os.sched_setscheduler  # type: ignore[assignment]
    assert setter is not None
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
        for tid in threads():
            try:
                setter(tid, os.SCHED_FIFO, os.sched_param(priority))
            except ProcessLookupError:
                pass  # a thread that ended meanwhile
    except OSError as exc:
        why = exc.strerror or str(exc)
        hint = (
            ": needs CAP_SYS_NICE or an rtprio limit (ulimit -r, /etc/security/limits.conf)"
            if exc.errno == errno.EPERM
            else ""
        )
        return (
            f"realtime_priority {priority} refused (sched_setscheduler SCHED_FIFO: {why}{hint}); "
            "running with normal scheduling"
        )
    return None
