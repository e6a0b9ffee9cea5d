"""LiveServer in process: a real foxglove-sdk server and a protocol client (no ROS)."""

from __future__ import annotations

import struct
import time
from collections.abc import Iterator
from typing import Any

import pytest
from helpers.foxglove_ws import FoxgloveClient

from mwm_foxglove.server import LiveServer

STATE_TYPE = "mwm_interfaces/msg/MachineState"
OP_TYPE = "mwm_interfaces/msg/OperatorInput"
SCHEMA_TEXT = "float64 velocity\n"


class Sink:
    def __init__(self) -> None:
        self.published: list[tuple[str, Any]] = []

    def decode(self, topic: str, data: bytes) -> Any:
        # the CDR of one float64 after the 4-byte encapsulation header: exactly 12 bytes
        if len(data) != 12 or data[:4] != b"\x00\x01\x00\x00":
            raise ValueError(f"{len(data)} bytes are no {topic} message")
        return struct.unpack_from("<d", data, 4)[0]

    def publish(self, topic: str, value: Any) -> None:
        self.published.append((topic, value))


@pytest.fixture
def served() -> Iterator[tuple[LiveServer, Sink, FoxgloveClient]]:
    sink = Sink()
    srv = LiveServer({"/operator_input": OP_TYPE}, sink.decode, sink.publish)
    port = srv.start("127.0.0.1", 0)
    assert port > 0
    srv.add_topic("/machine_state", STATE_TYPE, SCHEMA_TEXT)
    client = FoxgloveClient(f"ws://127.0.0.1:{port}")
    try:
        yield srv, sink, client
    finally:
        client.close()
        srv.stop()


def wait_until(cond: Any, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "condition not met in time"
        time.sleep(0.01)


def test_channels_carry_cdr_and_ros2msg_schema(served: Any) -> None:
    srv, _sink, c = served
    c.wait(lambda: c.server_info is not None and c.channels, 5, "advertise")
    assert c.subprotocol == "foxglove.sdk.v1"
    assert c.server_info["capabilities"] == ["clientPublish"]
    assert c.server_info["supportedEncodings"] == ["cdr"]
    ch = c.channel("/machine_state")
    assert (ch["encoding"], ch["schemaName"], ch["schemaEncoding"], ch["schema"]) == (
        "cdr",
        "mwm_interfaces/msg/MachineState",
        "ros2msg",
        SCHEMA_TEXT,
    )
    assert srv.topics() == {"/machine_state": STATE_TYPE}


def test_a_subscribed_client_gets_the_bytes_unchanged(served: Any) -> None:
    srv, _sink, c = served
    c.wait(lambda: c.channels, 5, "advertise")
    assert srv.wanted() == set()
    c.subscribe(7, c.channel("/machine_state")["id"])
    wait_until(lambda: srv.wanted() == {"/machine_state"})
    assert srv.counters.subscriptions == 1 and srv.counters.clients_connected == 1
    payload = b"\x00\x01\x00\x00" + struct.pack("<d", 2.5)
    srv.log("/machine_state", payload, 1_234_567_890_123)
    c.wait(lambda: c.messages.get(7), 5, "message data")
    _t, log_ns, data = c.messages[7][0]
    assert (log_ns, data) == (1_234_567_890_123, payload)


def test_client_publishing_allowed_topic_refused_others(served: Any) -> None:
    srv, sink, c = served
    c.wait(lambda: c.channels, 5, "advertise")
    good = b"\x00\x01\x00\x00" + struct.pack("<d", 0.8)
    c.advertise(1, "/operator_input", OP_TYPE)
    c.advertise(2, "/actuator_command", "mwm_interfaces/msg/ActuatorCommand")
    c.advertise(3, "/operator_input", OP_TYPE, encoding="json")
    c.advertise(4, "/operator_input", "mwm_interfaces/msg/WorkEnvironment")
    for cid in (1, 2, 3, 4):
        c.publish(cid, good)
    c.publish(1, good[:7])  # truncated: malformed
    c.publish(1, good)
    wait_until(lambda: len(sink.published) == 2 and srv.counters.client_messages_malformed == 1)
    wait_until(lambda: srv.counters.client_messages_refused == 3)
    assert sink.published == [("/operator_input", 0.8), ("/operator_input", 0.8)]
    k = srv.counters
    assert (k.client_channels_accepted, k.client_channels_refused) == (1, 3)
    assert k.client_messages_forwarded == 2 and k.forwarded_by_topic == {"/operator_input": 2}
    assert k.last_malformed == "/operator_input: 7 bytes are no /operator_input message"
    c.wait(lambda: len(c.statuses) == 3, 5, "three error statuses")
    assert [s["level"] for s in c.statuses] == [2, 2, 2]  # error
    assert c.statuses[0]["message"] == (
        "publishing on '/actuator_command' is not allowed (allowed: /operator_input)"
    )
    assert c.statuses[1]["message"] == "/operator_input: encoding 'json' refused (allowed: cdr)"
    assert "schema 'mwm_interfaces/msg/WorkEnvironment' refused" in c.statuses[2]["message"]
    # the server still serves after all that
    c.subscribe(1, c.channel("/machine_state")["id"])
    wait_until(lambda: srv.wanted() == {"/machine_state"})


def test_a_port_in_use_is_one_oserror_naming_it(served: Any) -> None:
    srv, sink, _c = served
    other = LiveServer({}, sink.decode, sink.publish)
    with pytest.raises(OSError, match=rf"cannot serve Foxglove on 127.0.0.1:{srv.server.port}"):
        other.start("127.0.0.1", srv.server.port)


def test_a_client_that_leaves_is_unsubscribed_and_its_channels_dropped(served: Any) -> None:
    srv, sink, c = served
    c.wait(lambda: c.channels, 5, "advertise")
    c.subscribe(1, c.channel("/machine_state")["id"])
    c.advertise(1, "/operator_input", OP_TYPE)
    c.advertise(2, "/other", OP_TYPE)  # refused
    wait_until(lambda: srv.counters.clients_connected == 1 and srv.wanted())
    c.close()
    wait_until(lambda: srv.counters.clients_connected == 0)
    assert srv.wanted() == set() and srv.counters.subscriptions == 0
    # a new client reusing the old channel id publishes nothing through it (the server drops
    # a message on a channel the connection never advertised); then a refused channel of its
    # own, whose message is counted: the first one came before it on the same connection
    c2 = FoxgloveClient(f"ws://127.0.0.1:{srv.server.port}")
    try:
        c2.wait(lambda: c2.channels, 5, "advertise")
        good = b"\x00\x01\x00\x00" + struct.pack("<d", 0.3)
        c2.publish(1, good)
        c2.advertise(3, "/other", OP_TYPE)
        c2.publish(3, good)
        wait_until(lambda: srv.counters.client_messages_refused == 1)
        assert sink.published == [] and srv.counters.client_channels_refused == 2
    finally:
        c2.close()
