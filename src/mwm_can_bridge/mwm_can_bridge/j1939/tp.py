"""SAE J1939-21 transport protocol: messages of 9..1785 bytes in TP.CM / TP.DT frames.

Plain Python, no threads, no sleeps: every method takes the time ``now`` [s] and :meth:`poll`
runs the timers, so tests drive it with an exact clock.

Frames (priority 7 by default; ``DA`` = destination, ``SA`` = source):

* TP.CM, PGN 60416 (0xEC00), ID ``0x1CEC<DA><SA>``, 8 bytes, byte 1 = control byte:

  ===========  ====  ===========================================================================
  control      byte  bytes 2..8
  ===========  ====  ===========================================================================
  RTS           16   2-3 total size (LE), 4 packets, 5 max packets per CTS (0xFF no limit), 6-8 PGN
  CTS           17   2 packets to send (0 = hold), 3 next packet number, 4-5 0xFF, 6-8 PGN
  EndOfMsgAck   19   2-3 total size, 4 packets, 5 0xFF, 6-8 PGN
  BAM           32   2-3 total size, 4 packets, 5 0xFF, 6-8 PGN (DA = 0xFF)
  Abort        255   2 reason, 3-5 0xFF, 6-8 PGN
  ===========  ====  ===========================================================================

* TP.DT, PGN 60160 (0xEB00), ID ``0x1CEB<DA><SA>``, 8 bytes: byte 1 sequence number 1..255,
  bytes 2-8 data (7 bytes per packet; the last packet is padded with 0xFF).

Sessions: at most one per (source, destination) and direction, as J1939-21 allows (a BAM is the
session (source, 0xFF)). A BAM's data packets follow 50 ms apart (``bam_interval``, J1939-21:
50..200 ms). RTS/CTS: the receiver grants ``cts_window`` packets per CTS (at most what the RTS
allows); the sender sends a granted window at once (well within Tr).

Timeouts (J1939-21): Tr 200 ms (a node's response time: ours are immediate), Th 500 ms (a
receiver holding the connection repeats CTS(0) within Th; ours never holds), T1 750 ms (receiver:
between data packets), T2 1250 ms (receiver: after a CTS until the first data packet), T3
1250 ms (sender: after the last packet of a window, or the RTS, until a CTS or EndOfMsgAck), T4
1050 ms (sender: after a CTS(0) hold until the next CTS). A timed-out RTS/CTS session is closed
with a Connection Abort (reason 3); a timed-out BAM reception is dropped silently (no aborts on
broadcast).
"""

from __future__ import annotations

import collections
import enum
from collections.abc import Callable
from dataclasses import dataclass, field

from .ids import GLOBAL_ADDRESS, pack_id

PGN_TP_CM = 0xEC00  # 60416
PGN_TP_DT = 0xEB00  # 60160
TP_PRIORITY = 7
MAX_SIZE = 1785  # 255 packets x 7 bytes
PACKET_DATA = 7

CM_RTS, CM_CTS, CM_EOMA, CM_BAM, CM_ABORT = 16, 17, 19, 32, 255

# timeouts [s] (J1939-21)
TR, TH, T1, T2, T3, T4 = 0.200, 0.500, 0.750, 1.250, 1.250, 1.050


class AbortReason(enum.IntEnum):
    """Connection Abort reasons (J1939-21, TP.CM_Abort byte 2)."""

    BUSY = 1  # already in one or more connection managed sessions, cannot support another
    RESOURCES = 2  # system resources were needed for another task
    TIMEOUT = 3  # a timeout occurred
    CTS_WHILE_SENDING = 4  # CTS received while a data transfer is in progress
    RETRANSMIT_LIMIT = 5  # maximum retransmit request limit reached
    UNEXPECTED_DT = 6  # unexpected data transfer packet
    BAD_SEQUENCE = 7  # bad sequence number
    DUPLICATE_SEQUENCE = 8  # duplicate sequence number
    TOO_LARGE = 9  # total message size > 1785 bytes


def packets_for(size: int) -> int:
    return (size + PACKET_DATA - 1) // PACKET_DATA


def _pgn3(pgn: int) -> bytes:
    return pgn.to_bytes(3, "little")


def cm_rts(size: int, packets: int, max_per_cts: int, pgn: int) -> bytes:
    return bytes([CM_RTS]) + size.to_bytes(2, "little") + bytes([packets, max_per_cts]) + _pgn3(pgn)


