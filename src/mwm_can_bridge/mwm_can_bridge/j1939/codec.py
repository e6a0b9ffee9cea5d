"""DBC-driven J1939 codec: physical values <-> frame bytes, with J1939-71 range semantics.

All bit packing is done by cantools from the DBC file. This module adds what cantools does not
know about J1939 (SAE J1939-71, "parameter ranges"):

* Byte-multiple signals (8/16/24/32 bit): the most significant byte 0x00..0xFA is data,
  0xFB is a parameter-specific indicator, 0xFC..0xFD are reserved, 0xFE.. is the *error*
  indicator and 0xFF.. is *not available*.
* Signals shorter than 8 bit (2-bit states, 4-bit modes): all ones = not available,
  all ones minus one = error (``10`` for a 2-bit state).
* Signals carrying the DBC attribute ``MwmNaRule = None`` (addresses, PGNs, NAME fields,
  counters, enumerations using all codes) are plain data: every raw value is valid.

Transmitting: ``None`` or :data:`NA` encodes *not available* (all ones), :data:`ERROR` encodes
the error indicator (0xFE then 0xFF bytes, or ``1..10`` for short signals), NaN/inf encode
the error indicator, and a finite value outside the DBC ``[minimum|maximum]`` is clamped to
the range (the signal name is reported in ``clamped``). Signals not given are *not available*.
Receiving: every signal gets a :class:`Status`; its value is the physical value for VALID
and OUT_OF_RANGE (outside the DBC minimum/maximum), else None.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import cantools
from cantools.database.can import Message as CantoolsMessage
from cantools.database.can import Signal as CantoolsSignal

from .ids import J1939Id, pack_id, unpack_id


class Special(enum.Enum):
    """Special values a signal can be set to instead of a number."""

    NOT_AVAILABLE = "not_available"
    ERROR = "error"


NA = Special.NOT_AVAILABLE
ERROR = Special.ERROR

Value = float | int | Special | None


class Status(enum.Enum):
    """Classification of a received raw signal value (J1939-71 parameter ranges)."""

    VALID = "valid"
    OUT_OF_RANGE = "out_of_range"  # a data value outside the DBC minimum/maximum
    INDICATOR = "indicator"  # 0xFB.. parameter specific / 0xFC..0xFD reserved
    ERROR = "error"  # 0xFE..
    NOT_AVAILABLE = "not_available"  # 0xFF..


class CodecError(Exception):
    """Base class of receive errors; ``reason`` is the counter name."""

    reason = "decode_error"


class UnknownPgn(CodecError):
    reason = "unknown_pgn"


class BadDlc(CodecError):
    reason = "bad_dlc"


class NotJ1939(CodecError):
    reason = "not_j1939"


class DecodeFailed(CodecError):
    reason = "decode_error"


class BadId(CodecError):
    """An identifier outside its 29-bit (11-bit) range, as a raw or remote frame can carry:
    never masked into a valid identifier."""

    reason = "bad_id"


MAX_EXTENDED_ID = 0x1FFFFFFF
MAX_STANDARD_ID = 0x7FF


@dataclass(frozen=True)
class SignalSpec:
    """One signal of the DBC with its J1939 range rule."""

    name: str
    start: int
    length: int
    scale: float
    offset: float
    minimum: float
    maximum: float
    unit: str
    spn: int | None
    j1939_rule: bool
    signal: CantoolsSignal = field(repr=False, compare=False)

    @property
    def raw_all_ones(self) -> int:
        return (1 << self.length) - 1

    @property
    def raw_error(self) -> int:
        if self.length >= 8:
            return (0xFE << (self.length - 8)) | ((1 << (self.length - 8)) - 1)
        return (1 << self.length) - 2

    def classify(self, raw: int) -> Status:
        """Status of a raw value, without the minimum/maximum check."""
        if not self.j1939_rule:
            return Status.VALID
        if self.length >= 8:
            top = raw >> (self.length - 8)
            if top <= 0xFA:
                return Status.VALID
            if top == 0xFF:
                return Status.NOT_AVAILABLE
            if top == 0xFE:
                return Status.ERROR
            return Status.INDICATOR
        if raw == self.raw_all_ones:
            return Status.NOT_AVAILABLE
        if raw == self.raw_error:
            return Status.ERROR
        return Status.VALID

    def to_physical(self, raw: int) -> float:
        return raw * self.scale + self.offset

    def to_raw(self, value: Value) -> tuple[int, bool]:
        """Raw value for ``value`` and whether it had to be clamped into the DBC range."""
        if value is None or value is NA:
            return self.raw_all_ones, False
        if value is ERROR:
            if not self.j1939_rule:
                raise ValueError(f"signal {self.name} has no error encoding")
            return self.raw_error, False
        assert not isinstance(value, Special)
        if not math.isfinite(value):
            if not self.j1939_rule:
                raise ValueError(f"signal {self.name}: non-finite value {value}")
            return self.raw_error, False
        clamped = False
        if value < self.minimum:
            value, clamped = self.minimum, True
        elif value > self.maximum:
            value, clamped = self.maximum, True
        raw = round((value - self.offset) / self.scale)
        # rounding at the range edge must not leave the range (e.g. 250.996 km/h)
        lo = math.ceil((self.minimum - self.offset) / self.scale - 1e-9)
        hi = math.floor((self.maximum - self.offset) / self.scale + 1e-9)
        if self.j1939_rule and self.length >= 8:
            hi = min(hi, (0xFB << (self.length - 8)) - 1)
        return min(max(raw, lo, 0), hi, self.raw_all_ones), clamped


@dataclass(frozen=True)
class MessageSpec:
    """One message of the DBC: PGN, default priority/addresses, DLC and signals."""

    name: str
    pgn: int
    priority: int
    length: int
    cycle_time_ms: int | None
    default_source: int
    default_destination: int | None
    signals: dict[str, SignalSpec]
    message: CantoolsMessage = field(repr=False, compare=False)

    def frame_id(
        self, source: int | None = None, destination: int | None = None, priority: int | None = None
    ) -> int:
        dest = destination if destination is not None else self.default_destination
        return pack_id(
            self.pgn,
            self.default_source if source is None else source,
            dest,
            self.priority if priority is None else priority,
        )


@dataclass
class DecodedMessage:
    """A received message: identifier fields, physical values and per-signal status."""

    name: str
    pgn: int
    priority: int
    source: int
    destination: int | None
    values: dict[str, float | None]
    status: dict[str, Status]
    raw: dict[str, int]
    spec: MessageSpec | None = field(default=None, repr=False, compare=False)

    def maximum(self, signal: str) -> float:
        """The DBC maximum of ``signal`` (what an out-of-range value saturates to)."""
        if self.spec is None:
            raise ValueError(f"{self.name}: no message spec to saturate {signal}")
        return self.spec.signals[signal].maximum

    def valid(self, signal: str) -> bool:
        return self.status[signal] is Status.VALID

    def value(self, signal: str) -> float | None:
        """Physical value if VALID, else None."""
        return self.values[signal] if self.status[signal] is Status.VALID else None


def _na_rule(signal: CantoolsSignal) -> bool:
    attrs: Mapping[str, Any] = signal.dbc.attributes if signal.dbc is not None else {}
    attr = attrs.get("MwmNaRule")
    if attr is None:
        return True
    return int(attr.value) == 0


class J1939Codec:
    """Encoder/decoder over a J1939 DBC; messages are looked up by name or by PGN."""

    def __init__(self, dbc_path: str) -> None:
        self.dbc_path = dbc_path
        db = cantools.database.load_file(dbc_path, strict=True)
        if not isinstance(db, cantools.database.can.Database):
            raise ValueError(f"{dbc_path} is not a CAN database")
        self.db = db
        self.messages: dict[str, MessageSpec] = {}
        self._by_pgn: dict[int, MessageSpec] = {}
        for msg in self.db.messages:
            if not msg.is_extended_frame:
                raise ValueError(f"{dbc_path}: {msg.name} is not a 29-bit J1939 message")
            ident = unpack_id(msg.frame_id)
            signals: dict[str, SignalSpec] = {}
            for sig in msg.signals:
                if sig.byte_order != "little_endian" or sig.is_signed or sig.is_float:
                    raise ValueError(
                        f"{msg.name}.{sig.name}: J1939 signals are unsigned "
                        "little-endian integers with scale/offset"
                    )
                rule = _na_rule(sig)
                if rule and sig.length > 8 and sig.length % 8 != 0:
                    raise ValueError(
                        f"{msg.name}.{sig.name}: no J1939 range rule for {sig.length} bit"
                    )
                scale, offset = float(sig.scale), float(sig.offset)
                lo = float(sig.minimum) if sig.minimum is not None else offset
                hi = (
                    float(sig.maximum)
                    if sig.maximum is not None
                    else offset + scale * ((1 << sig.length) - 1)
                )
                signals[sig.name] = SignalSpec(
                    name=sig.name,
                    start=sig.start,
                    length=sig.length,
                    scale=scale,
                    offset=offset,
                    minimum=lo,
                    maximum=hi,
                    unit=sig.unit or "",
                    spn=sig.spn,
                    j1939_rule=rule,
                    signal=sig,
                )
            spec = MessageSpec(
                name=msg.name,
                pgn=ident.pgn,
                priority=ident.priority,
                length=msg.length,
                cycle_time_ms=msg.cycle_time,
                default_source=ident.source,
                default_destination=ident.destination,
                signals=signals,
                message=msg,
            )
            if ident.pgn in self._by_pgn:
                raise ValueError(f"{dbc_path}: PGN 0x{ident.pgn:04X} defined twice")
            self.messages[msg.name] = spec
            self._by_pgn[ident.pgn] = spec

    def message(self, name: str) -> MessageSpec:
        return self.messages[name]

    def by_pgn(self, pgn: int) -> MessageSpec | None:
        return self._by_pgn.get(pgn)

    def encode_data(
        self, name: str, values: Mapping[str, Value], clamped: list[str] | None = None
    ) -> bytes:
        """Data bytes of message ``name``; missing signals are sent as not available."""
        spec = self.messages[name]
        unknown = set(values) - set(spec.signals)
        if unknown:
            raise KeyError(f"{name}: unknown signals {sorted(unknown)}")
        raw: dict[str, int] = {}
        for sname, sig in spec.signals.items():
            r, was_clamped = sig.to_raw(values.get(sname))
            raw[sname] = r
            if was_clamped and clamped is not None:
                clamped.append(sname)
        # strict=False: the DBC range check was done above; NA/error raws lie outside it
        data = spec.message.encode(raw, scaling=False, padding=True, strict=False)
        return bytes(data)

    def encode(
        self,
        name: str,
        values: Mapping[str, Value],
        source: int | None = None,
        destination: int | None = None,
        priority: int | None = None,
        clamped: list[str] | None = None,
    ) -> tuple[int, bytes]:
        """(29-bit frame ID, data) of message ``name`` from ``source`` (to ``destination``)."""
        spec = self.messages[name]
        return (
            spec.frame_id(source, destination, priority),
            self.encode_data(name, values, clamped),
        )

    def identify(
        self, frame_id: int, data_length: int, is_extended: bool = True
    ) -> tuple[MessageSpec, int, int | None]:
        """(message, source, destination or None) of a received frame from its identifier and
        length alone, by bit operations (cheap: a flood of traffic the bridge does not act on
        is sorted out without decoding); raises a :class:`CodecError` subclass."""
        if not 0 <= frame_id <= (MAX_EXTENDED_ID if is_extended else MAX_STANDARD_ID):
            raise BadId(
                f"identifier 0x{frame_id:X} out of the {29 if is_extended else 11}-bit range"
            )
        if not is_extended:
            raise NotJ1939("11-bit identifier")
        ident = unpack_id(frame_id)
        spec = self._by_pgn.get(ident.pgn)
        if spec is None:
            raise UnknownPgn(f"PGN 0x{ident.pgn:04X}")
        if data_length < spec.length:
            raise BadDlc(f"{spec.name}: DLC {data_length} < {spec.length}")
        return spec, ident.source, ident.destination

    def decode(self, frame_id: int, data: bytes, is_extended: bool = True) -> DecodedMessage:
        """Decode a received frame; raises a :class:`CodecError` subclass if it cannot."""
        spec, _, _ = self.identify(frame_id, len(data), is_extended)
        ident: J1939Id = unpack_id(frame_id)
        try:
            decoded = spec.message.decode(
                bytes(data[: spec.length]), decode_choices=False, scaling=False
            )
            if not isinstance(decoded, Mapping):
                raise TypeError("unexpected decode result")
            raw: Mapping[str, Any] = decoded
        except Exception as exc:  # cantools raises several types; all mean "cannot decode"
            raise DecodeFailed(f"{spec.name}: {exc}") from exc
        values: dict[str, float | None] = {}
        status: dict[str, Status] = {}
        raw_int: dict[str, int] = {}
        for sname, sig in spec.signals.items():
            r = int(raw[sname])
            raw_int[sname] = r
            st = sig.classify(r)
            if st is Status.VALID:
                phys = sig.to_physical(r)
                if phys < sig.minimum - 1e-9 or phys > sig.maximum + 1e-9:
                    st = Status.OUT_OF_RANGE
                values[sname] = phys
            else:
                values[sname] = None
            status[sname] = st
        return DecodedMessage(
            spec.name,
            ident.pgn,
            ident.priority,
            ident.source,
            ident.destination,
            values,
            status,
            raw_int,
            spec,
        )
