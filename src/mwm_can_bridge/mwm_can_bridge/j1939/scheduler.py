"""Periodic transmit scheduler: one entry per (message, source node) with its own period.

On the shared tick grid (``grid_phase`` given): the first transmissions are placed on the
grid of the shortest period (10 ms: the plant's tick, CLOCK_MONOTONIC multiples of it, see
``mwm_common.realtime``) ``grid_phase`` after a grid point, the shortest periods first, so
the frames that carry the machine state leave just after the plant has published it (the
fresh state, not one a tick old) and their due times never drift (absolute: ``+= period``).
"""

from __future__ import annotations

from dataclasses import dataclass

from mwm_common.realtime import grid_start


@dataclass
class TxEntry:
    """A periodic message. ``key`` identifies it (e.g. "EEC1"); ``node`` is the sending CA."""

    key: str
    node: str
    period: float
    next_due: float = 0.0
    sent: int = 0
    late: int = 0  # times the schedule had fallen behind by more than one period


class TxScheduler:
    """Tells which periodic messages are due. Entries start spread over 1 ms steps so that
    messages with the same period do not all leave in one burst."""

    def __init__(self, stagger: float = 0.001, grid_phase: float | None = None) -> None:
        self.entries: dict[str, TxEntry] = {}
        self._stagger = stagger
        self._grid_phase = grid_phase
        self.lag_max = 0.0  # s: the latest a due message was sent, since start
        self.period_lag_max = 0.0  # s: the same since the last report (reset by the reader)

    def add(self, key: str, node: str, period: float) -> None:
        if period <= 0:
            raise ValueError(f"{key}: period must be > 0 (got {period})")
        self.entries[key] = TxEntry(key, node, period)

    def start(self, now: float) -> None:
        """The first due times: ``now`` + i * stagger in the order added, or on the grid."""
        entries = list(self.entries.values())
        base = now
        if self._grid_phase is not None and entries:
            grid = min(e.period for e in entries)
            base = grid_start(now, grid, self._grid_phase)
            entries.sort(key=lambda e: e.period)  # stable: the order added within a period
        for i, e in enumerate(entries):
            e.next_due = base + i * self._stagger

    def due(self, now: float) -> list[TxEntry]:
        """Entries due at ``now``; their next due time advances by one period."""
        out = []
        for e in self.entries.values():
            if e.next_due <= now:
                out.append(e)
                lag = now - e.next_due
                if lag > self.period_lag_max:
                    self.period_lag_max = lag
                    if lag > self.lag_max:
                        self.lag_max = lag
                e.next_due += e.period
                if e.next_due <= now:  # fell behind: resynchronise instead of bursting
                    e.late += 1
                    e.next_due = now + e.period
        return out

    @property
    def late(self) -> int:
        """Times a message fell more than a period behind (resynchronised), all entries."""
        return sum(e.late for e in self.entries.values())

    def next_due(self) -> float | None:
        if not self.entries:
            return None
        return min(e.next_due for e in self.entries.values())