def cm_cts(count: int, next_packet: int, pgn: int) -> bytes:
    return bytes([CM_CTS, count, next_packet, 0xFF, 0xFF]) + _pgn3(pgn)


def cm_eoma(size: int, packets: int, pgn: int) -> bytes:
    return bytes([CM_EOMA]) + size.to_bytes(2, "little") + bytes([packets, 0xFF]) + _pgn3(pgn)


def cm_bam(size: int, packets: int, pgn: int) -> bytes:
    return bytes([CM_BAM]) + size.to_bytes(2, "little") + bytes([packets, 0xFF]) + _pgn3(pgn)


def cm_abort(reason: int, pgn: int) -> bytes:
    return bytes([CM_ABORT, reason, 0xFF, 0xFF, 0xFF]) + _pgn3(pgn)


def dt_packet(data: bytes, seq: int) -> bytes:
    """TP.DT ``seq`` (1-based) of ``data``: sequence number + 7 bytes, padded with 0xFF."""
    chunk = data[(seq - 1) * PACKET_DATA : seq * PACKET_DATA]
    return bytes([seq]) + chunk + b"\xff" * (PACKET_DATA - len(chunk))


Send = Callable[[str, int, bytes], bool]  # (frame kind "TP.CM"/"TP.DT", 29-bit ID, data)
Deliver = Callable[[int, int, int, bytes], None]  # (pgn, source, destination, data)
Done = Callable[[bool, str], None]  # (success, reason text)


@dataclass
class TpConfig:
    bam_interval: float = 0.050  # s between BAM data packets (J1939-21: 50..200 ms)
    cts_window: int = 16  # packets granted per CTS as receiver
    priority: int = TP_PRIORITY
    tr: float = TR
    th: float = TH
    t1: float = T1
    t2: float = T2
    t3: float = T3
    t4: float = T4


class _S(enum.Enum):
    WAIT_CTS = "wait_cts"  # sender: RTS or a window sent, waiting CTS/EOMA (T3)
    HOLD = "hold"  # sender: CTS(0) received, waiting the next CTS (T4)
    BAM = "bam"  # sender: sending BAM packets
    RX_DATA = "rx_data"  # receiver: waiting data packets (T2 after CTS, T1 between)
    RX_BAM = "rx_bam"  # receiver: BAM packets (T1 between)


@dataclass
class _Session:
    state: _S
    pgn: int
    source: int
    destination: int
    data: bytearray
    size: int
    packets: int
    deadline: float
    next_seq: int = 1  # next packet to send / expected
    window_end: int = 0  # receiver: last packet of the granted window
    max_per_cts: int = 0xFF
    done: Done | None = None
    received: set[int] = field(default_factory=set)
    window_rx: int = 0  # receiver: packets received since the last CTS


