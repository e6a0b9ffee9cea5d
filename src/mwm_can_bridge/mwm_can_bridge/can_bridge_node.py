"""ROS 2 node shell around :class:`mwm_can_bridge.j1939.bridge.J1939Bridge` (``can_bridge_node``).

Subscribes ``machine_state`` (mwm_interfaces/MachineState, sensor-data QoS), ``operator_input``
(mwm_interfaces/OperatorInput, reliable; only if ``forward_operator_input``) and, in mirror mode,
``actuator_command`` (mwm_interfaces/ActuatorCommand, reliable). Publishes ``actuator_command``
(ECU mode only, on every valid HCMD1 frame and every 10 ms while the command timed out) and
``diagnostics`` (diagnostic_msgs/DiagnosticArray, every ``diagnostics_period`` s) and ``dtc``
(the emulated CAs' DTCs, DiagnosticArray, on change and at 1 Hz). All names are
relative. The CAN work (receive, transmit schedule, timeouts, reconnects) runs in two threads of
the plain-Python core; ROS callbacks only hand data over. See the package README for the
parameters and the CAN interface.
"""

from __future__ import annotations

import errno
import logging
import os
import sys
import time
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data

from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.bridge import J1939Bridge, Mode
from mwm_can_bridge.j1939.bus import ResilientBus, make_bus_factory
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.dm import dtc_statuses
from mwm_can_bridge.j1939.mapping import Command, OperatorState, PlantState
from mwm_can_bridge.j1939.runner import BridgeRunner
from mwm_can_bridge.params import SCHEMA, USAGE, settings_from
from mwm_common.counters import SequenceGaps
from mwm_common.diagnostics import OK, WARN, LossReport, Status, topic_counts
from mwm_common.errors import UserError
from mwm_common.lockstep import ns_to_sec_nsec
from mwm_common.node_main import check_declared, counting, one_line, run_node
from mwm_common.realtime import set_fifo_priority
from mwm_common.ros_diagnostics import diagnostic_array, publish_diagnostics
from mwm_common.ros_messages import from_msg, to_msg
from mwm_common.ros_params import declare
from mwm_interfaces.msg import ActuatorCommand, MachineState, OperatorInput


def _installed_dbc() -> str:
    try:
        from ament_index_python.packages import get_package_share_directory

        path = os.path.join(get_package_share_directory("mwm_can_bridge"), "dbc", "mwm_j1939.dbc")
        if os.path.isfile(path):
            return path
    except Exception:
        pass
    return find_default_dbc()


