"""A python-can bus that survives a full transmit queue, a link that goes down and the bus going
away, and counts what the kernel drops.

* ``send``: a full queue (SocketCAN ENOBUFS / EAGAIN: the interface's queue dropped the frame;
  python-can's "Transmit buffer full": the socket's send buffer is full) is retried
  ``tx_retries`` times after ``tx_retry_delay`` s, then the frame is dropped and counted
  (``tx_dropped_full``). While the queue stays full (a drop within the last ``FULL_HOLD_S``)
  further frames are tried once, without retries. A full queue never restarts the bus.
* Any other error on send or receive (interface down, device gone, hub closed, ...) marks the
  bus lost: it is shut down and re-created by the receive loop with exponential backoff
  (``backoff_initial`` s doubling up to ``backoff_max`` s). The backoff is reset only once a
  frame went out or came in on a new connection, so a bus that opens but fails at once (a
  SocketCAN interface that is down: binding to it succeeds) backs off as well.
* SocketCAN: the interface's state is read from ``/sys/class/net/<channel>/flags`` (IFF_UP).
  While it is down or gone (``ip link del``) no socket is opened (each attempt is counted in
  ``link_down``), and the moment it is up again the bus is re-created without waiting for the
  backoff.
* An outage is logged twice: once when it begins, once when traffic flows again (its length and
  the attempts it took); the attempts in between only count. Failures before the first
  connection are not logged: the owner reports them (the node fails with one line).
* ``on_connect`` is called after every (re)connection, so the owner can restart the address
  claim.
* SocketCAN receive drops: the kernel drops frames silently once a socket's receive buffer is
  full. Its per-socket drop counter (``sk_drops``, the count that ``SO_RXQ_OVFL`` reports) is
  read with ``getsockopt(SO_MEMINFO)`` and summed over reconnections (``rx_kernel_dropped``);
  ``rx_buffer_bytes`` sizes the buffer (``SO_RCVBUFFORCE`` where allowed, else ``SO_RCVBUF``,
  which ``net.core.rmem_max`` caps).
"""

from __future__ import annotations

import errno
import logging
import os
import socket
import struct
import threading
import time
from collections.abc import Callable
from typing import Any

import can

LOG = logging.getLogger(__name__)

TRANSIENT_ERRNOS = {errno.ENOBUFS, errno.EAGAIN}
# python-can's texts for a full queue that carry no errno (socketcan send: select timed out)
_FULL_TEXTS = ("No buffer space", "Transmit buffer full")
FULL_HOLD_S = 0.010  # after a drop for a full queue, no retries for this long
IFF_UP = 0x1
SO_MEMINFO = getattr(socket, "SO_MEMINFO", 55)  # Linux >= 4.6: u32[SK_MEMINFO_VARS]
SK_MEMINFO_DROPS = 8
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)
SYSFS_NET = "/sys/class/net"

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


BUS_KEYS = ("interface", "channel", "bitrate")


def python_can_config(keys: tuple[str, ...] = BUS_KEYS) -> dict[str, Any]:
    """``keys`` as python-can's own configuration gives them, in the order of
    ``can.util.load_config`` (``can.rc``, the CAN_INTERFACE / CAN_CHANNEL / CAN_BITRATE /
    CAN_CONFIG environment, then its files such as ~/.canrc; the legacy ``bustype`` for
    ``interface``), without python-can's defaults: what an empty interface/channel of
    :func:`make_bus_factory` would take."""
    try:
        files = can.util.load_file_config()
    except Exception:  # noqa: BLE001 - an unreadable file is no configuration
        files = {}
    out: dict[str, Any] = {}
    for cfg in (dict(can.rc), can.util.load_environment_config(), dict(files)):
        if cfg.get("bustype") and not cfg.get("interface"):
            cfg["interface"] = cfg["bustype"]  # python-can's legacy key
        for k in keys:
            if k not in out and cfg.get(k) not in (None, ""):
                out[k] = cfg[k]
    return out


def _errno_of(exc: BaseException) -> int | None:
    code = getattr(exc, "error_code", None)
    if isinstance(code, int):
        return code
    code = getattr(exc, "errno", None)
    return code if isinstance(code, int) else None


