"""The transmit schedule on the shared 10 ms tick grid and its lateness report (offline,
explicit times)."""

from __future__ import annotations

import pytest

from mwm_can_bridge.j1939.runner import ScheduleReport
from mwm_can_bridge.j1939.scheduler import TxScheduler


def make() -> TxScheduler:
    s = TxScheduler(stagger=0.001, grid_phase=0.002)
    s.add("LFE1", "engine", 0.100)
    s.add("EEC1", "engine", 0.010)
    s.add("HSTS1", "transmission", 0.020)
    s.add("ETC1", "transmission", 0.010)
    return s


def test_first_frames_on_the_grid_shortest_periods_first() -> None:
    s = make()
    s.start(100.2537)  # the next grid point 100.26, plus the 2 ms phase
    due = {k: e.next_due for k, e in s.entries.items()}
    assert due == pytest.approx(
        {"EEC1": 100.262, "ETC1": 100.263, "HSTS1": 100.264, "LFE1": 100.265}
    )
    # absolute: 1000 periods later EEC1 is still due on the grid (no drift from the polling)
    t, sent = 100.2537, 0
    while t < 110.262:
        sent += sum(1 for e in s.due(t) if e.key == "EEC1")
        t += 0.0007  # a poll every 0.7 ms, never on the grid
    assert sent == 1000
    assert s.entries["EEC1"].next_due == pytest.approx(110.262)
    assert s.late == 0


def test_without_a_grid_phase_the_order_and_times_are_as_added() -> None:
    s = TxScheduler(stagger=0.001)
    s.add("LFE1", "engine", 0.100)
    s.add("EEC1", "engine", 0.010)
    s.start(5.0)
    assert [s.entries[k].next_due for k in ("LFE1", "EEC1")] == pytest.approx([5.0, 5.001])


def test_a_starved_timer_is_reported_late_once_per_period() -> None:
    s = make()
    s.start(0.0)  # EEC1 0.002, ETC1 0.003, HSTS1 0.004, LFE1 0.005
    report = ScheduleReport(s)
    assert [e.key for e in s.due(0.0025)] == ["EEC1"]  # 0.5 ms after its due time
    first = report.diag_item()
    assert (first.level, first.message) == (0, "on time")
    assert first.values == {"tx_late": "0", "tx_lag_ms": "0.5", "tx_lag_max_ms": "0.5"}
    # the timer thread slept until 47.1 ms: EEC1 (due 12 ms, next 22), ETC1 (due 3, next 13)
    # and HSTS1 (due 4, next 24) are more than a period behind; LFE1 (due 5, next 105) is not
    assert len(s.due(0.0471)) == 4
    item = report.diag_item()
    assert item.level == 1
    assert item.message == "behind: 3 periodic message(s) more than a period late"
    assert item.values == {"tx_late": "3", "tx_lag_ms": "44.1", "tx_lag_max_ms": "44.1"}
    again = report.diag_item()  # nothing new since: on time, the period maximum reset
    assert (again.level, again.values["tx_lag_ms"], again.values["tx_lag_max_ms"]) == (
        0,
        "0.0",
        "44.1",
    )
