"""SAE J1939-21 29-bit identifier helpers (thin layer over :mod:`cantools.j1939`).

A J1939 identifier is ``priority(3) | reserved/EDP(1) | data page(1) | PDU format(8) |
PDU specific(8) | source address(8)``. For PDU format < 240 (PDU1) the PDU specific byte is
the destination address and not part of the PGN; for PDU format >= 240 (PDU2) it is the
group extension and the message is always broadcast.
"""

from __future__ import annotations

from dataclasses import dataclass

from cantools import j1939

GLOBAL_ADDRESS = 0xFF
NULL_ADDRESS = 0xFE  # "cannot claim" source address (J1939-81)

PGN_TSC1 = 0x0000
PGN_TC1 = 0x0100
PGN_ACKM = 0xE800
PGN_REQUEST = 0xEA00
PGN_ADDRESS_CLAIMED = 0xEE00
PGN_PROPRIETARY_A = 0xEF00


@dataclass(frozen=True)
class J1939Id:
    """Decoded J1939 identifier. ``destination`` is None for PDU2 (broadcast) messages."""

    priority: int
    pgn: int
    source: int
    destination: int | None

    @property
    def is_pdu1(self) -> bool:
        return self.destination is not None


def is_pdu1(pgn: int) -> bool:
    """True if the PGN is destination specific (PDU format < 240)."""
    return bool(j1939.is_pdu_format_1((pgn >> 8) & 0xFF))


def pgn_of(frame_id: int) -> int:
    """PGN of a 29-bit frame ID (destination address removed for PDU1)."""
    if not 0 <= frame_id <= 0x1FFFFFFF:
        raise ValueError(f"frame ID 0x{frame_id:X} is not a 29-bit identifier")
    return int(j1939.pgn_from_frame_id(frame_id))


def pack_id(pgn: int, source: int, destination: int | None = None, priority: int = 6) -> int:
    """29-bit frame ID for ``pgn`` sent by ``source`` (to ``destination`` if PDU1)."""
    if not 0 <= priority <= 7:
        raise ValueError(f"priority {priority} out of 0..7")
    if not 0 <= source <= 0xFF:
        raise ValueError(f"source address {source} out of 0..255")
    reserved, data_page, pdu_format, pdu_specific = j1939.pgn_unpack(pgn)
    if is_pdu1(pgn):
        pdu_specific = GLOBAL_ADDRESS if destination is None else destination
        if not 0 <= pdu_specific <= 0xFF:
            raise ValueError(f"destination address {pdu_specific} out of 0..255")
    elif destination not in (None, GLOBAL_ADDRESS):
        raise ValueError(f"PGN 0x{pgn:04X} is PDU2 (broadcast); no destination allowed")
    return int(j1939.frame_id_pack(priority, reserved, data_page, pdu_format, pdu_specific, source))


def unpack_id(frame_id: int) -> J1939Id:
    """Split a 29-bit frame ID into priority, PGN, source and destination (ValueError for an
    identifier outside 0..0x1FFFFFFF: it is not masked into a valid one). Bit operations (the
    receive path runs it for every frame); equal to :func:`cantools.j1939.frame_id_unpack`."""
    if not 0 <= frame_id <= 0x1FFFFFFF:
        raise ValueError(f"frame ID 0x{frame_id:X} is not a 29-bit identifier")
    priority = frame_id >> 26
    pf = (frame_id >> 16) & 0xFF
    ps = (frame_id >> 8) & 0xFF
    pgn_base = (frame_id >> 8) & 0x3FF00  # EDP, DP, PF
    if pf < 240:
        return J1939Id(priority, pgn_base, frame_id & 0xFF, ps)
    return J1939Id(priority, pgn_base | ps, frame_id & 0xFF, None)
