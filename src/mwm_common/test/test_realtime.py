"""mwm_common.realtime: the deadline schedule, the GC between ticks, affinity and priority
refusals, with injected clocks and system calls (no timing)."""

from __future__ import annotations

import errno
import os

import pytest

from mwm_common.realtime import (
    Deadlines,
    GcBetweenTicks,
    grid_start,
    set_affinity,
    set_fifo_priority,
)


class FakeClock:
    """A monotonic clock that only moves when slept on or pushed (work inside a tick)."""

    def __init__(self, t: float) -> None:
        self.t = t
        self.sleeps: list[float] = []

    def now(self) -> float:
        return self.t

    def sleep(self, d: float) -> None:
        self.sleeps.append(d)
        self.t += d


def test_grid_start_is_the_next_multiple_of_the_period() -> None:
    assert grid_start(12.3456, 0.01) == pytest.approx(12.35)
    assert grid_start(12.35, 0.01) == pytest.approx(12.36)  # exactly on the grid: the next one
    assert grid_start(12.3456, 0.01, phase=0.002) == pytest.approx(12.352)
    assert grid_start(12.3536, 0.01, phase=0.002) == pytest.approx(12.362)


def test_deadlines_are_absolute_whatever_the_work_in_between() -> None:
    c = FakeClock(100.0042)
    d = Deadlines(0.01, now=c.now, sleep=c.sleep)
    assert d.t0 == pytest.approx(100.01)
    woke = []
    for work in (0.0003, 0.0071, 0.0009, 0.0050):  # varying tick cost after each wake-up
        woke.append(d.wait())
        c.t += work
    # each wake-up on the grid, not 10 ms after the end of the previous tick's work
    assert woke == pytest.approx([100.01, 100.02, 100.03, 100.04])
    assert c.sleeps == pytest.approx([0.0058, 0.0097, 0.0029, 0.0091])
    assert d.missed == 0 and d.late == 0.0


def test_a_late_wake_up_skips_the_missed_deadlines_without_a_burst() -> None:
    c = FakeClock(0.0)
    d = Deadlines(0.01, now=c.now, sleep=c.sleep)
    assert d.wait() == pytest.approx(0.01)
    c.t += 0.0347  # the tick's thread starved for 34.7 ms: deadlines 0.02, 0.03 and 0.04 passed
    assert d.wait() == pytest.approx(0.02)  # the overdue tick runs at once (no sleep) ...
    assert d.late == pytest.approx(0.0247)
    assert d.missed == 2  # ... 0.03 and 0.04 are skipped, not run back to back
    assert d.wait() == pytest.approx(0.05)
    assert c.t == pytest.approx(0.05)
    assert len(c.sleeps) == 2  # no sleep before the overdue tick


def test_deadlines_refuse_a_zero_period() -> None:
    with pytest.raises(ValueError, match="period"):
        Deadlines(0.0)


class FakeGc:
    def __init__(self) -> None:
        self.calls: list[tuple[str, int | None]] = []

    def collect(self, generation: int | None = None) -> int:
        self.calls.append(("collect", generation))
        return 0

    def freeze(self) -> None:
        self.calls.append(("freeze", None))

    def disable(self) -> None:
        self.calls.append(("disable", None))

    def enable(self) -> None:
        self.calls.append(("enable", None))


def test_gc_frozen_after_start_up_and_collected_between_ticks() -> None:
    g = FakeGc()
    ticks = GcBetweenTicks(full_every=4, gc_module=g)
    ticks.after_tick()  # before start: nothing (the collector is still automatic)
    assert g.calls == []
    ticks.start()
    assert g.calls == [("collect", None), ("freeze", None), ("disable", None)]
    g.calls.clear()
    for _ in range(8):
        ticks.after_tick()
    # the young generation after every tick, the full collection every 4th instead
    assert g.calls == [("collect", 0)] * 3 + [("collect", 2)] + [("collect", 0)] * 3 + [
        ("collect", 2)
    ]
    assert ticks.collections == 8
    ticks.stop()
    assert g.calls[-1] == ("enable", None)


def test_gc_between_ticks_with_the_real_collector() -> None:
    import gc

    ticks = GcBetweenTicks()
    try:
        ticks.start()
        assert not gc.isenabled()
        assert gc.get_freeze_count() > 0
        ticks.after_tick()
    finally:
        ticks.stop()
        gc.unfreeze()
    assert gc.isenabled()


def test_refused_priority_is_one_warning_line_and_no_exception() -> None:
    def refuse(_pid: int, _policy: int, _param: object) -> None:
        raise PermissionError(errno.EPERM, "Operation not permitted")

    text = set_fifo_priority(50, setter=refuse)
    assert text is not None and "\n" not in text
    assert text.startswith("realtime_priority 50 refused (sched_setscheduler SCHED_FIFO: ")
    assert "Operation not permitted: needs CAP_SYS_NICE" in text
    assert text.endswith("running with normal scheduling")


def test_granted_priority_is_silent_and_asks_fifo_for_every_thread() -> None:
    seen: list[tuple[int, int, int]] = []

    def grant(pid: int, policy: int, param: os.sched_param) -> None:
        seen.append((pid, policy, param.sched_priority))

    assert set_fifo_priority(30, setter=grant, threads=lambda: [7, 8]) is None
    assert seen == [(0, os.SCHED_FIFO, 30), (7, os.SCHED_FIFO, 30), (8, os.SCHED_FIFO, 30)]


def test_affinity_for_every_thread_and_its_refusal() -> None:
    seen: list[tuple[int, set[int]]] = []

    def grant(tid: int, cpus: set[int]) -> None:
        if tid == 12:
            raise ProcessLookupError()  # a thread that ended meanwhile: skipped
        seen.append((tid, cpus))

    assert set_affinity({1}, setter=grant, threads=lambda: [11, 12, 13]) is None
    assert seen == [(0, {1}), (11, {1}), (13, {1})]

    def refuse(_tid: int, _cpus: set[int]) -> None:
        raise OSError(errno.EINVAL, "Invalid argument")

    text = set_affinity({0, 1}, setter=refuse, threads=lambda: [11])
    assert text == (
        "cpu_affinity 0,1 refused (sched_setaffinity: Invalid argument); running on every CPU"
    )
