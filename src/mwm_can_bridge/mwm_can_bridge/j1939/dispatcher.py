"""Receive dispatcher: classify every frame, count it, hand good ones to their handler."""

from __future__ import annotations

import collections
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from .codec import MAX_EXTENDED_ID, MAX_STANDARD_ID, CodecError, DecodedMessage, J1939Codec
from .ids import GLOBAL_ADDRESS

Handler = Callable[[DecodedMessage, float], None]


class FrameLike(Protocol):
    """What the dispatcher needs of a received frame (python-can's Message has it)."""

    arbitration_id: int
    is_extended_id: bool
    is_error_frame: bool
    is_remote_frame: bool
    data: bytearray


ERROR_COUNTERS = (
    "bad_id",  # identifier outside the 29-bit (11-bit) range: ignored, never masked
    "not_j1939",  # 11-bit identifier
    "error_frame",
    "remote_frame",
    "unknown_pgn",
    "bad_dlc",
    "decode_error",
    "wrong_source",  # command message from an address other than the expected ECU
    "not_for_us",  # destination-specific message to an address we do not hold
    "handler_error",
)


def valid_id(frame: FrameLike) -> bool:
    """The identifier lies within 0..0x1FFFFFFF (29 bit) or 0..0x7FF (11 bit)."""
    top = MAX_EXTENDED_ID if frame.is_extended_id else MAX_STANDARD_ID
    return 0 <= frame.arbitration_id <= top


@dataclass
class _Route:
    handler: Handler
    sources: Callable[[int], bool] | None  # None = any source
    destinations: Callable[[int | None], bool] | None  # None = any destination


@dataclass
class RxDispatcher:
    codec: J1939Codec
    rx: collections.Counter[str] = field(default_factory=collections.Counter)
    unhandled: collections.Counter[str] = field(default_factory=collections.Counter)
    errors: collections.Counter[str] = field(default_factory=collections.Counter)
    total: int = 0
    last_error: str = ""
    _routes: dict[str, _Route] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ERROR_COUNTERS:
            self.errors[name] = 0

    def register(
        self,
        name: str,
        handler: Handler,
        sources: Callable[[int], bool] | None = None,
        destinations: Callable[[int | None], bool] | None = None,
    ) -> None:
        if name not in self.codec.messages:
            raise KeyError(f"{name} is not in the DBC")
        self._routes[name] = _Route(handler, sources, destinations)

    def dispatch(self, frame: FrameLike, now: float) -> str:
        """Process one frame; returns the message name or the error counter it went to."""
        self.total += 1
        if frame.is_error_frame:
            return self._err("error_frame", "error frame")
        if not valid_id(frame):
            return self._err("bad_id", f"identifier 0x{frame.arbitration_id:X} out of range")
        if frame.is_remote_frame:
            return self._err("remote_frame", "remote frame")
        # identifier first (cheap), decoding only for frames a handler will act on
        try:
            spec, source, destination = self.codec.identify(
                frame.arbitration_id, len(frame.data), frame.is_extended_id
            )
        except CodecError as exc:
            return self._err(exc.reason, f"0x{frame.arbitration_id:X}: {exc}")
        route = self._routes.get(spec.name)
        if route is None:  # a DBC message the bridge does not act on (another engine's EEC1)
            self.rx[spec.name] += 1
            self.unhandled[spec.name] += 1
            return spec.name
        if route.destinations is not None and not route.destinations(destination):
            return self._err("not_for_us", f"{spec.name} to 0x{destination or GLOBAL_ADDRESS:02X}")
        if route.sources is not None and not route.sources(source):
            return self._err("wrong_source", f"{spec.name} from 0x{source:02X}")
        try:
            msg = self.codec.decode(frame.arbitration_id, bytes(frame.data), frame.is_extended_id)
        except CodecError as exc:
            return self._err(exc.reason, f"0x{frame.arbitration_id:X}: {exc}")
        self.rx[msg.name] += 1
        try:
            route.handler(msg, now)
        except Exception as exc:  # a handler bug must not kill the receive loop
            return self._err("handler_error", f"{msg.name}: {exc!r}")
        return msg.name

    def _err(self, counter: str, text: str) -> str:
        self.errors[counter] += 1
        self.last_error = f"{counter}: {text}"
        return counter
