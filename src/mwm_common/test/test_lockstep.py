"""mwm_common.lockstep: the lockstep contract's state machines, without DDS."""

from __future__ import annotations

import math
from typing import Any

import pytest

from mwm_common.lockstep import (
    Advance,
    PlantClock,
    Publish,
    Responder,
    Watchdog,
    ns_of,
    ns_to_sec_nsec,
    stamp_ns,
    stamp_seconds,
    tick_ns,
    tick_time,
)

MS = 1_000_000  # ns


# ------------------------------------------------------------------------------------ time


def test_stamp_round_trip() -> None:
    assert stamp_ns(2, 500_000_001) == 2_500_000_001
    assert ns_to_sec_nsec(2_500_000_001) == (2, 500_000_001)
    assert ns_to_sec_nsec(0) == (0, 0)
    for ns in (0, 1, 999_999_999, 1_000_000_000, 65_430_000_000):
        assert stamp_ns(*ns_to_sec_nsec(ns)) == ns
    with pytest.raises(ValueError, match="negative"):
        ns_to_sec_nsec(-1)


def test_ns_of_a_stamp_object() -> None:
    class T:
        sec, nanosec = 3, 20_000_000

    assert ns_of(T()) == 3_020_000_000
    assert stamp_seconds(3, 20_000_000) == 3_020_000_000 * 1e-9


def test_tick_stamps_are_whole_10_ms() -> None:
    # k * 0.01 * 1e9 is not an integer for most k (0.01 has no exact binary form); the stamp is
    assert [tick_ns(k) for k in (0, 1, 3, 7, 100, 6548)] == [
        0,
        10 * MS,
        30 * MS,
        70 * MS,
        1000 * MS,
        65_480 * MS,
    ]
    assert all(tick_ns(k) == k * 10 * MS for k in range(200_000))
    assert tick_ns(3, dt=0.001) == 3 * MS


def test_tick_time_is_the_subscribers_float_not_k_times_dt() -> None:
    # what a node computes from the stamp: ns * 1e-9
    assert tick_time(3) == 30_000_000 * 1e-9
    assert tick_time(0) == 0.0 and tick_time(100) == 1.0
    # for some k the subscriber's float differs from k * dt in the last bit: the runner must use
    # the subscriber's one to equal the live graph
    differ = [k for k in range(1000) if tick_time(k) != k * 0.01]
    assert differ and 3 in differ
    assert all(abs(tick_time(k) - k * 0.01) <= 2 * math.ulp(k * 0.01) for k in range(1000))


# ------------------------------------------------------------------------------------ watchdog


def test_watchdog_starts_expired_and_counts_expiries() -> None:
    w = Watchdog(0.1)
    assert w.expired and not w.due(100.0)
    assert not w.expire() and w.expiries == 0  # already in the safe state: not an expiry
    assert w.feed(0.0) is True  # released
    assert w.feed(0.05) is False  # already active
    assert not w.expired
    assert w.expire() is True and w.expiries == 1
    assert w.feed(1.0) is True and w.expiries == 1


def test_watchdog_edge_is_timeout_minus_1e9() -> None:
    w = Watchdog(0.1)
    w.feed(2.0)
    assert not w.due(2.0 + 0.1 - 1.1e-9)
    assert w.due(2.0 + 0.1 - 0.9e-9)
    assert w.due(2.1)
    assert not w.expired  # due() only tells; expire() acts
    w.feed(2.05)
    assert not w.due(2.1)


def test_watchdog_in_machine_time_expires_after_exactly_ten_ticks() -> None:
    """0.1 s at 10 ms ticks: the tenth tick without a command expires it, whatever the float
    error of k * 0.01 (the 1e-9 tolerance)."""
    for k0 in (0, 3, 7, 29, 1234):
        w = Watchdog(0.1)
        w.feed(k0 * 0.01)
        silent = next(n for n in range(1, 50) if w.due((k0 + n) * 0.01))
        assert silent == 10, k0


def test_watchdog_in_wall_time() -> None:
    w = Watchdog(0.25)
    w.feed(1000.0)
    assert not w.due(1000.2499)
    assert w.due(1000.2501)
    assert w.expire() and w.expired and not w.due(2000.0)


# ------------------------------------------------------------------------------------ responder


