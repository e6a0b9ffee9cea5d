"""A minimal Foxglove WebSocket client for the tests (the `websockets` package, sync API).

Written from the protocol specification (github.com/foxglove/ws-protocol, docs/spec.md), not
from the server under test. foxglove-sdk servers speak it under the subprotocol name
``foxglove.sdk.v1`` (the same protocol as ``foxglove.websocket.v1``, renamed; they refuse the
old name with HTTP 400); the client offers both and the server picks. Text frames are JSON
(``serverInfo``, ``advertise``, ``status``; ``subscribe``, client ``advertise``), binary
frames start with an opcode byte: server ``0x01`` message data = uint32 subscription id, uint64
log time [ns], payload (little endian); client ``0x01`` message data = uint32 client channel id,
payload.
"""

from __future__ import annotations

import json
import struct
import threading
import time
from collections.abc import Callable
from typing import Any

from websockets.sync.client import connect

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")


class FoxgloveClient:
    def __init__(self, url: str, timeout: float = 10.0) -> None:
        self.ws = connect(url, subprotocols=list(SUBPROTOCOLS), open_timeout=timeout, legacy=True)  # type: ignore[list-item]
        self.subprotocol = self.ws.subprotocol
        self.server_info: dict[str, Any] | None = None
        self.channels: dict[int, dict[str, Any]] = {}  # id -> advertised channel
        self.statuses: list[dict[str, Any]] = []
        self.messages: dict[int, list[tuple[float, int, bytes]]] = {}  # sub id -> (t, log ns, data)
        self._cond = threading.Condition()
        self._closed = False
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        try:
            for frame in self.ws:
                now = time.monotonic()
                with self._cond:
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        op = msg.get("op")
                        if op == "serverInfo":
                            self.server_info = msg
                        elif op == "advertise":
                            for ch in msg["channels"]:
                                self.channels[int(ch["id"])] = ch
                        elif op == "unadvertise":
                            for cid in msg["channelIds"]:
                                self.channels.pop(int(cid), None)
                        elif op == "status":
                            self.statuses.append(msg)
                    elif frame[:1] == b"\x01":
                        sub, log_ns = struct.unpack_from("<IQ", frame, 1)
                        self.messages.setdefault(sub, []).append((now, log_ns, bytes(frame[13:])))
                    self._cond.notify_all()
        except Exception:  # noqa: BLE001 - the connection closed
            pass
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def wait(self, cond: Callable[[], bool], timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        with self._cond:
            while not cond():
                left = end - time.monotonic()
                if left <= 0 or self._closed:
                    raise AssertionError(f"timed out waiting for {what}")
                self._cond.wait(left)

    def channel(self, topic: str) -> dict[str, Any]:
        with self._cond:
            return next(c for c in self.channels.values() if c["topic"] == topic)

    def subscribe(self, sub_id: int, channel_id: int) -> None:
        self.ws.send(
            json.dumps(
                {"op": "subscribe", "subscriptions": [{"id": sub_id, "channelId": channel_id}]}
            )
        )

    def advertise(self, cid: int, topic: str, schema_name: str, encoding: str = "cdr") -> None:
        ch = {"id": cid, "topic": topic, "encoding": encoding, "schemaName": schema_name}
        self.ws.send(json.dumps({"op": "advertise", "channels": [ch]}))

    def publish(self, cid: int, payload: bytes) -> None:
        self.ws.send(b"\x01" + struct.pack("<I", cid) + payload)

    def close(self) -> None:
        self.ws.close()
        self._reader.join(timeout=5)
