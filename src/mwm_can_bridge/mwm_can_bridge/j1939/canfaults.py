"""CAN faults of the bridge: frames of one PGN lost, delayed, corrupted, frozen; bus-off.

Plain Python, no ROS. The faults are the ``can.*`` entries of ``MachineState.active_faults``
(:mod:`mwm_common.faults`; the plant is the one fault injector and publishes the active set
in every state): :meth:`CanFaults.update` takes that text, and the bridge passes every frame it
sends (:meth:`send`) and every frame it receives (:meth:`receive`) through here, so that a
fault hits both directions:

=====================  =======================================================================
fault                  effect on the frames of the PGN (sent and received alike)
=====================  =======================================================================
``can.P.lost=s``       the k-th frame since the fault started (k = 1, 2, ...) is lost when
                       floor(k s) > floor((k - 1) s): exactly a share s, evenly spread and
                       deterministic (s = 1: every frame, 0.5: every second, 0.25: every 4th)
``can.P.delayed=d``    every frame is handed on d s late (in order; :meth:`due` releases them)
``can.P.corrupted=s``  the frames chosen as for ``lost`` have every data byte inverted (b ^ 0xFF)
``can.P.frozen``       every frame carries the data of the first frame after the fault started
                       (per identifier and direction)
``can.bus_off``        the bridge neither sends nor receives while active; when it ends, the
                       bridge rejoins (address claim again: :attr:`rejoined` tells the owner)
=====================  =======================================================================

``P`` is a message name of the DBC (``HCMD1``, ``EEC1``) or a PGN number (``61444``,
``0xF004``); a PDU1 PGN matches every destination. Counters per fault and PGN in
:attr:`counts` (``lost.HCMD1``, ``bus_off_events``, ...) and the ``can faults`` diagnostic.
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import can

from mwm_common.faults import Fault, FaultError, of_group

from .codec import J1939Codec

SENT, RECEIVED = "sent", "received"


def frame_pgn(arbitration_id: int) -> int:
    """The PGN of a 29-bit J1939 identifier (PDU1: the destination byte left out)."""
    pgn = (arbitration_id >> 8) & 0x3FFFF
    return pgn & 0x3FF00 if (pgn >> 8) & 0xFF < 240 else pgn


def chosen(k: int, share: float) -> bool:
    """Is the k-th frame (k >= 1) one of a share ``share``: floor(k s) > floor((k - 1) s)."""
    return math.floor(k * share + 1e-9) > math.floor((k - 1) * share + 1e-9)


@dataclass
class _PgnFaults:
    label: str
    lost: float = 0.0
    delayed: float = 0.0
    corrupted: float = 0.0
    frozen: bool = False


@dataclass
class CanFaults:
    codec: J1939Codec
    text: str = ""
    bus_off: bool = False
    bus_off_since: float | None = None
    rejoined: bool = False  # set when a bus-off ended; the owner re-claims and clears it
    counts: collections.Counter[str] = field(default_factory=collections.Counter)
    _by_pgn: dict[int, _PgnFaults] = field(default_factory=dict)
    _k: collections.Counter[tuple[str, int, str]] = field(default_factory=collections.Counter)
    _frozen: dict[tuple[int, str], bytes] = field(default_factory=dict)
    _held: list[tuple[float, str, can.Message]] = field(default_factory=list)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    problem: str = ""  # a can.* fault the bridge cannot apply (unknown PGN name)

    # -- the active set ----------------------------------------------------------------
    def pgn_of(self, name: str) -> int:
        """A PGN given as a DBC message name or a number; FaultError when unknown."""
        try:
            return int(name, 0)
        except ValueError:
            pass
        try:
            return int(self.codec.message(name).pgn)
        except Exception:
            raise FaultError(f"can.{name}: no message '{name}' in the DBC") from None

    def update(self, text: str, now: float) -> None:
        """The active fault set (``MachineState.active_faults``); cheap when unchanged."""
        if text == self.text:
            return
        with self._lock:
            self.text = text
            try:
                faults: tuple[Fault, ...] = of_group(text, "can")
            except FaultError as exc:
                self.problem = str(exc)
                faults = ()
            by_pgn: dict[int, _PgnFaults] = {}
            off = False
            for f in faults:
                if f.target == "can" and f.mode == "bus_off":
                    off = True
                    continue
                try:
                    pgn = self.pgn_of(f.pgn)
                except FaultError as exc:
                    self.problem = str(exc)
                    continue
                pf = by_pgn.setdefault(pgn, _PgnFaults(f.pgn))
                if f.mode == "frozen":
                    pf.frozen = True
                else:
                    setattr(pf, f.mode, f.value)
            # a fault that ends or starts anew counts its frames from 1 again
            for kk in [k for k in self._k if k[1] not in by_pgn]:
                del self._k[kk]
            for fk in [k for k in self._frozen if k[0] not in by_pgn or not by_pgn[k[0]].frozen]:
                del self._frozen[fk]
            self._by_pgn = by_pgn
            if off and not self.bus_off:
                self.bus_off, self.bus_off_since = True, now
                self.counts["bus_off_events"] += 1
            elif not off and self.bus_off:
                self.bus_off, self.bus_off_since = False, None
                self.rejoined = True
                self._held.clear()

    # -- frames ------------------------------------------------------------------------
    def _apply(
        self, frame: can.Message, direction: str, now: float
    ) -> tuple[can.Message | None, bool]:
        """(the frame as the faults make it or None, held back for later)."""
        if not frame.is_extended_id:
            return frame, False
        pgn = frame_pgn(frame.arbitration_id)
        pf = self._by_pgn.get(pgn)
        if pf is None:
            return frame, False
        if pf.lost > 0:
            self._k[("lost", pgn, direction)] += 1
            if chosen(self._k[("lost", pgn, direction)], pf.lost):
                self.counts[f"lost.{pf.label}"] += 1
                return None, False
        data = bytes(frame.data)
        if pf.frozen:
            key = (pgn, direction)
            data = self._frozen.setdefault(key, data)
            self.counts[f"frozen.{pf.label}"] += 1
        if pf.corrupted > 0:
            self._k[("corrupted", pgn, direction)] += 1
            if chosen(self._k[("corrupted", pgn, direction)], pf.corrupted):
                data = bytes(b ^ 0xFF for b in data)
                self.counts[f"corrupted.{pf.label}"] += 1
        if data != bytes(frame.data):
            frame = can.Message(
                arbitration_id=frame.arbitration_id,
                data=data,
                is_extended_id=True,
                timestamp=frame.timestamp,
                channel=frame.channel,
            )
        if pf.delayed > 0:
            self.counts[f"delayed.{pf.label}"] += 1
            self._held.append((now + pf.delayed, direction, frame))
            return None, True
        return frame, False

    def send(self, frame: can.Message, now: float, send: Callable[[can.Message], bool]) -> bool:
        """Send ``frame`` through ``send`` as the faults allow. True when it went out (or is
        held back to go out later); False when bus-off or lost (the caller counts it)."""
        with self._lock:
            if self.bus_off:
                self.counts["bus_off_tx_dropped"] += 1
                return False
            out, held = (frame, False) if not self._by_pgn else self._apply(frame, SENT, now)
        if out is None:
            return held
        return send(out)

    def receive(self, frame: can.Message, now: float) -> can.Message | None:
        """The received frame as the faults make it (None: lost, held back or bus-off)."""
        with self._lock:
            if self.bus_off:
                self.counts["bus_off_rx_dropped"] += 1
                return None
            if not self._by_pgn:
                return frame
            return self._apply(frame, RECEIVED, now)[0]

    def due(self, now: float) -> tuple[list[can.Message], list[can.Message]]:
        """Delayed frames whose time has come: (to send, to handle as received)."""
        if not self._held:
            return [], []
        with self._lock:
            ready = [h for h in self._held if h[0] <= now]
            self._held = [h for h in self._held if h[0] > now]
        return [f for _, d, f in ready if d == SENT], [f for _, d, f in ready if d == RECEIVED]

    def next_due(self) -> float | None:
        return min((h[0] for h in self._held), default=None)

    # -- diagnostics -------------------------------------------------------------------
    def diag_values(self) -> dict[str, str]:
        with self._lock:
            vals = {"active": ";".join(f for f in self.text.split(";") if f.startswith("can"))}
            vals["bus_off"] = str(self.bus_off)
            vals["bus_off_events"] = str(self.counts["bus_off_events"])
            vals.update(
                {k: str(v) for k, v in sorted(self.counts.items()) if k != "bus_off_events"}
            )
            if self.problem:
                vals["problem"] = self.problem
            return vals
