"""J1939-73 diagnostic messages DM1 / DM2 / DM11 of the emulated CAs, over the J1939-21 TP.

Layouts (the DBC's DM1 and DM2 messages, packed by cantools through :class:`.codec.J1939Codec`):
byte 1 lamps (bits 1-2 protect lamp PL, 3-4 amber warning AWL, 5-6 red stop RSL, 7-8 MIL: 00
off, 01 on), byte 2 the lamps' flash codes (11 = do not flash: the emulator never flashes),
then one 4-byte DTC per fault: bytes 3-4 SPN bits 0-15, byte 5 bits 1-5 FMI and bits 6-8 SPN
bits 16-18, byte 6 bits 1-7 occurrence count and bit 8 the SPN conversion method (0).

* no DTC: 8 bytes with the DTC ``00 00 00 00`` ("no fault") and bytes 7-8 ``FF FF``;
* one DTC: 8 bytes, bytes 7-8 ``FF FF``;
* n > 1 DTCs: 2 + 4n bytes, sent with the transport protocol (BAM to global, RTS/CTS to a
  requester); DTC k lies at bytes 3+4(k-1)..6+4(k-1), the layout of DTC 1.

:class:`DiagnosticService` is the bridge's side: one :class:`.dtc.DtcMonitor` for all emulated
CAs, DM1 every 1 s and at once on a change (at most one on-change DM1 per 100 ms per CA),
Requests for DM1 / DM2 / DM11 (PGN 59904), the TP sessions, counters into the bridge's events.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import can

from mwm_common.diagnostics import ERROR, OK, WARN, Status

from .codec import J1939Codec, Value
from .dtc import LAMPS, Dtc, DtcMonitor, Lamps
from .ids import GLOBAL_ADDRESS, pack_id
from .tp import PGN_TP_CM, PGN_TP_DT, Transport

if TYPE_CHECKING:
    from .bridge import J1939Bridge

PGN_DM1 = 65226  # 0xFECA active DTCs
PGN_DM2 = 65227  # 0xFECB previously active DTCs
PGN_DM11 = 65235  # 0xFED3 clear/reset active DTCs
DM1_PERIOD = 1.0  # s (J1939-73)
DM1_MIN_GAP = 0.100  # s: at most one on-change DM1 per 100 ms per CA
DM_PRIORITY = 6
_TP_PF = {PGN_TP_CM >> 8: "TPCM", PGN_TP_DT >> 8: "TPDT"}
_FIELDS = ("DTC1_SPN", "DTC1_FMI", "DTC1_SPNHigh", "DTC1_OccurrenceCount")


def _lamp_values(lamps: Lamps) -> dict[str, Value]:
    # flash codes not given: sent as 11 (do not flash)
    return {
        "ProtectLampStatus": int(lamps.pl),
        "AmberWarningLampStatus": int(lamps.awl),
        "RedStopLampStatus": int(lamps.rsl),
        "MalfunctionIndicatorLampStatus": int(lamps.mil),
    }


def _dtc_values(d: Dtc) -> dict[str, Value]:
    if not 0 <= d.spn < 1 << 19 or not 0 <= d.fmi < 32 or not 0 <= d.oc < 128:
        raise ValueError(f"DTC out of range: {d}")
    return {
        "DTC1_SPN": d.spn & 0xFFFF,
        "DTC1_SPNHigh": d.spn >> 16,
        "DTC1_FMI": d.fmi,
        "DTC1_OccurrenceCount": d.oc,
        "DTC1_SPNConversionMethod": 0,
    }


def encode_dm(codec: J1939Codec, name: str, lamps: Lamps, dtcs: Iterable[Dtc]) -> bytes:
    """Data of a DM1 / DM2 (``name``) with ``lamps`` and ``dtcs`` (8 bytes for 0 or 1 DTC)."""
    dtcs = list(dtcs)
    lv = _lamp_values(lamps)
    if not dtcs:
        return codec.encode_data(name, {**lv, **_dtc_values(Dtc(0, 0, 0))})
    frames = [codec.encode_data(name, {**lv, **_dtc_values(d)}) for d in dtcs]
    if len(frames) == 1:
        return frames[0]
    return frames[0][:2] + b"".join(f[2:6] for f in frames)


def decode_dm(codec: J1939Codec, name: str, data: bytes) -> tuple[Lamps, list[Dtc]]:
    """Lamps and DTCs of DM1 / DM2 data (8 bytes or 2 + 4n); the "no fault" DTC gives []."""
    if len(data) < 6:
        raise ValueError(f"{name}: {len(data)} bytes, at least 6 needed")
    msg = codec.message(name).message
    n = 1 if len(data) <= 8 else (len(data) - 2) // 4
    lamps: Lamps | None = None
    out: list[Dtc] = []
    for k in range(n):
        frame = data[:2] + data[2 + 4 * k : 6 + 4 * k] + b"\xff\xff"
        decoded = msg.decode(frame, decode_choices=False, scaling=False)
        assert isinstance(decoded, dict)
        raw: dict[str, Any] = decoded
        if lamps is None:
            lamps = Lamps(
                mil=raw["MalfunctionIndicatorLampStatus"] == 1,
                rsl=raw["RedStopLampStatus"] == 1,
                awl=raw["AmberWarningLampStatus"] == 1,
                pl=raw["ProtectLampStatus"] == 1,
            )
        spn = int(raw["DTC1_SPN"]) | int(raw["DTC1_SPNHigh"]) << 16
        fmi, oc = int(raw["DTC1_FMI"]), int(raw["DTC1_OccurrenceCount"])
        if spn == 0 and fmi == 0 and oc == 0:
            continue  # "no fault"
        out.append(Dtc(spn, fmi, oc))
    assert lamps is not None
    return lamps, out


@dataclass
class CaReport:
    """The DTCs of one emulated CA, for the ``dtc`` topic."""

    ca: str
    address: int
    active: list[Dtc]
    previously_active: list[Dtc]
    lamps: Lamps


def dtc_statuses(reports: Iterable[CaReport]) -> list[Status]:
    """The ``dtc`` topic's statuses: one per CA, one value per DTC (README, ROS topic dtc)."""
    out = []
    for r in reports:
        vals = {f"SPN {d.spn} FMI {d.fmi}": f"OC {d.oc} active" for d in r.active}
        vals.update(
            {
                f"SPN {d.spn} FMI {d.fmi}": f"OC {d.oc} previously active"
                for d in r.previously_active
            }
        )
        flags = (r.lamps.mil, r.lamps.rsl, r.lamps.awl, r.lamps.pl)
        lamps = [n for n, on in zip(LAMPS, flags, strict=True) if on]
        vals["lamps"] = " ".join(lamps)
        level = OK if not r.active else (ERROR if r.lamps.rsl else WARN)
        msg = f"{len(r.active)} active, {len(r.previously_active)} previously active"
        out.append(Status(r.ca, level, msg, vals, f"0x{r.address:02X}"))
    return out