class CanBridgeNode(Node):
    def __init__(self) -> None:
        super().__init__("can_bridge_node")
        route_logging(self)
        # every parameter checked (names, types, ranges, the DBC) before the node says anything
        # or starts anything: a bad one is the only line (run_node: exit 2)
        values = self._declare_all()
        check_declared(self)  # unknown keys (a misspelt -p or params-file key): refused
        st = settings_from(values)  # every value checked before anything starts
        dbc = st.dbc_file or _installed_dbc()
        try:
            self.codec = J1939Codec(dbc)
        except Exception as exc:  # a DBC that does not load is a configuration error
            raise UserError(f"dbc_file: cannot load {dbc!r}: {one_line(exc)}") from None
        lines = [f"  {name}: {value!r}" for name, value in values.items()]
        self.get_logger().info("parameters:\n" + "\n".join(lines))
        self.cfg = st.config
        mode = self.cfg.mode
        self.bus = ResilientBus(
            make_bus_factory(st.interface, st.channel, st.bitrate, **st.can_kwargs),
            tx_retries=st.tx_retries,
            backoff_max=st.reconnect_backoff_max,
            rx_buffer_bytes=st.rx_buffer_bytes,
        )
        self._pub_cmd = None
        if mode is Mode.ECU:
            self._pub_cmd = self.create_publisher(
                ActuatorCommand, "actuator_command", QoSProfile(depth=10)
            )
        self.bridge = J1939Bridge(self.codec, self.cfg, self.bus.send, self._on_command)
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", QoSProfile(depth=10))
        self.gaps: dict[str, SequenceGaps] = {}
        self._losses = LossReport()
        self._subscribe(MachineState, "machine_state", self._on_state, qos_profile_sensor_data)
        if st.forward_operator_input:
            self._subscribe(
                OperatorInput, "operator_input", self._on_operator, QoSProfile(depth=10)
            )
        if mode is Mode.MIRROR:
            self._subscribe(
                ActuatorCommand, "actuator_command", self._on_actuator_command, QoSProfile(depth=10)
            )
        self._hardware_id = f"{st.interface or '(python-can config)'}:{st.channel}"
        self.runner = BridgeRunner(
            self.bridge, self.bus, poll_period=st.poll_period, queue_size=st.rx_queue_size
        )
        open_bus_at_start(self.bus, st.interface, st.channel)
        if st.realtime_priority:  # before the runner: its threads inherit the policy
            warning = set_fifo_priority(st.realtime_priority)
            if warning:
                self.get_logger().warning(warning)
        self.runner.start()
        self.create_timer(st.diagnostics_period, self._publish_diagnostics)
        self._init_dtc_topic()  # DTC hook: the `dtc` topic
        self.get_logger().info(
            f"J1939 bridge on {self._hardware_id} ({self.bus.channel_info or 'connecting'}), "
            f"mode {mode.value}, DBC {self.codec.dbc_path}"
        )

    def _subscribe(self, msg_type: Any, topic: str, callback: Any, qos: Any) -> None:
        gaps = self.gaps[topic] = SequenceGaps()
        holder: list[Any] = []
        sub = self.create_subscription(
            msg_type,
            topic,
            counting(gaps, callback, lambda: holder[0].get_publisher_count() if holder else 1),
            qos,
        )
        holder.append(sub)

    def _declare_all(self) -> dict[str, Any]:
        # every -p / params-file value is checked against the schema first (one line naming
        # the key); ranges and units go into the descriptors; integers stay doubles
        return declare(self, SCHEMA)

    # -- ROS -> bridge ---------------------------------------------------------------------
    def _on_state(self, msg: MachineState) -> None:
        self.bridge.update_plant(from_msg(msg, PlantState), time.monotonic())
        self._publish_dtc(on_change=True)  # DTC hook

    def _on_operator(self, msg: OperatorInput) -> None:
        self.bridge.update_operator(from_msg(msg, OperatorState), time.monotonic())

    def _on_actuator_command(self, msg: ActuatorCommand) -> None:
        self.bridge.update_command(from_msg(msg, Command), time.monotonic())

    # -- bridge -> ROS (called from the bridge's threads) ------------------------------------
    def _on_command(self, cmd: Command) -> None:
        if self._pub_cmd is None:
            return
        if not self.context.ok():
            return  # shutting down: the runner is stopped next
        msg = to_msg(cmd)
        msg.header.stamp = self.get_clock().now().to_msg()
        try:
            self._pub_cmd.publish(msg)
        except Exception:  # the context went down between the check and the publish
            if self.context.ok():
                raise

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        items = self.bridge.diagnostics(
            now,
            bus_info=self.bus.channel_info,
            bus_status=self.bus.status(now, self.cfg.recent_window),
        )
        items.append(self.runner.rxq.diag_item(now, self.cfg.recent_window))
        items.append(self.runner.schedule.diag_item())
        items.append(can_faults_item(self.bridge))
        statuses = []
        for item in items:
            vals = dict(item.values)
            if item.name == "can bus" and self.bus.last_error:
                vals["last_error"] = self.bus.last_error
            statuses.append(
                Status(
                    f"{self.get_name()}: {item.name}",
                    item.level,
                    item.message,
                    vals,
                    self._hardware_id,
                )
            )
        statuses.append(self._topics_status())
        publish_diagnostics(self, self._pub_diag, statuses)

    def _topics_status(self) -> Status:
        """Messages of the subscribed topics received and lost before the callback (DDS
        queue overflow, from publication sequence numbers); WARN while losing."""
        losing = [f"{t} ({n})" for t, n in self._losses.since_last(self.gaps).items()]
        return Status(
            f"{self.get_name()}: ros inputs",
            WARN if losing else OK,
            "messages lost: " + ", ".join(losing) if losing else "no messages lost",
            topic_counts(self.gaps),
            self._hardware_id,
        )

    # -- DTC hook: topic `dtc` (README "ROS topic dtc"), on change and at 1 Hz ---------------
    def _init_dtc_topic(self) -> None:
        self._pub_dtc = self.create_publisher(DiagnosticArray, "dtc", QoSProfile(depth=10))
        self._dtc_changes = -1
        self.create_timer(1.0, self._publish_dtc)

    def _publish_dtc(self, on_change: bool = False) -> None:
        if not hasattr(self, "_pub_dtc"):
            return  # a state before the hook exists
        changes, stamp_ns, reports = self.bridge.dm.report()
        if on_change and changes == self._dtc_changes:
            return
        self._dtc_changes = changes
        if not self.context.ok():
            return
        sec, nanosec = ns_to_sec_nsec(stamp_ns)
        try:
            self._pub_dtc.publish(
                diagnostic_array(dtc_statuses(reports), Time(sec=sec, nanosec=nanosec))
            )
        except RuntimeError:  # the context went down between the check and the publish
            if self.context.ok():
                raise

    def destroy_node(self) -> None:
        runner = getattr(self, "runner", None)  # absent when the configuration was refused
        if runner is not None:
            runner.stop()
        super().destroy_node()


