"""CAN frame length in bits and bus load.

A classic CAN 2.0B data frame with a 29-bit identifier and ``n`` data bytes is

    SOF 1 + ID-A 11 + SRR 1 + IDE 1 + ID-B 18 + RTR 1 + r1 r0 2 + DLC 4 + data 8n + CRC 15
    = 54 + 8n bits that are subject to bit stuffing, followed by
    CRC delimiter 1 + ACK slot 1 + ACK delimiter 1 + EOF 7 + intermission 3 = 13 bits.

Bit stuffing inserts one complementary bit after every 5 equal consecutive bits of the
stuffed region. :func:`frame_bits` computes the exact count for given ID and data (CRC-15
included); :func:`worst_case_frame_bits` uses the usual bound of one stuff bit per 4 bits
after the first, ``floor((54 + 8n - 1) / 4)``, giving 160 bits for 8 bytes (131 unstuffed).

Bus load = sum over messages of bits per frame / period, divided by the bit rate.
"""

from __future__ import annotations

import collections
from collections.abc import Iterable

EXT_STUFFED_OVERHEAD = 54  # SOF .. CRC without data, 29-bit identifier
STD_STUFFED_OVERHEAD = 34  # SOF .. CRC without data, 11-bit identifier
TAIL_BITS = 13  # CRC delim, ACK slot, ACK delim, EOF, intermission
CRC15_POLY = 0x4599


def _frame_bits_unstuffed(arbitration_id: int, data: bytes, extended: bool) -> list[int]:
    bits: list[int] = [0]  # SOF

    def put(value: int, n: int) -> None:
        for i in range(n - 1, -1, -1):
            bits.append((value >> i) & 1)

    dlc = len(data)
    if extended:
        put(arbitration_id >> 18, 11)
        put(1, 1)  # SRR
        put(1, 1)  # IDE
        put(arbitration_id & 0x3FFFF, 18)
        put(0, 1)  # RTR
        put(0, 2)  # r1, r0
    else:
        put(arbitration_id, 11)
        put(0, 1)  # RTR
        put(0, 1)  # IDE
        put(0, 1)  # r0
    put(dlc, 4)
    for b in data:
        put(b, 8)
    crc = 0
    for b in bits:
        nxt = b ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= CRC15_POLY
    put(crc, 15)
    return bits


def frame_bits(arbitration_id: int, data: bytes, extended: bool = True) -> int:
    """Exact number of bits on the wire of one data frame, stuff bits and intermission
    included."""
    bits = _frame_bits_unstuffed(arbitration_id, data, extended)
    stuff = 0
    run = 1
    last = bits[0]
    for b in bits[1:]:
        if b == last:
            run += 1
            if run == 5:
                stuff += 1
                last = 1 - b  # the stuff bit starts a new run
                run = 1
        else:
            last = b
            run = 1
    return len(bits) + stuff + TAIL_BITS


def worst_case_frame_bits(dlc: int, extended: bool = True) -> int:
    """Upper bound of the frame length with worst-case stuffing."""
    stuffed = (EXT_STUFFED_OVERHEAD if extended else STD_STUFFED_OVERHEAD) + 8 * dlc
    return stuffed + (stuffed - 1) // 4 + TAIL_BITS


def nominal_frame_bits(dlc: int, extended: bool = True) -> int:
    """Frame length without stuff bits."""
    return (EXT_STUFFED_OVERHEAD if extended else STD_STUFFED_OVERHEAD) + 8 * dlc + TAIL_BITS


def bus_load(frames: Iterable[tuple[int, float]], bitrate: int) -> float:
    """Load in [1] of (bits per frame, period in s) pairs at ``bitrate`` bit/s."""
    return sum(bits / period for bits, period in frames) / float(bitrate)


class BusLoadMeter:
    """Sliding-window bus load from observed frames (bits estimated per frame)."""

    def __init__(self, bitrate: int, window: float = 1.0) -> None:
        self.bitrate = bitrate
        self.window = window
        self._events: collections.deque[tuple[float, int]] = collections.deque()
        self._bits = 0

    def add(self, now: float, dlc: int, extended: bool = True) -> None:
        bits = nominal_frame_bits(dlc, extended) + (EXT_STUFFED_OVERHEAD + 8 * dlc) // 10
        self._events.append((now, bits))
        self._bits += bits
        self._trim(now)

    def _trim(self, now: float) -> None:
        while self._events and self._events[0][0] < now - self.window:
            self._bits -= self._events.popleft()[1]

    def load(self, now: float) -> float:
        """Estimated load over the last window (nominal bits + 10 % stuffing) in [1]."""
        self._trim(now)
        return self._bits / self.window / float(self.bitrate) if self.bitrate > 0 else 0.0