class Transport:
    """Sender and receiver of J1939-21 TP for the local addresses ``owns(address)``."""

    def __init__(
        self,
        send: Send,
        deliver: Deliver,
        owns: Callable[[int], bool],
        config: TpConfig | None = None,
    ) -> None:
        self._send = send
        self._deliver = deliver
        self._owns = owns
        self.cfg = config or TpConfig()
        self.tx: dict[tuple[int, int], _Session] = {}  # (our source, destination)
        self.rx: dict[tuple[int, int], _Session] = {}  # (remote source, destination)
        self.events: collections.Counter[str] = collections.Counter()

    # -- sending -------------------------------------------------------------------------
    def busy(self, source: int, destination: int | None) -> bool:
        return (source, GLOBAL_ADDRESS if destination is None else destination) in self.tx

    def send_message(
        self,
        pgn: int,
        data: bytes,
        source: int,
        destination: int | None,
        now: float,
        done: Done | None = None,
    ) -> bool:
        """Start sending ``data`` (9..1785 bytes) of ``pgn``: BAM to global (``destination``
        None or 0xFF), RTS/CTS otherwise. False (nothing sent) if a session with that
        destination is open or the size is out of range."""
        dest = GLOBAL_ADDRESS if destination is None else destination
        if not 9 <= len(data) <= MAX_SIZE or (source, dest) in self.tx:
            self.events["tp_tx_refused"] += 1
            return False
        n = packets_for(len(data))
        bam = dest == GLOBAL_ADDRESS
        s = _Session(
            _S.BAM if bam else _S.WAIT_CTS,
            pgn,
            source,
            dest,
            bytearray(data),
            len(data),
            n,
            now + (self.cfg.bam_interval if bam else self.cfg.t3),
            done=done,
        )
        self.tx[(source, dest)] = s  # before the first frame: its answer may come at once
        first = cm_bam(len(data), n, pgn) if bam else cm_rts(len(data), n, 0xFF, pgn)
        if not self._cm(source, dest, first):
            self.tx.pop((source, dest), None)
            return False
        self.events["tp_bam_sent" if bam else "tp_rts_sent"] += 1
        return True

    # -- frames --------------------------------------------------------------------------
    def handle(self, pgn: int, source: int, destination: int, data: bytes, now: float) -> None:
        """A received TP.CM (``pgn`` 0xEC00) or TP.DT (0xEB00) frame."""
        if len(data) < 8:
            self.events["tp_bad_frame"] += 1
            return
        if pgn == PGN_TP_CM:
            self._on_cm(source, destination, data, now)
        elif pgn == PGN_TP_DT:
            self._on_dt(source, destination, data, now)

    def _on_cm(self, src: int, dst: int, d: bytes, now: float) -> None:
        ctrl = d[0]
        pgn = int.from_bytes(d[5:8], "little")
        if ctrl == CM_BAM:
            if dst != GLOBAL_ADDRESS:
                self.events["tp_bad_frame"] += 1
                return
            size, n = int.from_bytes(d[1:3], "little"), d[3]
            if (src, dst) in self.rx:
                self.events["tp_bam_replaced"] += 1  # a new BAM ends the old one (J1939-21)
            if not 9 <= size <= MAX_SIZE or n != packets_for(size):
                self.events["tp_bad_frame"] += 1
                self.rx.pop((src, dst), None)
                return
            self.rx[(src, dst)] = _Session(
                _S.RX_BAM, pgn, src, dst, bytearray(), size, n, now + self.cfg.t1
            )
            return
        if dst == GLOBAL_ADDRESS or not self._owns(dst):
            return  # connection mode is destination specific; not to us
        if ctrl == CM_RTS:
            self._on_rts(src, dst, d, pgn, now)
        elif ctrl in (CM_CTS, CM_EOMA):
            self._on_cts_eoma(ctrl, src, dst, d, pgn, now)
        elif ctrl == CM_ABORT:
            self.events["tp_abort_received"] += 1
            try:
                reason = AbortReason(d[1]).name.lower()
            except ValueError:
                reason = str(d[1])
            # an abort from the other end closes our session with it in either direction
            s = self.tx.pop((dst, src), None)
            if s is not None and s.pgn == pgn:
                self._finish(s, False, f"aborted by 0x{src:02X}: {reason}")
            elif s is not None:
                self.tx[(dst, src)] = s
            r = self.rx.get((src, dst))
            if r is not None and r.pgn == pgn:
                del self.rx[(src, dst)]
        else:
            self.events["tp_bad_frame"] += 1

    def _on_rts(self, src: int, dst: int, d: bytes, pgn: int, now: float) -> None:
        size, n, max_per = int.from_bytes(d[1:3], "little"), d[3], d[4]
        if (src, dst) in self.rx:
            # one session per pair: refuse the second, keep the first (J1939-21 reason 1)
            self._abort(dst, src, pgn, AbortReason.BUSY, count_as="busy")
            return
        if size > MAX_SIZE:
            self._abort(dst, src, pgn, AbortReason.TOO_LARGE, count_as="too_large")
            return
        if size < 9 or n != packets_for(size):
            self.events["tp_bad_frame"] += 1
            return
        s = _Session(_S.RX_DATA, pgn, src, dst, bytearray(), size, n, now + self.cfg.t2)
        s.max_per_cts = max_per if max_per else 0xFF
        self.rx[(src, dst)] = s
        self._grant(s, now)

    def _grant(self, s: _Session, now: float) -> None:
        count = min(self.cfg.cts_window, s.max_per_cts, s.packets - s.next_seq + 1)
        s.window_end = s.next_seq + count - 1
        s.window_rx = 0
        s.deadline = now + self.cfg.t2
        self._cm(s.destination, s.source, cm_cts(count, s.next_seq, s.pgn))

    def _on_cts_eoma(self, ctrl: int, src: int, dst: int, d: bytes, pgn: int, now: float) -> None:
        s = self.tx.get((dst, src))
        if s is None or s.pgn != pgn or s.state is _S.BAM:
            self.events["tp_unexpected_cm"] += 1
            return
        if ctrl == CM_EOMA:
            del self.tx[(dst, src)]
            self.events["tp_rts_completed"] += 1
            self._finish(s, True, "acknowledged")
            return
        count, nxt = d[1], d[2]
        if count == 0:
            s.state, s.deadline = _S.HOLD, now + self.cfg.t4
            return
        if not 1 <= nxt <= s.packets or nxt + count - 1 > s.packets:
            self._abort(s.source, s.destination, s.pgn, AbortReason.BAD_SEQUENCE, "bad_cts")
            del self.tx[(dst, src)]
            self._finish(s, False, "CTS outside the message")
            return
        for seq in range(nxt, nxt + count):
            self._dt(s.source, s.destination, dt_packet(bytes(s.data), seq))
        s.state, s.deadline = _S.WAIT_CTS, now + self.cfg.t3

    def _on_dt(self, src: int, dst: int, d: bytes, now: float) -> None:
        s = self.rx.get((src, dst))
        if s is None:
            if dst != GLOBAL_ADDRESS and self._owns(dst):
                self.events["tp_unexpected_dt"] += 1
            return
        seq = d[0]
        if s.state is _S.RX_DATA and seq in s.received:
            self._abort(dst, src, s.pgn, AbortReason.DUPLICATE_SEQUENCE, "duplicate_sequence")
            del self.rx[(src, dst)]
            return
        if seq != s.next_seq:
            if s.state is _S.RX_BAM:
                self.events["tp_bam_bad_sequence"] += 1
                del self.rx[(src, dst)]
            else:
                self._abort(dst, src, s.pgn, AbortReason.BAD_SEQUENCE, "bad_sequence")
                del self.rx[(src, dst)]
            return
        s.received.add(seq)
        s.window_rx += 1
        s.data += d[1:8]
        s.next_seq += 1
        s.deadline = now + self.cfg.t1
        if seq == s.packets:
            del self.rx[(src, dst)]
            payload = bytes(s.data[: s.size])
            if s.state is _S.RX_DATA:
                self._cm(dst, src, cm_eoma(s.size, s.packets, s.pgn))
                self.events["tp_rts_received"] += 1
            else:
                self.events["tp_bam_received"] += 1
            self._deliver(s.pgn, src, dst, payload)
        elif s.state is _S.RX_DATA and seq == s.window_end:
            self._grant(s, now)

    # -- timers --------------------------------------------------------------------------
    def poll(self, now: float) -> None:
        for key, s in list(self.tx.items()):
            if s.state is _S.BAM:
                while s.deadline <= now + 1e-9 and s.next_seq <= s.packets:
                    self._dt(s.source, s.destination, dt_packet(bytes(s.data), s.next_seq))
                    s.next_seq += 1
                    s.deadline += self.cfg.bam_interval
                if s.next_seq > s.packets:
                    del self.tx[key]
                    self._finish(s, True, "broadcast")
            elif s.deadline <= now:
                which = "t4" if s.state is _S.HOLD else "t3"
                self.events[f"tp_timeout_{which}"] += 1
                self._abort(s.source, s.destination, s.pgn, AbortReason.TIMEOUT, None)
                del self.tx[key]
                self._finish(s, False, f"timeout {which.upper()}")
        for key, s in list(self.rx.items()):
            if s.deadline > now:
                continue
            del self.rx[key]
            if s.state is _S.RX_BAM:
                self.events["tp_timeout_bam_t1"] += 1
                continue
            which = "t1" if s.window_rx else "t2"  # T2: nothing since the CTS
            self.events[f"tp_timeout_{which}"] += 1
            self._abort(s.destination, s.source, s.pgn, AbortReason.TIMEOUT, None)

    def next_wake(self) -> float | None:
        times = [s.deadline for s in self.tx.values()] + [s.deadline for s in self.rx.values()]
        return min(times) if times else None

    # -- helpers -------------------------------------------------------------------------
    def _finish(self, s: _Session, ok: bool, why: str) -> None:
        if s.done is not None:
            s.done(ok, why)

    def _abort(
        self, src: int, dst: int, pgn: int, reason: AbortReason, count_as: str | None
    ) -> None:
        self.events["tp_abort_sent"] += 1
        if count_as is not None:
            self.events[f"tp_abort_{count_as}"] += 1
        self._cm(src, dst, cm_abort(int(reason), pgn))

    def _cm(self, src: int, dst: int, data: bytes) -> bool:
        return self._send("TP.CM", pack_id(PGN_TP_CM, src, dst, self.cfg.priority), data)

    def _dt(self, src: int, dst: int, data: bytes) -> bool:
        return self._send("TP.DT", pack_id(PGN_TP_DT, src, dst, self.cfg.priority), data)
