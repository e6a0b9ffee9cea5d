"""The Foxglove WebSocket server of the graph; plain Python (foxglove-sdk), no ROS import.

`LiveServer` owns one ``foxglove.start_server`` (subprotocol ``foxglove.websocket.v1``) in its
own ``foxglove.Context``:

- `add_topic(topic, ros_type, schema_text)` advertises a channel: message encoding ``cdr``,
  schema ``pkg/msg/Type`` in ``ros2msg`` (:mod:`mwm_foxglove.msgdef`), as rosbag2 records
  them; `log(topic, data, log_time_ns)` hands the serialized CDR bytes of one ROS message
  through unchanged (no conversion in Python); `remove_topic` unadvertises it.
- `wanted()` is the set of topics at least one client subscribes to: the node subscribes on
  ROS only to those (the callbacks of the server come from its own threads; the node's timer
  reads the set).
- Client publishing (capability ``clientPublish``, encoding ``cdr``) is allowed on the
  `client_topics` only (absolute names with their types). A client channel on any other topic,
  with another encoding or another schema is refused: logged, counted (`counters`), reported to
  the clients as a status message, and its messages are dropped and counted. A message on an
  accepted channel is decoded by ``decode(topic, data)`` (the node: rclpy's CDR
  deserialization); bytes that do not decode are counted as malformed and dropped, never
  raised. A decoded message goes to ``publish(topic, message)``, i.e. onto the ROS topic,
  where the controller and the plant validate it as every other input of that topic (ranges,
  NaN: rejected and counted there); this server adds no validation of its own.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import foxglove
from foxglove import Channel, Schema
from foxglove.websocket import (
    Capability,
    ChannelView,
    Client,
    ClientChannel,
    ServerListener,
    StatusLevel,
)

from mwm_common.ros_messages import split_type

from .msgdef import schema_name

ENCODING = "cdr"
SCHEMA_ENCODING = "ros2msg"

Decode = Callable[[str, bytes], Any]
Publish = Callable[[str, Any], None]


def same_type(a: str, b: str) -> bool:
    """``pkg/msg/Type`` and ``pkg/Type`` name the same type."""
    try:
        return split_type(a) == split_type(b)
    except ValueError:
        return False


@dataclass
class Counters:
    """What the clients did; the node's diagnostics report them."""

    clients_connected: int = 0  # connections with at least one subscription or channel, now
    subscriptions: int = 0  # (client, channel) subscriptions now
    client_channels_accepted: int = 0
    client_channels_refused: int = 0
    client_messages_forwarded: int = 0
    client_messages_malformed: int = 0
    client_messages_refused: int = 0  # on a refused (or unknown) client channel
    forwarded_by_topic: dict[str, int] = field(default_factory=dict)
    last_refusal: str = ""
    last_malformed: str = ""