def is_queue_full(exc: BaseException) -> bool:
    """True for a full transmit queue: ENOBUFS / EAGAIN, or python-can's text for it."""
    if _errno_of(exc) in TRANSIENT_ERRNOS:
        return True
    return isinstance(exc, can.CanOperationError) and any(t in str(exc) for t in _FULL_TEXTS)


def netdev_up(name: str, root: str = SYSFS_NET) -> bool | None:
    """IFF_UP of network interface ``name`` (``<root>/<name>/flags``); None when there is no
    such interface or its flags cannot be read."""
    if not name or "/" in name or name in (".", ".."):
        return None
    try:
        with open(os.path.join(root, name, "flags")) as f:
            return bool(int(f.read().strip(), 16) & IFF_UP)
    except (OSError, ValueError):
        return None


AF_CAN = getattr(socket, "AF_CAN", 29)


def kernel_socket(bus: object, families: tuple[int, ...] = (AF_CAN,)) -> socket.socket | None:
    """The kernel CAN socket under a python-can bus (SocketCAN's ``bus.socket``), else None
    (python-can-remote's ``bus.socket`` is its TCP connection to the hub)."""
    sock = getattr(bus, "socket", None)
    if isinstance(sock, socket.socket) and sock.family in families:
        return sock
    return None


def socket_drops(sock: socket.socket) -> int | None:
    """Frames the kernel dropped for this socket (``sk_drops``: receive buffer full), or None
    where the kernel does not tell (no SO_MEMINFO, a closed socket)."""
    try:
        raw = sock.getsockopt(socket.SOL_SOCKET, SO_MEMINFO, 4 * (SK_MEMINFO_DROPS + 1))
    except OSError:
        return None
    if len(raw) < 4 * (SK_MEMINFO_DROPS + 1):
        return None
    return int(struct.unpack_from("=I", raw, 4 * SK_MEMINFO_DROPS)[0])


