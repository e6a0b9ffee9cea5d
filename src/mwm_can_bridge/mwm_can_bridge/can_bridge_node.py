"""ROS 2 node shell around :class:`mwm_can_bridge.j1939.bridge.J1939Bridge` (``can_bridge_node``).

Subscribes ``machine_state`` (mwm_interfaces/MachineState, sensor-data QoS), ``operator_input``
(mwm_interfaces/OperatorInput, reliable; only if ``forward_operator_input``) and, in mirror mode,
``actuator_command`` (mwm_interfaces/ActuatorCommand, reliable). Publishes ``actuator_command``
(ECU mode only, on every valid HCMD1 frame and every 10 ms while the command timed out) and
``diagnostics`` (diagnostic_msgs/DiagnosticArray, every ``diagnostics_period`` s). All names are
relative. The CAN work (receive, transmit schedule, timeouts, reconnects) runs in two threads of
the plain-Python core; ROS callbacks only hand data over. See the package README for the
parameters and the CAN interface.
"""

from __future__ import annotations

import json
import os
import sys
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data

from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.address_claim import Name
from mwm_can_bridge.j1939.bridge import (
    CAB,
    DEFAULT_NAMES,
    ECU,
    ENGINE,
    TRANSMISSION,
    BridgeConfig,
    J1939Bridge,
    Mode,
    default_rx_periods,
    default_tx_periods,
)
from mwm_can_bridge.j1939.bus import ResilientBus, make_bus_factory
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.mapping import Command, OperatorState, PlantState
from mwm_can_bridge.j1939.runner import BridgeRunner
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
        p = self._declare_all()
        self.codec = J1939Codec(p["dbc_file"] or _installed_dbc())
        mode = Mode(p["mode"])
        names = dict(DEFAULT_NAMES)
        for node in (ENGINE, TRANSMISSION, CAB, ECU):
            text = p[f"{node}_name"]
            if text:
                names[node] = Name.parse(text)
        tx = default_tx_periods()
        for k in tx:
            tx[k] = p[f"tx_period_ms.{k}"] / 1000.0
        rx = default_rx_periods()
        for k in rx:
            rx[k] = p[f"rx_period_ms.{k}"] / 1000.0
        self.cfg = BridgeConfig(
            mode=mode,
            engine_address=p["engine_address"],
            transmission_address=p["transmission_address"],
            cab_address=p["cab_address"],
            ecu_address=p["ecu_address"],
            names=names,
            reference_torque=p["reference_torque"],
            command_timeout_periods=p["command_timeout_periods"],
            tx_periods=tx,
            rx_periods=rx,
            idle_speed=p["idle_speed"],
            max_speed=p["max_speed"],
            state_timeout=p["state_timeout"],
            operator_timeout=p["operator_timeout"],
            bitrate=p["bitrate"],
        )
        extra: dict[str, Any] = json.loads(p["can_kwargs"]) if p["can_kwargs"] else {}
        self.bus = ResilientBus(
            make_bus_factory(p["interface"], p["channel"], p["bitrate"], **extra),
            tx_retries=p["tx_retries"],
            backoff_max=p["reconnect_backoff_max"],
        )
        self._pub_cmd = None
        if mode is Mode.ECU:
            self._pub_cmd = self.create_publisher(
                ActuatorCommand, "actuator_command", QoSProfile(depth=10)
            )
        self.bridge = J1939Bridge(self.codec, self.cfg, self.bus.send, self._on_command)
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", QoSProfile(depth=10))
        self.create_subscription(
            MachineState, "machine_state", self._on_state, qos_profile_sensor_data
        )
        if p["forward_operator_input"]:
            self.create_subscription(
                OperatorInput, "operator_input", self._on_operator, QoSProfile(depth=10)
            )
        if mode is Mode.MIRROR:
            self.create_subscription(
                ActuatorCommand, "actuator_command", self._on_actuator_command, QoSProfile(depth=10)
            )
        self._hardware_id = f"{p['interface'] or '(python-can config)'}:{p['channel']}"
        self.runner = BridgeRunner(self.bridge, self.bus, poll_period=p["poll_period_ms"] / 1000.0)
        self.runner.start()
        self.create_timer(p["diagnostics_period"], self._publish_diagnostics)
        self.get_logger().info(
            f"J1939 bridge on {self._hardware_id} ({self.bus.channel_info or 'connecting'}), "
            f"mode {mode.value}, DBC {self.codec.dbc_path}"
        )

    def _declare_all(self) -> dict[str, Any]:
        defaults: list[tuple[str, Any, str]] = [
            ("interface", "socketcan", "python-can interface; '' = python-can configuration"),
            ("channel", "vcan0", "CAN channel; '' = python-can configuration"),
            ("bitrate", 250000, "bit/s (J1939: 250000 or 500000); used for the bus load too"),
            ("can_kwargs", "", "extra can.Bus keyword arguments as a JSON object"),
            ("dbc_file", "", "DBC file; '' = installed share/mwm_can_bridge/dbc/mwm_j1939.dbc"),
            (
                "mode",
                "ecu",
                "ecu: ECU commands -> actuator_command; mirror: actuator_command -> bus",
            ),
            ("engine_address", 0x00, "source address of the emulated engine ECU"),
            ("transmission_address", 0x03, "source address of the emulated transmission ECU"),
            ("cab_address", 0x05, "source address of the emulated cab controls (OPI1); -1 = off"),
            ("ecu_address", 0x27, "HST controller ECU address (expected source; -1 = any)"),
            ("engine_name", "", "64-bit J1939 NAME (hex string); '' = default"),
            ("transmission_name", "", "64-bit J1939 NAME (hex string); '' = default"),
            ("cab_name", "", "64-bit J1939 NAME (hex string); '' = default"),
            ("ecu_name", "", "NAME of the mirrored controller in mirror mode; '' = default"),
            ("reference_torque", 345.0, "N m, engine reference torque (SPN 544) for EEC1 %"),
            ("command_timeout_periods", 3.0, "missed periods before a command times out"),
            ("idle_speed", 89.0, "rad/s, engine speed request without TSC1 and pedal"),
            ("max_speed", 251.3, "rad/s, engine speed request at full pedal without TSC1"),
            ("state_timeout", 0.5, "s without machine_state before sending 'not available'"),
            ("operator_timeout", 1.0, "s without operator_input before the pedal is unknown"),
            ("forward_operator_input", True, "subscribe operator_input: EEC2 pedal, OPI1"),
            ("tx_retries", 2, "retries of a frame when the transmit queue is full (ENOBUFS)"),
            ("reconnect_backoff_max", 5.0, "s, maximum wait between reconnect attempts"),
            ("poll_period_ms", 0.5, "ms, minimum sleep of the transmit/timeout timer thread"),
            ("diagnostics_period", 1.0, "s between diagnostics messages"),
        ]
        for k, v in default_tx_periods().items():
            defaults.append((f"tx_period_ms.{k}", float(v * 1000.0), f"ms, period of {k}"))
        for k, v in default_rx_periods().items():
            defaults.append((f"rx_period_ms.{k}", float(v * 1000.0), f"ms, expected period of {k}"))
        values: dict[str, Any] = {}
        lines = []
        for name, default, desc in defaults:
            self.declare_parameter(name, default, ParameterDescriptor(description=desc))
            values[name] = self.get_parameter(name).value
            lines.append(f"  {name}: {values[name]!r}")
        self.get_logger().info("parameters:\n" + "\n".join(lines))
        return values

    # -- ROS -> bridge ---------------------------------------------------------------------
    def _on_state(self, msg: MachineState) -> None:
        self.bridge.update_plant(PlantState.from_msg(msg), time.monotonic())

    def _on_operator(self, msg: OperatorInput) -> None:
        self.bridge.update_operator(OperatorState.from_msg(msg), time.monotonic())

    def _on_actuator_command(self, msg: ActuatorCommand) -> None:
        self.bridge.update_command(Command.from_msg(msg), time.monotonic())

    # -- bridge -> ROS (called from the bridge's threads) ------------------------------------
    def _on_command(self, cmd: Command) -> None:
        if self._pub_cmd is None:
            return
        msg = ActuatorCommand()
        msg.header.stamp = self.get_clock().now().to_msg()
        cmd.apply_to(msg)
        self._pub_cmd.publish(msg)

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        for item in self.bridge.diagnostics(
            time.monotonic(), self.bus.counters, self.bus.is_up, self.bus.channel_info
        ):
            st = DiagnosticStatus()
            st.level = bytes([item.level])
            st.name = f"can_bridge_node: {item.name}"
            st.message = item.message
            st.hardware_id = self._hardware_id
            vals = dict(item.values)
            if item.name == "can bus" and self.bus.last_error:
                vals["last_error"] = self.bus.last_error
            st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
            arr.status.append(st)
        self._pub_diag.publish(arr)

    def destroy_node(self) -> None:
        self.runner.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point ``can_bridge_node``."""
    rclpy.init(args=args)
    try:
        node = CanBridgeNode()
    except (ValueError, OSError, KeyError) as e:
        print(f"can_bridge_node: invalid parameters: {e}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
