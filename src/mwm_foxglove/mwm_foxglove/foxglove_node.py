"""ROS 2 node shell around :class:`mwm_foxglove.server.LiveServer` (``foxglove_node``).

Every ``discovery_period`` the node looks at the graph's topics (``get_topic_names_and_types``)
and advertises each one whose type has installed ``.msg`` files as a Foxglove channel (``cdr``,
``ros2msg`` schema from those files: :mod:`mwm_foxglove.msgdef`). It subscribes on ROS, with
``raw=True`` (the serialized CDR bytes, no conversion in Python) and best-effort QoS (matches
every publisher, never holds one back), only to the topics a Foxglove client subscribes to, and
hands each message's bytes to the server. Publishes ``operator_input`` and ``work_environment``
(reliable, depth 10) with what clients publish on them, and ``diagnostics`` every
``diagnostics_period``. See the package README.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message

from mwm_common.counters import SequenceGaps
from mwm_common.diagnostics import OK, WARN, Status
from mwm_common.node_main import check_declared, counting, run_nodes, set_message_info, stopping
from mwm_common.ros_diagnostics import publish_diagnostics
from mwm_common.ros_messages import ros_type_class
from mwm_common.ros_params import declare

from .msgdef import MissingDefinition, message_definition
from .params import CLIENT_TOPICS, NODE_NAME, SCHEMA, help_text
from .server import LiveServer

SYNC_PERIOD = 0.1  # s: between looks at what the clients subscribe to
SUB_DEPTH = 100  # messages queued per subscription


def find_msg(package: str, name: str) -> str:
    """The installed ``share/<package>/msg/<name>.msg``."""
    from ament_index_python.packages import get_package_share_directory

    return (Path(get_package_share_directory(package)) / "msg" / f"{name}.msg").read_text()


class FoxgloveNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        values = declare(self, SCHEMA)
        check_declared(self)
        self.values = values
        # the EventsExecutor passes no message info: the subscriptions then count what they
        # receive, not what was lost on the way (dropped.<topic> reads n/a)
        self.count_losses = values["executor"] == "single"
        set_message_info(self.count_losses)
        self._schemas: dict[str, str | None] = {}  # type -> ros2msg text (None: not installed)
        self.no_schema: dict[str, str] = {}  # topic -> why it has no channel
        self.sent: dict[str, int] = {}
        self._subs: dict[str, Any] = {}
        client = {self.resolve_topic_name(t): typ for t, typ in CLIENT_TOPICS.items()}
        self._classes = {t: ros_type_class(typ) for t, typ in client.items()}
        reliable = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
        self._pubs = {t: self.create_publisher(c, t, reliable) for t, c in self._classes.items()}
        # best effort never holds a publisher back; 1 s of machine_state queued for a stall
        self._best_effort = QoSProfile(
            depth=SUB_DEPTH, reliability=QoSReliabilityPolicy.BEST_EFFORT
        )
        self.gaps: dict[str, SequenceGaps] = {}  # per subscribed topic: received, lost on the way
        self._pub_counts: dict[str, int] = {}  # publisher count per subscribed topic (_sync)
        self._dropped: dict[str, int] = {}  # lost while earlier subscriptions were on
        self.server = LiveServer(
            client,
            lambda topic, data: deserialize_message(data, self._classes[topic]),
            lambda topic, msg: self._pubs[topic].publish(msg),
            name=f"mwm-hil {self.get_fully_qualified_name()}",
            log=self._log_line,
        )
        host, port = values["foxglove_host"], values["foxglove_port"]
        # bound before the node says anything: an address in use is the only line (exit 2)
        self.port = self.server.start(host, port, values["message_backlog_size"])
        for key, value in values.items():
            self.get_logger().info(f"param {key} = {value!r}")
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", QoSProfile(depth=10))
        self._reported = (0, 0)
        self._discover()
        self.create_timer(values["discovery_period"], self._discover)
        self.create_timer(SYNC_PERIOD, self._sync)
        self.create_timer(values["diagnostics_period"], self._diagnostics)
        self.get_logger().info(
            f"{NODE_NAME} ready: Foxglove WebSocket server on ws://{host}:{self.port} "
            "(clients may publish on "
            f"{', '.join(sorted(client))})"
        )

    def _log_line(self, warn: bool, line: str) -> None:
        if warn:  # two call sites: rclpy fixes a logging call site's severity
            self.get_logger().warning(line)
        else:
            self.get_logger().info(line)

    # -- graph -> channels -----------------------------------------------------------------
    def _schema(self, ros_type: str) -> str | None:
        if ros_type not in self._schemas:
            try:
                self._schemas[ros_type] = message_definition(ros_type, find_msg)
            except (MissingDefinition, ValueError) as exc:
                self._schemas[ros_type] = None
                self.get_logger().warning(f"no channel for type {ros_type}: {exc}")
        return self._schemas[ros_type]

    def _discover(self) -> None:
        known = self.server.topics()
        for topic, types in self.get_topic_names_and_types():
            if topic in known or topic in self.no_schema:
                continue
            if len(types) != 1:
                self.no_schema[topic] = f"{len(types)} types: {', '.join(types)}"
                continue
            text = self._schema(types[0])
            if text is None:
                self.no_schema[topic] = f"no .msg files for {types[0]}"
                continue
            self.server.add_topic(topic, types[0], text)

    def _sync(self) -> None:
        """ROS subscriptions for exactly the topics some client subscribes to."""
        wanted = self.server.wanted()
        for topic in list(self._subs):
            if topic not in wanted:
                self.destroy_subscription(self._subs.pop(topic))
                gone = self.gaps.pop(topic)  # its sequence numbers end with it
                self._dropped[topic] = self._dropped.get(topic, 0) + gone.lost
        types = self.server.topics()
        counts = self._pub_counts
        for topic in wanted - set(self._subs):
            gaps = self.gaps[topic] = SequenceGaps()
            self._subs[topic] = self.create_subscription(
                ros_type_class(types[topic]),
                topic,
                counting(gaps, self._forwarder(topic), lambda t=topic: counts.get(t, 1)),
                self._best_effort,
                raw=True,
            )
        for topic, sub in self._subs.items():
            counts[topic] = max(1, sub.get_publisher_count())

    def _forwarder(self, topic: str) -> Any:
        log = self.server.log
        self.sent.setdefault(topic, 0)
        sent = self.sent

        def forward(data: bytes) -> None:
            log(topic, data, time.time_ns())
            sent[topic] += 1

        return forward

    # -- diagnostics -----------------------------------------------------------------------
    def _diagnostics(self) -> None:
        c = self.server.counters
        bad = (c.client_channels_refused, c.client_messages_malformed)
        new = (bad[0] - self._reported[0], bad[1] - self._reported[1])
        self._reported = bad
        problems = []
        if new[0]:
            problems.append(f"{new[0]} client channel(s) refused: {c.last_refusal}")
        if new[1]:
            problems.append(f"{new[1]} malformed client message(s): {c.last_malformed}")
        values = {
            "url": f"ws://{self.values['foxglove_host']}:{self.port}",
            "channels": str(len(self.server.topics())),
            "topics_without_channel": "; ".join(f"{t} ({w})" for t, w in self.no_schema.items()),
            "clients": str(c.clients_connected),
            "subscriptions": str(c.subscriptions),
            "client_channels_accepted": str(c.client_channels_accepted),
            "client_channels_refused": str(c.client_channels_refused),
            "client_messages_forwarded": str(c.client_messages_forwarded),
            "client_messages_malformed": str(c.client_messages_malformed),
            "client_messages_refused": str(c.client_messages_refused),
            "last_refusal": c.last_refusal,
            "last_malformed": c.last_malformed,
        }
        values.update({f"sent.{t}": str(n) for t, n in sorted(self.sent.items())})
        # lost between the publisher and this node (best effort under load): not ".lost", which
        # mwm-graph's health counts against the graph; a viewer's losses are not the graph's
        dropped = dict(self._dropped)
        for t, g in self.gaps.items():
            dropped[t] = dropped.get(t, 0) + g.lost
        values.update(
            {
                f"dropped.{t}": str(n) if self.count_losses else "n/a"
                for t, n in sorted(dropped.items())
            }
        )
        status = Status(
            f"{self.get_fully_qualified_name()}: foxglove server",
            WARN if problems else OK,
            "; ".join(problems) or "ok",
            values,
            hardware_id="mwm_foxglove",
        )
        publish_diagnostics(self, self._pub_diag, [status])

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def spin(nodes: list[FoxgloveNode]) -> None:
    """The node's executor (parameter ``executor``) until a stop signal: spin_once, since the
    EventsExecutor's spin does not end when the context goes down (as mwm_bringup.compose)."""
    import rclpy

    node = nodes[0]
    if node.values["executor"] == "events":
        from rclpy.experimental import EventsExecutor

        ex: Any = EventsExecutor()
    else:
        ex = rclpy.executors.SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not stopping():
            ex.spin_once(timeout_sec=0.1)
    finally:
        ex.shutdown()


def main(args: list[str] | None = None) -> int:
    # no rclpy signal handlers: a stop signal is booked, the spin loop ends on it and the node
    # is destroyed before the context goes down (mwm_common.node_main.run_nodes)
    return run_nodes(
        NODE_NAME, lambda: iter([FoxgloveNode()]), args, spin, help_text, ros_signals=False
    )


if __name__ == "__main__":
    sys.exit(main())