# -- start-up, logging and fault diagnostics (kept apart from the node's wiring) -------------

START_RETRY_S = 5.0  # a hub / server that refuses the connection may still be starting
_RETRY_ERRNOS = {errno.ECONNREFUSED, errno.ECONNRESET, errno.ETIMEDOUT}


def open_bus_at_start(bus: ResilientBus, interface: str, channel: str) -> None:
    """The bus must open at start: a bridge without its bus fails the run loudly (one line,
    exit code 2) instead of retrying unseen. A connection refused (a hub still starting) is
    retried for START_RETRY_S; later losses of the bus are reconnected as before."""
    deadline = time.monotonic() + START_RETRY_S
    while not bus.connect():
        exc = bus.last_exception
        code = getattr(exc, "errno", None)
        if (isinstance(exc, ConnectionError) or code in _RETRY_ERRNOS) and (
            time.monotonic() < deadline
        ):
            bus._next_attempt = 0.0  # noqa: SLF001 - retry now, not after the backoff
            time.sleep(0.1)
            continue
        where = f"interface {interface or '(python-can config)'}, channel {channel or '-'}"
        raise UserError(
            f"cannot open the CAN bus ({where}): {one_line(exc) if exc else 'failed'}; set "
            "interface/channel (mwm-graph --can-interface/--can-channel, or --can-hub)"
        )


class _RclpyHandler(logging.Handler):
    """Python logging of the core (mwm_can_bridge.*, python-can) through the node's rclpy
    logger: every line with time, level and node name."""

    def __init__(self, node: Node) -> None:
        super().__init__(logging.INFO)
        self.logger = node.get_logger()

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = f"{record.name}: {record.getMessage()}"
            if record.levelno >= logging.ERROR:
                self.logger.error(text)
            elif record.levelno >= logging.WARNING:
                self.logger.warning(text)
            else:
                self.logger.info(text)
        except Exception:  # noqa: BLE001 - logging must never break the bridge
            pass


def route_logging(node: Node) -> None:
    handler = _RclpyHandler(node)
    for name in ("mwm_can_bridge", "can"):
        lg = logging.getLogger(name)
        lg.handlers = [h for h in lg.handlers if not isinstance(h, _RclpyHandler)] + [handler]
        lg.setLevel(logging.INFO if name == "mwm_can_bridge" else logging.WARNING)
        lg.propagate = False


def can_faults_item(bridge: J1939Bridge) -> Any:
    """The ``can faults`` diagnostic: the active can.* faults and what they did."""
    from mwm_can_bridge.j1939.bridge import DiagItem

    vals = bridge.canfaults.diag_values()
    vals["bus_off_rejoins"] = str(bridge.events["bus_off_rejoins"])
    # MachineState.active_faults texts that did not parse (not from a plant): ignored
    vals["fault_text_rejected"] = str(bridge.sensor_faults.rejected)
    active = vals["active"]
    level = 2 if bridge.canfaults.bus_off else (1 if active else 0)
    text = "bus-off" if bridge.canfaults.bus_off else (active or "none")
    return DiagItem("can faults", level, text, vals)


def main(args: list[str] | None = None) -> int:
    """Entry point ``can_bridge_node``: configuration errors are one line, exit code 2."""
    return run_node(
        "can_bridge_node", CanBridgeNode, args, help_text=lambda: SCHEMA.help_text(USAGE)
    )


if __name__ == "__main__":
    sys.exit(main())