class DiagnosticService:
    """DM1 / DM2 / DM11 and the transport protocol for the bridge's emulated CAs.

    Called by :class:`.bridge.J1939Bridge` under its lock: :meth:`update_plant`,
    :meth:`handle_frame` (TP.CM / TP.DT), :meth:`on_request`, :meth:`poll`, :meth:`next_wake`.
    """

    def __init__(self, bridge: J1939Bridge, mirror: bool) -> None:
        self.b = bridge
        self.codec = bridge.codec
        self.monitor = DtcMonitor(mirror=mirror)
        self.tp = Transport(self._send_tp, self._deliver, self._owns)
        self.tp.events = bridge.events  # tp_* counters appear as event.tp_* (diagnostics)
        self.cas = [ca for ca in self.monitor.cas if ca in bridge.claimers]
        self.next_dm1 = dict.fromkeys(self.cas, 0.0)
        self.last_dm1 = dict.fromkeys(self.cas, -1e9)
        self.pending: set[str] = set()
        self._now = 0.0

    # -- inputs ----------------------------------------------------------------------------
    def update_plant(self, state: object, now: float) -> bool:
        from mwm_common.messages import MachineState

        if not isinstance(state, MachineState):
            return False
        before = {ca: self.monitor.active(ca) for ca in self.cas}
        changed = self.monitor.update(state)
        if changed:
            for ca in self.cas:
                if self.monitor.active(ca) != before[ca]:
                    self.pending.add(ca)
        return changed

    def handle_frame(self, frame: can.Message, now: float) -> bool:
        """A TP.CM / TP.DT frame: handled here (True), else the dispatcher's (False)."""
        fid = frame.arbitration_id
        if not frame.is_extended_id or frame.is_error_frame or not 0 <= fid <= 0x1FFFFFFF:
            return False
        kind = _TP_PF.get((fid >> 16) & 0xFF)
        if kind is None or frame.is_remote_frame:
            return False
        self._now = now
        d = self.b.dispatcher
        d.total += 1
        if len(frame.data) < 8:
            d.errors["bad_dlc"] += 1
            return True
        d.rx[kind] += 1
        pgn = PGN_TP_CM if kind == "TPCM" else PGN_TP_DT
        self.tp.handle(pgn, fid & 0xFF, (fid >> 8) & 0xFF, bytes(frame.data), now)
        return True

    def on_request(self, pgn: int, requester: int, dest: int, now: float) -> bool:
        """A Request for ``pgn`` to ``dest``: True if answered here (DM1/DM2/DM11)."""
        if pgn not in (PGN_DM1, PGN_DM2, PGN_DM11):
            return False
        self._now = now
        handled = False
        for ca in self.cas:
            c = self.b.claimers[ca]
            if dest != GLOBAL_ADDRESS and not c.owns(dest):
                continue
            if not c.can_transmit(now):
                continue
            handled = True
            to = None if dest == GLOBAL_ADDRESS else requester
            if pgn == PGN_DM11:
                self.b.events["dm11_clears"] += 1
                if self.monitor.clear(ca):
                    self.pending.add(ca)
                if to is not None:
                    self._ack(ca, 0, requester, pgn, now)
                continue
            name = "DM1" if pgn == PGN_DM1 else "DM2"
            if self._send_dm(name, ca, to, now):
                self.b.events["requests_answered"] += 1
                if pgn == PGN_DM1:
                    self.last_dm1[ca] = now
            elif to is not None:
                self.b.events["dm_requests_busy"] += 1
                self._ack(ca, 3, requester, pgn, now)  # cannot respond: a session is open
        return handled

    # -- timers ----------------------------------------------------------------------------
    def poll(self, now: float) -> None:
        self._now = now
        self.tp.poll(now)
        for ca in self.cas:
            c = self.b.claimers[ca]
            if not c.can_transmit(now):
                continue
            eps = 1e-9
            periodic = now >= self.next_dm1[ca] - eps
            due = periodic or (ca in self.pending and now >= self.last_dm1[ca] + DM1_MIN_GAP - eps)
            if not due or self.tp.busy(c.address, None):
                continue  # a DM1 by BAM still running: the next one waits for its end
            if self._send_dm("DM1", ca, None, now):
                self.last_dm1[ca] = now
                # every 1 s on the schedule; an on-change DM1 restarts the second
                # (a DM1 more than 100 ms late, the first or after a BAM, restarts it too)
                on_time = periodic and now - self.next_dm1[ca] < DM1_MIN_GAP
                self.next_dm1[ca] = (self.next_dm1[ca] if on_time else now) + DM1_PERIOD
                self.pending.discard(ca)

    def next_wake(self) -> float | None:
        times = [self.next_dm1[ca] for ca in self.cas]
        times += [self.last_dm1[ca] + DM1_MIN_GAP for ca in self.pending]
        # a DM1 that waits for an address claim or a running BAM is retried every 5 ms
        times = [max(t, self._now + 0.005) for t in times]
        tp = self.tp.next_wake()
        if tp is not None:
            times.append(tp)
        return min(times) if times else None

    # -- reports ---------------------------------------------------------------------------
    def report(self) -> tuple[int, int, list[CaReport]]:
        """(state changes so far, stamp of the state, one report per CA) under the lock."""
        with self.b._lock:
            m = self.monitor
            reps = [
                CaReport(
                    ca,
                    self.b.claimers[ca].address,
                    m.active(ca),
                    m.previously_active(ca),
                    m.lamps(ca),
                )
                for ca in self.cas
            ]
            return m.changes, m.stamp_ns, reps

    # -- helpers ---------------------------------------------------------------------------
    def _send_dm(self, name: str, ca: str, to: int | None, now: float) -> bool:
        m = self.monitor
        dtcs = m.active(ca) if name == "DM1" else m.previously_active(ca)
        data = encode_dm(self.codec, name, m.lamps(ca), dtcs)
        src = self.b.claimers[ca].address
        pgn = PGN_DM1 if name == "DM1" else PGN_DM2
        if len(data) <= 8:
            fid = pack_id(pgn, src, None, DM_PRIORITY)
            return self.b._send_frame(name, fid, data, now)
        ok = self.tp.send_message(pgn, data, src, to, now)
        if ok:
            self.b.tx[f"{name}.tp"] += 1
        return ok

    def _ack(self, ca: str, control: int, requester: int, pgn: int, now: float) -> None:
        self.b._transmit(
            "ACKM",
            ca,
            {
                "AckControl": control,
                "AckGroupFunction": 0xFF,
                "AckAddress": requester,
                "AckPGN": pgn,
            },
            now,
        )

    def _send_tp(self, kind: str, fid: int, data: bytes) -> bool:
        return self.b._send_frame(kind, fid, data, self._now)

    def _deliver(self, pgn: int, source: int, dest: int, data: bytes) -> None:
        self.b.events["tp_messages_received_ignored"] += 1  # no multi-packet input is used

    def _owns(self, address: int) -> bool:
        return any(c.owns(address) for c in self.b.claimers.values())