class Calls:
    """A compute function that records its calls and answers (key [ms], state, operator)."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, dict[str, Any]]] = []

    def __call__(self, key: int, inputs: dict[str, Any]) -> tuple[Any, ...]:
        self.calls.append((key, dict(inputs)))
        return (key // MS, inputs.get("state"), inputs.get("operator"))


def test_responder_pairs_state_and_operator_of_one_stamp() -> None:
    calc = Calls()
    r = Responder(("state", "operator"), calc)
    assert r.offer("state", 0, "s0") is None  # waits for the operator input of t = 0
    assert r.offer("operator", 10 * MS, "o1") is None  # early input of the next tick: kept
    assert r.offer("operator", 0, "o0") == (0, "s0", "o0")
    assert r.offer("state", 10 * MS, "s1") == (10, "s1", "o1")
    assert [k for k, _ in calc.calls] == [0, 10 * MS]
    assert r.computed == 2 and r.last_key == 10 * MS


def test_responder_answers_a_repeated_stamp_from_its_cache() -> None:
    calc = Calls()
    r = Responder(("state",), calc)
    first = r.offer("state", 20 * MS, "s")
    again = r.offer("state", 20 * MS, "s (asked again)")
    assert again is first and len(calc.calls) == 1
    assert r.offer("state", 20 * MS, "s") is first
    assert (r.computed, r.repeats) == (1, 2)


def test_responder_does_not_answer_twice_on_a_late_input() -> None:
    calc = Calls()
    r = Responder(("state", "operator"), calc)
    r.offer("state", 0, "s0")
    assert r.offer("operator", 0, "o0") is not None
    assert r.offer("operator", 0, "o0 again") is None  # the state's repeat re-sends, not this
    assert len(calc.calls) == 1


def test_responder_optional_input() -> None:
    """required=("state",): the controller without lockstep_wait_operator answers every state,
    with the operator input of that stamp when it came first."""
    calc = Calls()
    r = Responder(("state", "operator"), calc, required=("state",))
    r.offer("operator", 10 * MS, "o1")
    assert r.offer("state", 0, "s0") == (0, "s0", None)
    assert r.offer("state", 10 * MS, "s1") == (10, "s1", "o1")
    with pytest.raises(ValueError):
        Responder(("state", "operator"), calc, required=("operator",))
    with pytest.raises(KeyError, match="unknown input 'env'"):
        r.offer("env", 0, None)


def test_responder_detects_machine_time_going_backwards() -> None:
    calc = Calls()
    seen: list[tuple[int, int]] = []

    def backwards(last: int, key: int) -> bool:
        seen.append((last, key))
        return True  # the controller: reset and go on with the new run

    r = Responder(("state", "operator"), calc, on_backwards=backwards)
    for k in range(101, 106):  # the old run, t = 1.01 ... 1.05 s
        r.offer("state", k * 10 * MS, f"old s{k}")
        r.offer("operator", k * 10 * MS, f"old o{k}")
    r.offer("operator", 103 * 10 * MS + 0, "old o103 again")
    # the new plant begins at t = 0; its driver's op(0) came before its state(0)
    r.offer("operator", 0, "new o0")
    assert r.offer("state", 0, "new s0") == (0, "new s0", "new o0")
    assert seen == [(1050 * MS, 0)] and r.resets == 1
    # t = 1.03 s of the new run is computed afresh, not answered from the old run's cache
    for k in range(1, 104):
        r.offer("state", k * 10 * MS, f"new s{k}")
        if k < 103:
            r.offer("operator", k * 10 * MS, f"new o{k}")
    assert r.cached(1030 * MS) is None  # the old op(t = 1.03 s) was dropped with the reset
    assert r.offer("operator", 1030 * MS, "new o103") == (1030, "new s103", "new o103")
    assert r.resets == 1


def test_responder_refusing_the_new_run() -> None:
    """The driver: machine time going backwards aborts the run; the new stamp is not answered."""
    calc = Calls()
    r = Responder(("state",), calc, on_backwards=lambda last, key: False)
    r.offer("state", 50 * MS, "a")
    assert r.offer("state", 40 * MS, "b") is None
    assert [k for k, _ in calc.calls] == [50 * MS] and r.resets == 1


def test_responder_prunes_older_than_50_ms() -> None:
    r = Responder(("state", "operator"), Calls())
    for k in range(20):
        r.offer("state", k * 10 * MS, k)
        r.offer("operator", k * 10 * MS, k)
    assert r.cached(190 * MS) is not None and r.cached(140 * MS) is not None
    assert r.cached(130 * MS) is None  # more than 50 ms before the last answer


def test_compute_returning_none_caches_nothing() -> None:
    n = [0]

    def compute(key: int, inputs: dict[str, Any]) -> str | None:
        n[0] += 1
        return None if n[0] == 1 else "late"

    r: Responder[str] = Responder(("state",), compute)
    assert r.offer("state", 0, "s") is None
    assert r.offer("state", 0, "s") == "late"  # tried again, then cached
    assert r.offer("state", 0, "s") == "late" and n[0] == 2


# ------------------------------------------------------------------------------------ plant clock


class FakeTime:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def clock(now: FakeTime, ready: list[bool] | None = None, **kw: Any) -> PlantClock[str, str]:
    flag = ready if ready is not None else [True]
    args: dict[str, Any] = dict(retry_s=0.25, timeout_s=5.0)
    args.update(kw)
    return PlantClock(0.01, now=now, ready=lambda: flag[0], **args)


def test_plant_clock_waits_for_the_graph_then_starts_at_zero() -> None:
    now, ready = FakeTime(), [False]
    c = clock(now, ready)
    assert c.poll() is None and not c.started
    now.t += 30.0  # a long wait for the graph is not a timeout
    assert c.poll() is None
    assert c.command(0, "early") is None  # not started: ignored
    ready[0] = True
    assert c.poll() is Publish.START and c.started and c.t_ns == 0
    assert c.poll() is None


def test_plant_clock_advances_on_the_command_of_its_tick() -> None:
    now = FakeTime()
    c = clock(now)
    c.poll()
    assert c.command(10 * MS, "future") is None  # another tick's
    adv = c.command(0, "c0")
    assert adv == Advance(0, 0.0, "c0", None, False, False)
    assert c.k == 1 and c.t_ns == 10 * MS
    assert c.command(0, "c0 again") is None  # late duplicate
    adv = c.command(10 * MS, "c1")
    assert adv is not None and (adv.k, adv.t, adv.command) == (1, 0.01, "c1")
    for k in range(2, 7):
        c.command(tick_ns(k), f"c{k}")
    assert c.t_ns == 70 * MS and c.timeouts == 0


def test_plant_clock_retry_and_timeout_timings() -> None:
    now = FakeTime()
    c = clock(now)
    c.poll()  # start at 100.0
    now.t = 100.25
    assert c.poll() is None  # exactly retry_s: not yet
    now.t = 100.2501
    assert c.poll() is Publish.RETRY
    now.t = 100.5
    assert c.poll() is None  # 0.2499 since the retry
    now.t = 100.5002
    assert c.poll() is Publish.RETRY and c.retries == 2
    now.t = 105.0
    assert c.poll() is Publish.RETRY  # 5.0 since the start: no timeout yet
    now.t = 105.0001
    adv = c.poll()
    assert isinstance(adv, Advance) and adv.forced and adv.command is None and adv.k == 0
    assert c.timeouts == 1 and c.k == 1
    # the wait for the next tick starts at the forced advance
    now.t = 110.0
    assert c.poll() is Publish.RETRY
    now.t = 110.0002
    assert isinstance(c.poll(), Advance) and c.timeouts == 2
    # an answer resets the retry timer too
    now.t = 110.2
    c.command(tick_ns(2), "c2")
    now.t = 110.45
    assert c.poll() is None
    now.t = 110.4501
    assert c.poll() is Publish.RETRY


def test_plant_clock_waits_for_command_and_environment() -> None:
    now = FakeTime()
    c = clock(now, wait_environment=True)
    c.poll()
    assert c.command(0, "c0") is None  # the environment of t = 0 is missing
    adv = c.environment(0, "e0")
    assert adv is not None and (adv.command, adv.environment) == ("c0", "e0")
    # environment first, command second
    assert c.environment(10 * MS, "e1") is None
    adv = c.command(10 * MS, "c1")
    assert adv is not None and (adv.command, adv.environment) == ("c1", "e1")


def test_plant_clock_keeps_an_environment_ahead_of_its_tick() -> None:
    now = FakeTime()
    c = clock(now)  # no driver expected: the command alone completes a tick
    c.poll()
    assert c.environment(20 * MS, "e2") is None  # ahead: kept for t = 20 ms
    assert c.environment(30 * MS, "e3") is None  # the latest ahead wins
    adv = c.command(0, "c0")
    assert adv is not None and adv.environment is None
    c.command(10 * MS, "c1")
    c.command(20 * MS, "c2")
    adv = c.command(30 * MS, "c3")
    assert adv is not None and adv.environment == "e3"
    assert c.command(40 * MS, "c4") is not None and c.environment(0, "old") is None


def test_plant_clock_timeout_applies_what_came() -> None:
    now = FakeTime()
    c = clock(now, wait_environment=True)
    c.poll()
    c.command(0, "c0")  # the driver's environment never comes
    now.t += 5.01
    adv = c.poll()
    assert isinstance(adv, Advance) and adv.forced and adv.command == "c0"
    assert adv.environment is None


def test_plant_clock_stops_after_its_duration() -> None:
    now = FakeTime()
    c = clock(now, duration_s=0.05)
    c.poll()
    advs = [c.command(tick_ns(k), k) for k in range(5)]
    assert [a.done for a in advs if a is not None] == [False] * 4 + [True]
    assert c.done and c.k == 5
    now.t += 100.0
    assert c.poll() is None and c.command(tick_ns(5), 5) is None


def test_plant_clock_restart() -> None:
    now = FakeTime()
    c = clock(now, wait_environment=True)
    c.poll()
    c.command(0, "c0")
    c.environment(0, "e0")
    c.command(10 * MS, "c1 (waits for e1)")
    c.restart()
    assert (c.k, c.started) == (0, False)
    assert c.poll() is Publish.START
    adv = c.environment(0, "new e0")
    assert adv is None  # the old run's pending command is gone
