"""Threads that drive a :class:`~.bridge.J1939Bridge` over a :class:`~.bus.ResilientBus`.

* reader thread: blocking ``recv`` (0.05 s timeout) into a bounded :class:`RxQueue`; it does
  nothing else (and the reconnects of the bus), so the socket / hub is drained as fast as frames
  arrive and a flood cannot build a backlog outside the process;
* receive thread: takes everything queued as one batch, keeps only the newest frame of each
  identifier when it is behind (:func:`coalesce`: the newest command wins) and hands the
  frames to ``bridge.handle_frame``, the ECU's commands and address claims / requests
  (``bridge.is_urgent``) first, each group in its order;
* timer thread: ``bridge.poll``, which runs the transmit schedule, the address claim timers and
  the command timeouts and tells when it next has something to do; the thread sleeps until then
  (at least ``poll_period``, default 0.5 ms, at most 10 ms).

The queue holds at most ``queue_size`` frames; when it is full, the older frames of
identifiers queued more than once are dropped, else the oldest. Both kinds
of loss are counted (``rx_dropped_queue_full``, ``rx_superseded``; their sum
``rx_dropped_backlog``), as are the deepest queue and the oldest frame handled (its age from
the frame's receive timestamp, which includes any wait outside the process).
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable

import can

from mwm_common.realtime import short_gil_switch

from .bridge import DiagItem, J1939Bridge
from .bus import ResilientBus
from .ids import PGN_ADDRESS_CLAIMED, PGN_REQUEST
from .scheduler import TxScheduler

LOG = logging.getLogger(__name__)

# identifiers whose every frame counts (claims and requests of different senders share one ID)
_KEEP_ALL_PF = {PGN_ADDRESS_CLAIMED >> 8, PGN_REQUEST >> 8}


def coalesce(frames: list[can.Message]) -> list[can.Message]:
    """Keep the newest frame of each identifier (for Address Claimed and Request: of each
    identifier and content), in their original order."""
    if len(frames) < 2:
        return frames
    seen: set[object] = set()
    out: list[can.Message] = []
    for m in reversed(frames):
        key: object = (m.arbitration_id, m.is_extended_id, m.is_error_frame, m.is_remote_frame)
        if ((m.arbitration_id >> 16) & 0xFF) in _KEEP_ALL_PF:
            key = (key, bytes(m.data))
        if key in seen:
            continue
        seen.add(key)
        out.append(m)
    out.reverse()
    return out


class RxQueue:
    """Bounded FIFO between the reader and the receive thread (drop-oldest, counted)."""

    def __init__(self, size: int = 256, wall: Callable[[], float] = time.time) -> None:
        self.size = size
        self._q: collections.deque[can.Message] = collections.deque()
        self._cond = threading.Condition()
        self._wall = wall
        self.dropped_full = 0
        self.superseded = 0
        self.depth_max = 0
        self.age_max = 0.0  # s, since start
        self._period_age_max = 0.0
        self._reported_dropped = 0
        self.last_drop: float | None = None  # monotonic time of the last loss

    def put(self, msg: can.Message) -> None:
        with self._cond:
            if len(self._q) >= self.size:
                # full: first drop the older frames of identifiers queued twice, then the oldest
                kept = coalesce(list(self._q))
                if len(kept) < len(self._q):
                    self.superseded += len(self._q) - len(kept)
                    self._q = collections.deque(kept)
                else:
                    self._q.popleft()
                    self.dropped_full += 1
                self.last_drop = time.monotonic()
            self._q.append(msg)
            if len(self._q) > self.depth_max:
                self.depth_max = len(self._q)
            self._cond.notify()

    def take(
        self, timeout: float, first: Callable[[can.Message], bool] | None = None
    ) -> list[can.Message]:
        """Every queued frame (waits up to ``timeout`` for the first), newest per ID kept;
        frames for which ``first`` is true (the commands) ahead of the others, each group in
        its order."""
        with self._cond:
            if not self._q:
                self._cond.wait(timeout)
            batch = list(self._q)
            self._q.clear()
        out = coalesce(batch)
        if len(out) < len(batch):
            with self._cond:
                self.superseded += len(batch) - len(out)
                self.last_drop = time.monotonic()
        if first is not None and len(out) > 1:
            urgent = [m for m in out if first(m)]
            if urgent and len(urgent) < len(out):
                out = urgent + [m for m in out if not first(m)]
        return out

    def note_age(self, msg: can.Message) -> None:
        """Book the age of a frame being handled (wall clock minus its receive timestamp;
        ignored when the backend gives no plausible timestamp)."""
        ts = msg.timestamp
        if not ts:
            return
        age = self._wall() - ts
        if 0.0 <= age < 3600.0:
            if age > self.age_max:
                self.age_max = age
            if age > self._period_age_max:
                self._period_age_max = age

    @property
    def dropped(self) -> int:
        return self.dropped_full + self.superseded

    def diag_item(self, now: float, recent: float = 1.0) -> DiagItem:
        """The ``receive queue`` diagnostic: WARN while frames were dropped in the last
        ``recent`` s (overload); resets the per-period age maximum."""
        with self._cond:
            depth = len(self._q)
            period_age, self._period_age_max = self._period_age_max, 0.0
            new_drops = self.dropped - self._reported_dropped
            self._reported_dropped = self.dropped
        overloaded = self.last_drop is not None and now - self.last_drop <= recent
        values = {
            "rx_dropped_backlog": str(self.dropped),
            "rx_dropped_queue_full": str(self.dropped_full),
            "rx_superseded": str(self.superseded),
            "rx_queue_depth": str(depth),
            "rx_queue_depth_max": str(self.depth_max),
            "rx_queue_size": str(self.size),
            "rx_backlog_age_ms": f"{1000 * period_age:.1f}",
            "rx_backlog_age_max_ms": f"{1000 * self.age_max:.1f}",
        }
        text = (
            f"overloaded: {new_drops} frames dropped (older frames of the same ID or queue full)"
            if overloaded
            else "keeping up"
        )
        return DiagItem("receive queue", 1 if overloaded else 0, text, values)


class ScheduleReport:
    """The ``transmit schedule`` diagnostic: WARN when periodic messages fell more than a period
    behind since the last report (the timer thread starved: ``tx_late``); the latest sending
    after the due time in the period and since start (``tx_lag_ms``, ``tx_lag_max_ms``)."""

    def __init__(self, scheduler: TxScheduler) -> None:
        self.scheduler = scheduler
        self._reported_late = 0

    def diag_item(self) -> DiagItem:
        s = self.scheduler
        late = s.late
        new = late - self._reported_late
        self._reported_late = late
        lag, s.period_lag_max = s.period_lag_max, 0.0
        values = {
            "tx_late": str(late),
            "tx_lag_ms": f"{1000 * lag:.1f}",
            "tx_lag_max_ms": f"{1000 * s.lag_max:.1f}",
        }
        text = f"behind: {new} periodic message(s) more than a period late" if new else "on time"
        return DiagItem("transmit schedule", 1 if new else 0, text, values)


class BridgeRunner:
    def __init__(
        self,
        bridge: J1939Bridge,
        bus: ResilientBus,
        poll_period: float = 0.0005,
        clock: Callable[[], float] = time.monotonic,
        queue_size: int = 256,
    ) -> None:
        self.bridge = bridge
        self.bus = bus
        self.poll_period = poll_period
        self.clock = clock
        self.rxq = RxQueue(queue_size)
        self.schedule = ScheduleReport(bridge.scheduler)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        bus.on_connect = self._on_connect

    def _on_connect(self) -> None:
        # (re)claim our addresses on every new connection (J1939-81: after power-up/bus-off)
        self.bridge.start(self.clock())

    def start(self) -> None:
        short_gil_switch()  # a waking reader / timer thread gets the GIL within 0.5 ms
        self.bus.connect()
        for target, name in (
            (self._read_loop, "j1939-read"),
            (self._rx_loop, "j1939-rx"),
            (self._timer_loop, "j1939-timer"),
        ):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout)
        self._threads.clear()
        self.bus.shutdown()

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.bus.recv(0.05)
                if msg is not None:
                    self.rxq.put(msg)
            except Exception:  # never let the reader die
                LOG.exception("read loop error")
                time.sleep(0.01)

    def _rx_loop(self) -> None:
        while not self._stop.is_set():
            try:
                for msg in self.rxq.take(0.05, self.bridge.is_urgent):
                    self.rxq.note_age(msg)
                    self.bridge.handle_frame(msg, self.clock())
            except Exception:  # never let the receive thread die
                LOG.exception("receive loop error")
                time.sleep(0.01)

    def _timer_loop(self) -> None:
        while not self._stop.is_set():
            now = self.clock()
            try:
                wake = self.bridge.poll(now)
            except Exception:
                LOG.exception("poll error")
                wake = now + 0.01
            # sleep until the next due time, but at least poll_period and at most 10 ms
            delay = min(max(wake - self.clock(), self.poll_period), 0.010)
            self._stop.wait(delay)