class LiveServer(ServerListener):
    """The Foxglove WebSocket server: channels of ROS topics, client publishing on a few."""

    def __init__(
        self,
        client_topics: dict[str, str],
        decode: Decode,
        publish: Publish,
        *,
        name: str = "mwm-hil",
        log: Callable[[bool, str], None] = lambda _warn, _line: None,
    ) -> None:
        self.client_topics = dict(client_topics)
        self.decode = decode
        self.publish = publish
        self.name = name
        self._log = log
        self.counters = Counters()
        self._lock = threading.Lock()
        self._channels: dict[str, Channel] = {}
        self._types: dict[str, str] = {}
        self._subs: dict[int, set[int]] = {}  # channel id -> client ids
        self._topic_of: dict[int, str] = {}  # channel id -> topic
        self._accepted: dict[tuple[int, int], str] = {}  # (client, client channel) -> topic
        self._refused: set[tuple[int, int]] = set()
        self._clients: set[int] = set()
        self.context = foxglove.Context()
        self.server: Any = None

    # -- server ----------------------------------------------------------------------------
    def start(self, host: str, port: int, backlog: int = 1024) -> int:
        """Bind and serve; the port it listens on (``port`` 0: a free one). An address that
        cannot be bound raises OSError naming it."""
        try:
            self.server = foxglove.start_server(
                name=self.name,
                host=host,
                port=port,
                capabilities=[Capability.ClientPublish],
                supported_encodings=[ENCODING],
                server_listener=self,
                context=self.context,
                message_backlog_size=backlog,
            )
        except Exception as exc:  # foxglove raises its own error type for a bind failure
            text = " ".join(str(exc).split())
            raise OSError(f"cannot serve Foxglove on {host}:{port}: {text}") from None
        return int(self.server.port)

    def stop(self) -> None:
        if self.server is not None:
            self.server.stop()
            self.server = None

    # -- channels --------------------------------------------------------------------------
    def add_topic(self, topic: str, ros_type: str, schema_text: str) -> None:
        """Advertise ``topic`` (an absolute ROS name) with the ros2msg schema of its type."""
        schema = Schema(
            name=schema_name(ros_type), encoding=SCHEMA_ENCODING, data=schema_text.encode()
        )
        ch = Channel(topic, schema=schema, message_encoding=ENCODING, context=self.context)
        with self._lock:
            self._channels[topic] = ch
            self._types[topic] = ros_type
            self._topic_of[ch.id()] = topic

    def remove_topic(self, topic: str) -> None:
        with self._lock:
            ch = self._channels.pop(topic, None)
            self._types.pop(topic, None)
        if ch is not None:
            ch.close()

    def topics(self) -> dict[str, str]:
        """The advertised topics with their types."""
        with self._lock:
            return dict(self._types)

    def log(self, topic: str, data: bytes, log_time_ns: int | None = None) -> None:
        """One serialized message of ``topic`` to every client subscribed to it."""
        ch = self._channels.get(topic)
        if ch is not None:
            ch.log(data, log_time=log_time_ns)

    def wanted(self) -> set[str]:
        """The topics at least one client subscribes to now."""
        with self._lock:
            return {
                self._topic_of[c] for c, ids in self._subs.items() if ids and c in self._topic_of
            }

    # -- ServerListener (called from the server's threads) ---------------------------------
    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._subs.setdefault(channel.id, set()).add(client.id)
            self._clients.add(client.id)
            self._recount()

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._subs.get(channel.id, set()).discard(client.id)
            self._recount()

    def on_client_advertise(self, client: Client, channel: ClientChannel) -> None:
        topic = channel.topic
        expected = self.client_topics.get(topic)
        problem = ""
        if expected is None:
            allowed = ", ".join(sorted(self.client_topics))
            problem = f"publishing on {topic!r} is not allowed (allowed: {allowed})"
        elif channel.encoding != ENCODING:
            problem = f"{topic}: encoding {channel.encoding!r} refused (allowed: {ENCODING})"
        elif channel.schema_name and not same_type(channel.schema_name, expected):
            problem = f"{topic}: schema {channel.schema_name!r} refused (allowed: {expected})"
        key = (client.id, channel.id)
        with self._lock:
            self._clients.add(client.id)
            if problem:
                self._refused.add(key)
                self.counters.client_channels_refused += 1
                self.counters.last_refusal = problem
            else:
                self._accepted[key] = topic
                self.counters.client_channels_accepted += 1
            self._recount()
        if problem:
            self._log(True, f"client {client.id}: {problem}")
            self._status(problem, StatusLevel.Error)
        else:
            self._log(False, f"client {client.id} publishes on {topic}")

    def on_client_unadvertise(self, client: Client, client_channel_id: int) -> None:
        with self._lock:
            self._accepted.pop((client.id, client_channel_id), None)
            self._refused.discard((client.id, client_channel_id))
            self._recount()

    def on_message_data(self, client: Client, client_channel_id: int, data: bytes) -> None:
        with self._lock:
            topic = self._accepted.get((client.id, client_channel_id))
            if topic is None:
                self.counters.client_messages_refused += 1
                return
        try:
            message = self.decode(topic, bytes(data))
        except Exception as exc:  # noqa: BLE001 - bad bytes from a client never end the node
            text = " ".join(str(exc).split()) or type(exc).__name__
            with self._lock:
                self.counters.client_messages_malformed += 1
                self.counters.last_malformed = f"{topic}: {text}"[:200]
            return
        self.publish(topic, message)
        with self._lock:
            self.counters.client_messages_forwarded += 1
            by = self.counters.forwarded_by_topic
            by[topic] = by.get(topic, 0) + 1

    # -- helpers ---------------------------------------------------------------------------
    def _recount(self) -> None:  # under the lock
        self.counters.subscriptions = sum(len(ids) for ids in self._subs.values())
        live = {c for ids in self._subs.values() for c in ids}
        live |= {k[0] for k in self._accepted} | {k[0] for k in self._refused}
        self.counters.clients_connected = len(live)

    def _status(self, text: str, level: Any) -> None:
        if self.server is not None:
            try:
                self.server.publish_status(text, level)
            except Exception:  # noqa: BLE001 - the server went down meanwhile
                pass
