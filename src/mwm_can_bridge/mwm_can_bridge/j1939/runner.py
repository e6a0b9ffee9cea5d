"""Threads that drive a :class:`~.bridge.J1939Bridge` over a :class:`~.bus.ResilientBus`.

* receive thread: blocking ``recv`` (0.05 s timeout) -> ``bridge.handle_frame``; it also does the
  reconnects of the bus;
* timer thread: ``bridge.poll``, which runs the transmit schedule, the address claim timers and
  the command timeouts and tells when it next has something to do; the thread sleeps until then
  (at least ``poll_period``, default 0.5 ms, at most 10 ms).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from .bridge import J1939Bridge
from .bus import ResilientBus

LOG = logging.getLogger(__name__)


class BridgeRunner:
    def __init__(
        self,
        bridge: J1939Bridge,
        bus: ResilientBus,
        poll_period: float = 0.0005,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.bridge = bridge
        self.bus = bus
        self.poll_period = poll_period
        self.clock = clock
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        bus.on_connect = self._on_connect

    def _on_connect(self) -> None:
        # (re)claim our addresses on every new connection (J1939-81: after power-up/bus-off)
        self.bridge.start(self.clock())

    def start(self) -> None:
        self.bus.connect()
        for target, name in ((self._rx_loop, "j1939-rx"), (self._timer_loop, "j1939-timer")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout)
        self._threads.clear()
        self.bus.shutdown()

    def _rx_loop(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.bus.recv(0.05)
                if msg is not None:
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