def set_receive_buffer(sock: socket.socket, nbytes: int) -> int:
    """Ask for a receive buffer of ``nbytes`` (SO_RCVBUFFORCE with CAP_NET_ADMIN, else
    SO_RCVBUF, capped by net.core.rmem_max); returns what the kernel gives (it doubles the
    request for its bookkeeping)."""
    if nbytes > 0:
        try:
            sock.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, nbytes)
        except OSError:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, nbytes)
    return int(sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF))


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
        rx_buffer_bytes: int = 0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        on_connect: Callable[[], None] | None = None,
        sysfs_net: str = SYSFS_NET,
        socket_families: tuple[int, ...] = (AF_CAN,),
    ) -> None:
        """``sysfs_net`` and ``socket_families`` are where the interface state is read and
        which kernel sockets count as the bus's (tests use a sysfs tree of their own and a UDP
        socket where the kernel has no CAN)."""
        self._factory = factory
        self._bus: can.BusABC | None = None
        self._lock = threading.Lock()
        self.tx_retries = tx_retries
        self.tx_retry_delay = tx_retry_delay
        self.backoff_initial = backoff_initial
        self.backoff_max = backoff_max
        self.rx_buffer_bytes = rx_buffer_bytes
        self._backoff = backoff_initial
        self._next_attempt = 0.0
        self._clock = clock
        self._sleep = sleep
        self._sysfs = sysfs_net
        self._families = socket_families
        self.on_connect = on_connect
        self.channel_info = ""
        self.last_error = ""
        self.last_exception: BaseException | None = None  # of the last failed connect
        self._proven = False  # a frame went out or came in on this connection
        self._outage_since: float | None = None
        self._outage_attempts = 0
        self._waiting_for_link = False
        self._last_full = -1e9  # clock of the last drop for a full queue
        self.netdev: str | None = None  # the kernel interface, once a SocketCAN bus opened
        self._sock: socket.socket | None = None
        self.rx_buffer_effective: int | None = None
        self._drops_banked = 0  # of sockets closed before
        self._drops_seen = 0
        self._last_kernel_drop: float | None = None
        self._warned_buffer = False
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
            "link_down": 0,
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
            if self._outage_since is not None:
                self._outage_attempts += 1
            problem = self._link_problem()
            if problem is not None:
                self._failed_locked(problem, link=True)
                return False
            try:
                bus = self._factory()
            except Exception as exc:  # any backend error: retry later
                self._failed_locked(exc)
                return False
            sock = kernel_socket(bus, self._families)
            if sock is not None:
                dev = str(getattr(bus, "channel", "") or "")
                if netdev_up(dev, self._sysfs) is not None:
                    self.netdev = dev
                problem = self._link_problem()
                if problem is not None:
                    # binding to an interface that is down succeeds; sending then fails at once
                    _quiet_shutdown(bus)
                    self._failed_locked(problem, link=True)
                    return False
                try:
                    self.rx_buffer_effective = set_receive_buffer(sock, self.rx_buffer_bytes)
                except OSError as exc:
                    LOG.warning("rx_buffer_bytes: cannot set the receive buffer (%s)", exc)
                self._sock = sock
                self._drops_seen = 0
            self._bus = bus
            self._proven = False
            self._waiting_for_link = False
            self.counters["connects"] += 1
            self.channel_info = str(getattr(bus, "channel_info", ""))
            quiet = self._outage_since is not None
        (LOG.debug if quiet else LOG.info)("CAN bus up: %s", self.channel_info)
        self._check_buffer()
        if self.on_connect is not None:
            self.on_connect()
        return True

    def _link_problem(self) -> OSError | None:
        """Why the known SocketCAN interface cannot carry frames now (down, or gone), or
        None (up, or no interface known)."""
        dev = self.netdev
        if dev is None:
            return None
        state = netdev_up(dev, self._sysfs)
        if state is True:
            return None
        if state is False:
            return OSError(errno.ENETDOWN, f"link {dev} is down (ip link set {dev} up)")
        return OSError(errno.ENODEV, f"interface {dev} does not exist")

    def _failed_locked(self, exc: BaseException, link: bool = False) -> None:
        """A connection attempt failed: count it, back off, log it if it opens an outage."""
        self.counters["connect_failures"] += 1
        if link:
            self.counters["link_down"] += 1
        self._waiting_for_link = link
        self.last_error = f"connect: {exc!r}"
        self.last_exception = exc
        self._schedule_retry_locked()
        self._begin_outage_locked(f"CAN bus connect failed ({exc})")

    def _schedule_retry_locked(self) -> None:
        self._next_attempt = self._clock() + self._backoff
        self._backoff = min(self._backoff * 2.0, self.backoff_max)

    def _begin_outage_locked(self, what: str) -> None:
        """Open an outage (logged once) unless one is open; before the first connection the
        owner reports the failure (the node: one line, exit 2), so nothing is logged."""
        if self.counters["connects"] == 0:
            return
        if self._outage_since is None:
            self._outage_since = self._clock()
            self._outage_attempts = 0
            LOG.warning(
                "%s; reconnecting (backoff %.1f s doubling to %.1f s, logged again when "
                "traffic flows)",
                what,
                self._next_attempt - self._clock(),
                self.backoff_max,
            )
        else:
            LOG.debug("%s (retry in %.1f s)", what, self._next_attempt - self._clock())

    def _traffic(self) -> None:
        """A frame went out or came in: the connection is proven, an outage is over."""
        if self._proven:
            return
        with self._lock:
            self._proven = True
            self._backoff = self.backoff_initial
            since, self._outage_since = self._outage_since, None
        if since is not None:
            LOG.info(
                "CAN bus back after %.1f s (%d reconnect attempts): %s",
                self._clock() - since,
                self._outage_attempts,
                self.channel_info,
            )

    def _lost(self, bus: can.BusABC, exc: BaseException) -> None:
        with self._lock:
            if self._bus is not bus:
                return  # already handled
            self._bus = None
            self._bank_drops_locked()
            self.counters["bus_lost"] += 1
            self.last_error = f"bus lost: {exc!r}"
            if self._link_problem() is not None:
                self._waiting_for_link = True
            self._schedule_retry_locked()
            self._begin_outage_locked(f"CAN bus lost ({exc})")
        _quiet_shutdown(bus)

    def shutdown(self) -> None:
        with self._lock:
            bus, self._bus = self._bus, None
            self._bank_drops_locked()
        if bus is not None:
            _quiet_shutdown(bus)

    # -- kernel receive drops ------------------------------------------------------------
    def _bank_drops_locked(self) -> None:
        if self._sock is not None:
            n = socket_drops(self._sock)
            self._drops_banked += n if n is not None else self._drops_seen
            self._sock = None
            self._drops_seen = 0

    def kernel_rx_dropped(self) -> int | None:
        """Frames the kernel dropped for our sockets (receive buffer full), over all
        connections; None where the bus has no kernel socket (e.g. the hub)."""
        with self._lock:
            sock = self._sock
            if sock is not None:
                n = socket_drops(sock)
                if n is not None and n > self._drops_seen:
                    self._drops_seen = n
                    self._last_kernel_drop = self._clock()
            elif self.netdev is None:
                return None
            return self._drops_banked + self._drops_seen

    def _check_buffer(self) -> None:
        eff = self.rx_buffer_effective
        if self.rx_buffer_bytes and eff is not None and eff < self.rx_buffer_bytes:
            if not self._warned_buffer:
                self._warned_buffer = True
                LOG.warning(
                    "rx_buffer_bytes: asked for %d bytes, the kernel gives %d: net.core."
                    "rmem_max caps it without CAP_NET_ADMIN (sysctl -w net.core.rmem_max=%d)",
                    self.rx_buffer_bytes,
                    eff,
                    self.rx_buffer_bytes,
                )

    def status(self, now: float, recent: float = 1.0) -> tuple[int, str, dict[str, str]]:
        """The ``can bus`` diagnostic: level (0 OK, 1 WARN: frames dropped within the last
        ``recent`` s, 2 ERROR: bus lost), message and values."""
        dropped = self.kernel_rx_dropped()
        vals = {k: str(v) for k, v in self.counters.items()}
        vals["rx_kernel_dropped"] = "n/a" if dropped is None else str(dropped)
        vals["rx_buffer_bytes"] = str(self.rx_buffer_effective or "n/a")
        link = netdev_up(self.netdev, self._sysfs) if self.netdev else None
        vals["link"] = "n/a" if link is None else ("up" if link else "down")
        if self._bus is None:
            if self._waiting_for_link:
                what = "down" if link is False else "missing"
                return 2, f"link {self.netdev} {what}, waiting for it", vals
            return 2, "bus lost, reconnecting", vals
        if self._last_kernel_drop is not None and now - self._last_kernel_drop <= recent:
            return 1, "receive buffer full: the kernel dropped frames (rx_kernel_dropped)", vals
        if now - self._last_full <= recent:
            return 1, "transmit queue full: frames dropped (tx_dropped_full)", vals
        return 0, "up", vals

    # -- traffic ---------------------------------------------------------------------
    def send(self, msg: can.Message) -> bool:
        """Send one frame; False if it was dropped (queue full after retries, or bus down)."""
        bus = self._bus
        if bus is None:
            self.counters["tx_dropped_down"] += 1
            return False
        retries = self.tx_retries if self._clock() - self._last_full > FULL_HOLD_S else 0
        for attempt in range(retries + 1):
            try:
                bus.send(msg)
            except Exception as exc:
                if is_queue_full(exc):
                    if attempt < retries:
                        self.counters["tx_retries_full"] += 1
                        self._sleep(self.tx_retry_delay)
                        continue
                    self.counters["tx_dropped_full"] += 1
                    self._last_full = self._clock()
                    self.last_error = f"transmit queue full: {exc}"
                    return False
                self.counters["tx_errors"] += 1
                self._lost(bus, exc)
                return False
            self.counters["tx_ok"] += 1
            self._traffic()
            return True
        return False  # not reached

    def recv(self, timeout: float) -> can.Message | None:
        """Receive one frame (None on timeout). Reconnects (with backoff) while the bus is
        lost, waiting at most ``timeout``; at once when a SocketCAN link comes back up."""
        bus = self._bus
        if bus is None:
            now = self._clock()
            if (
                self._waiting_for_link
                and self.netdev is not None
                and netdev_up(self.netdev, self._sysfs) is True
            ):
                self._next_attempt = now  # the link is back: no need to wait
            wait = self._next_attempt - now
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
            self._traffic()
        return msg
