"""A python-can bus that survives a full transmit queue and the bus going away.

* ``send``: ENOBUFS / EAGAIN (socketcan transmit queue full) is retried ``tx_retries`` times
  after ``tx_retry_delay`` s, then the frame is dropped and counted (``tx_dropped_full``).
  Any other error on send or receive (interface down, device gone, hub closed, ...) marks the
  bus lost: it is shut down and re-created with exponential backoff (``backoff_initial`` s
  doubling up to ``backoff_max`` s) by the receive loop. While lost, frames to send are dropped
  and counted (``tx_dropped_down``). ``on_connect`` is called after every (re)connection, so the
  owner can restart the address claim.
"""

from __future__ import annotations

import errno
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import can

LOG = logging.getLogger(__name__)

TRANSIENT_ERRNOS = {errno.ENOBUFS, errno.EAGAIN}

BusFactory = Callable[[], can.BusABC]


def make_bus_factory(
    interface: str = "", channel: str = "", bitrate: int = 0, **kwargs: Any
) -> BusFactory:
    """Factory calling ``can.Bus``; empty interface/channel fall back to python-can's own
    configuration (CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG environment, ~/.canrc)."""
    config: dict[str, Any] = dict(kwargs)
    if interface:
        config["interface"] = interface
    if channel:
        config["channel"] = channel
    if bitrate > 0:
        config["bitrate"] = bitrate

    def factory() -> can.BusABC:
        return can.Bus(**config)

    return factory


def _errno_of(exc: BaseException) -> int | None:
    code = getattr(exc, "error_code", None)
    if isinstance(code, int):
        return code
    code = getattr(exc, "errno", None)
    return code if isinstance(code, int) else None


def _quiet_shutdown(bus: can.BusABC) -> None:
    """Shut a (possibly broken) bus down; never raises, and keeps python-can's ``__del__``
    from trying again."""
    try:
        bus.shutdown()
    except Exception:  # shutting down a broken bus may fail as well
        pass
    finally:
        try:
            bus._is_shutdown = True
        except AttributeError:
            pass


class ResilientBus:
    """Thread-safe wrapper: one thread receives (and reconnects), any thread sends."""

    def __init__(
        self,
        factory: BusFactory,
        *,
        tx_retries: int = 2,
        tx_retry_delay: float = 0.0005,
        backoff_initial: float = 0.1,
        backoff_max: float = 5.0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        on_connect: Callable[[], None] | None = None,
    ) -> None:
        self._factory = factory
        self._bus: can.BusABC | None = None
        self._lock = threading.Lock()
        self.tx_retries = tx_retries
        self.tx_retry_delay = tx_retry_delay
        self.backoff_initial = backoff_initial
        self.backoff_max = backoff_max
        self._backoff = backoff_initial
        self._next_attempt = 0.0
        self._clock = clock
        self._sleep = sleep
        self.on_connect = on_connect
        self.channel_info = ""
        self.last_error = ""
        self.last_exception: BaseException | None = None  # of the last failed connect
        self.counters: dict[str, int] = {
            "tx_ok": 0,
            "tx_retries_full": 0,
            "tx_dropped_full": 0,
            "tx_dropped_down": 0,
            "tx_errors": 0,
            "rx_frames": 0,
            "rx_errors": 0,
            "connects": 0,
            "connect_failures": 0,
            "bus_lost": 0,
        }

    @property
    def is_up(self) -> bool:
        return self._bus is not None

    # -- connection ----------------------------------------------------------------------
    def connect(self) -> bool:
        """Try to (re)create the bus now. True on success."""
        with self._lock:
            if self._bus is not None:
                return True
            try:
                bus = self._factory()
            except Exception as exc:  # any backend error: retry later
                self.counters["connect_failures"] += 1
                self.last_error = f"connect: {exc!r}"
                self.last_exception = exc
                self._next_attempt = self._clock() + self._backoff
                self._backoff = min(self._backoff * 2.0, self.backoff_max)
                LOG.warning(
                    "CAN bus connect failed (%s); retry in %.1f s",
                    exc,
                    self._next_attempt - self._clock(),
                )
                return False
            self._bus = bus
            self._backoff = self.backoff_initial
            self.counters["connects"] += 1
            self.channel_info = str(getattr(bus, "channel_info", ""))
        LOG.info("CAN bus up: %s", self.channel_info)
        if self.on_connect is not None:
            self.on_connect()
        return True

    def _lost(self, bus: can.BusABC, exc: BaseException) -> None:
        with self._lock:
            if self._bus is not bus:
                return  # already handled
            self._bus = None
            self.counters["bus_lost"] += 1
            self.last_error = f"bus lost: {exc!r}"
            self._next_attempt = self._clock() + self._backoff
        LOG.warning("CAN bus lost (%s); reconnecting", exc)
        _quiet_shutdown(bus)

    def shutdown(self) -> None:
        with self._lock:
            bus, self._bus = self._bus, None
        if bus is not None:
            _quiet_shutdown(bus)

    # -- traffic ---------------------------------------------------------------------
    def send(self, msg: can.Message) -> bool:
        """Send one frame; False if it was dropped (queue full after retries, or bus down)."""
        bus = self._bus
        if bus is None:
            self.counters["tx_dropped_down"] += 1
            return False
        for attempt in range(self.tx_retries + 1):
            try:
                bus.send(msg)
                self.counters["tx_ok"] += 1
                return True
            except Exception as exc:
                if (
                    _errno_of(exc) in TRANSIENT_ERRNOS
                    or isinstance(exc, can.CanOperationError)
                    and "No buffer space" in str(exc)
                ):
                    if attempt < self.tx_retries:
                        self.counters["tx_retries_full"] += 1
                        self._sleep(self.tx_retry_delay)
                        continue
                    self.counters["tx_dropped_full"] += 1
                    self.last_error = f"transmit queue full: {exc}"
                    return False
                self.counters["tx_errors"] += 1
                self._lost(bus, exc)
                return False
        return False  # not reached

    def recv(self, timeout: float) -> can.Message | None:
        """Receive one frame (None on timeout). Reconnects (with backoff) while the bus is
        lost, waiting at most ``timeout``."""
        bus = self._bus
        if bus is None:
            wait = self._next_attempt - self._clock()
            if wait > 0:
                self._sleep(min(wait, timeout))
                return None
            if not self.connect():
                return None
            bus = self._bus
            if bus is None:
                return None
        try:
            msg = bus.recv(timeout)
        except Exception as exc:
            self.counters["rx_errors"] += 1
            self._lost(bus, exc)
            return None
        if msg is not None:
            self.counters["rx_frames"] += 1
        return msg
