"""ROS 2 node shell around :class:`mwm_hst_controller.control.HstController`.

Subscribes ``operator_input`` (mwm_interfaces/OperatorInput, reliable) and ``machine_state``
(mwm_interfaces/MachineState, sensor-data QoS: best effort, matches any publisher); publishes
``actuator_command`` (ActuatorCommand) every ``1/rate_hz`` s, ``controller_status``
(ControllerStatus) and ``diagnostics`` (diagnostic_msgs/DiagnosticArray) at ``status_rate_hz``.
All names are relative: ``--ros-args -r __ns:=/machine2`` moves everything.

Parameters: every parameter of ``control.params.SCHEMA`` is declared with its dotted name
(``normal.n_ps_rpm``, ``brake.hold_torque``, ...), its range, unit and read-only flag
(``ros2 param describe``; ``--help`` lists them).  Their defaults come from the YAML file named
by the read-only parameter ``params_file`` ('' = the installed
``share/mwm_hst_controller/config/controller.yaml``); values given on the command line or with
``--ros-args --params-file FILE`` override them (the ROS mechanism).  Changes at run time
(``ros2 param set``) are validated as a whole parameter set and rejected with the reason when
invalid.  ``use_sim_time`` is rclpy's: the node clock drives the timers, the state timeout and
the shift timers.

Lockstep (``lockstep: true``, with ``use_sim_time: true``): for deterministic runs through the
live graph the node computes once per machine_state(t_k) - when the operator_input stamped t_k
has arrived too (``lockstep_wait_operator``, default true) - and publishes actuator_command
stamped t_k; a repeated state (the plant asks again) gets the same command again. No timer runs
in this mode and the state timeout does not apply: the plant holds the clock.

A machine_state stamped earlier than the last one (the plant was restarted or reset and begins
again at t = 0) resets the controller and clears the lockstep caches, so that the new run's t_k
is computed afresh and never answered from the old run's cache (diagnostics ``plant_resets``).

Safety: before the first MachineState and when none arrived for ``state_timeout_s``, the output
is the safe state (pump solenoids off, D8 off, hold brakes, park brake applied, engine idle) and
diagnostics report ERROR "plant state stale".  Operator inputs with NaN/inf or out-of-range
values are rejected, counted (ControllerStatus.rejected_inputs, diagnostics) and the last good
input is kept.  Until the first good one, and when no good one arrived for ``operator_timeout_s``,
the operator command is neutral and the park brake is applied besides the hold brake (real-time
mode; in lockstep each state comes with its operator input).  ``park_brake_release`` is true only
while the node controls normally.

Sensor faults: the node reads MachineState through ``control.sensors.SensorReader`` (the sensor
faults of ``active_faults`` applied, as a real sensor would read); the plausibility monitor of
``HstController`` trips to the safe state on a sensor without a valid value or out of range for
``sensors.DEBOUNCE_S`` (latched until plausible for ``sensors.RECOVER_S`` or a plant reset):
diagnostics ERROR "sensor fault: ...", ``sensor_fault``, ``sensor_fault_trips``. The stroke
monitor (``control.stroke``) trips to the same safe state when the measured pump or motor
displacement does not follow the command: diagnostics ERROR "stroke fault: pump commanded 0.00,
measured 1.00 for 0.2 s: safe state", ``stroke_fault``, ``stroke_fault_trips``.

Overload: messages lost before the callbacks (DDS queue overflow under a flood) are counted per
subscribed topic from the publication sequence numbers (diagnostics
``<topic>_received`` / ``<topic>_lost``, WARN for a second after a loss).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, QoSReliabilityPolicy, qos_profile_sensor_data

from mwm_common.counters import SequenceGaps
from mwm_common.lockstep import Responder, ns_of, ns_to_seconds
from mwm_common.messages import MachineState as MachineStateData
from mwm_common.node_main import check_declared, counting, run_node
from mwm_common.ros_messages import from_msg, to_msg
from mwm_common.ros_params import changed_values, declare
from mwm_common.schema import ParameterError
from mwm_hst_controller.control import (
    ControllerOutput,
    HstController,
    OperatorCommand,
    PlantFeedback,
    validate_operator,
)
from mwm_hst_controller.control.params import (
    FILE_SCHEMA,
    LAUNCH_SCHEMA,
    SCHEMA,
    USAGE,
    ControllerParams,
    NodeParams,
    default_params_path,
    node_params_from_flat,
    params_from_flat,
    read_params_file,
    read_section,
    split_flat,
)
from mwm_hst_controller.control.sensors import SensorReader
from mwm_interfaces.msg import ActuatorCommand, ControllerStatus, MachineState, OperatorInput

NODE_NAME = "controller_node"


def operator_from_msg(msg: OperatorInput) -> OperatorCommand:
    """OperatorInput -> OperatorCommand (the message dataclass; no validation)."""
    return from_msg(msg, OperatorCommand)


def feedback_from_msg(msg: MachineState, reader: SensorReader | None = None) -> PlantFeedback:
    """MachineState -> PlantFeedback: what the sensors read under its active_faults (with a
    ``reader``), else the true values."""
    data = from_msg(msg, MachineStateData)
    return reader.feedback(data) if reader is not None else PlantFeedback.from_state(data)


class ControllerNode(Node):
    """The HST controller node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)

        # 1. the read-only launch parameters, among them the file that gives the defaults
        launch = declare(self, LAUNCH_SCHEMA)
        path = str(launch["params_file"]) or str(default_params_path())
        self.lockstep = bool(launch["lockstep"])
        self.lockstep_wait_operator = bool(launch["lockstep_wait_operator"])
        # lockstep: one command per machine_state stamp (with the operator_input of that stamp)
        self._lockstep: Responder[ActuatorCommand] = Responder(
            ("state", "operator"),
            self._lockstep_step,
            required=("state", "operator") if self.lockstep_wait_operator else ("state",),
            on_backwards=self._follow_plant_reset,
        )

        # 2. declare everything (ranges, units in the descriptors); command-line and
        # --params-file overrides win over the file; an integer for a double stays a double
        values = declare(self, FILE_SCHEMA.with_defaults(self._load_file(path)))
        control, node = split_flat(values)
        params = params_from_flat(control)  # orderings: ParameterError -> one line, exit 2
        self.node_params = node_params_from_flat(node)
        self._control_flat: dict[str, Any] = control
        self._node_flat: dict[str, Any] = node
        self._pending: tuple[ControllerParams, NodeParams] | None = None
        self._pending_flat: tuple[dict[str, Any], dict[str, Any]] = ({}, {})
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)

        # 3. controller and state
        self.controller = HstController(params)
        self.sensors = SensorReader()  # the sensor faults of MachineState.active_faults
        self._sensor_fault = ""
        self._stroke_fault = ""
        self._op = OperatorCommand()  # neutral until the first good OperatorInput
        self._op_received = False
        self._op_t: float | None = None  # node-clock time of the last OperatorInput
        self._op_stale = False
        self._last_rejection = ""
        self._state: MachineState | None = None
        self._state_t: float | None = None
        self._out: ControllerOutput = self.controller.safe_output(stale=True)
        self._stale = True
        self._invalid_state = False
        self._ticks = 0
        self._last_shift_event = ""
        self.plant_resets = 0  # machine time went backwards (plant restarted / reset)
        self.gaps = {"operator_input": SequenceGaps(), "machine_state": SequenceGaps()}
        self._lost_reported = 0
        self._loss_warn_until = -1.0  # wall time until which diagnostics WARN "messages lost"

        # 4. ROS interfaces (relative names)
        self._pub_cmd = self.create_publisher(
            ActuatorCommand, "actuator_command", QoSProfile(depth=10)
        )
        self._pub_status = self.create_publisher(
            ControllerStatus, "controller_status", QoSProfile(depth=10)
        )
        self._pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", QoSProfile(depth=10))
        reliable = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
        self._sub_op = self.create_subscription(
            OperatorInput,
            "operator_input",
            counting(
                self.gaps["operator_input"],
                self._on_operator,
                lambda: self._sub_op.get_publisher_count(),
            ),
            reliable if self.lockstep else QoSProfile(depth=10),
        )
        self._sub_state = self.create_subscription(
            MachineState,
            "machine_state",
            counting(
                self.gaps["machine_state"],
                self._on_state,
                lambda: self._sub_state.get_publisher_count(),
            ),
            reliable if self.lockstep else qos_profile_sensor_data,
        )
        if self.lockstep:
            self._pub_cmd = self.create_publisher(ActuatorCommand, "actuator_command", reliable)
        self._timer = (
            None if self.lockstep else self.create_timer(1.0 / self.node_params.rate_hz, self._tick)
        )
        self._status_timer = self.create_timer(
            1.0 / self.node_params.status_rate_hz, self._publish_status
        )

        check_declared(self)  # a misspelt parameter: refused before "ready"
        lines = [f"  params_file: {path}"]
        lines += [f"  {k}: {v}" for k, v in sorted(self._node_flat.items())]
        lines += [f"  {k}: {v}" for k, v in sorted(self._control_flat.items())]
        self.get_logger().info("parameters:\n" + "\n".join(lines))
        self.get_logger().info(
            f"controller_node ready: {self.get_fully_qualified_name()} at "
            f"{self.node_params.rate_hz:g} Hz, state timeout {self.node_params.state_timeout_s:g} s"
        )

    # -- parameters ----------------------------------------------------------------------------

    def _load_file(self, path: str) -> dict[str, Any]:
        """The dotted values of the node's section of ``path`` (this node's name, else
        controller_node), checked; ParameterError naming params_file and the file."""
        try:
            flat = read_section(read_params_file(path), (self.get_name(), NODE_NAME), path)
            control, node = split_flat(flat)
            params_from_flat(control, allow_missing=True)
            node_params_from_flat(node)
        except ParameterError as e:
            text = str(e)
            raise ParameterError(
                f"params_file: {text}" if text.startswith(path) else f"params_file {path}: {text}"
            ) from None
        return {**control, **node}

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        control = dict(self._control_flat)
        node = dict(self._node_flat)
        try:
            for key, value in changed_values(changes, FILE_SCHEMA).items():
                (node if key in node else control)[key] = value
            new = params_from_flat(control)
            new_node = node_params_from_flat(node)
        except ValueError as e:
            self.get_logger().warning(f"parameter change rejected: {e}")
            return SetParametersResult(successful=False, reason=str(e))
        self._pending = (new, new_node)
        self._pending_flat = (control, node)
        return SetParametersResult(successful=True)

    def _post_set_parameters(self, changes: list[Parameter]) -> None:
        if self._pending is None:
            return
        new, new_node = self._pending
        self._control_flat, self._node_flat = self._pending_flat
        self._pending = None
        self.controller.set_params(new)
        old = self.node_params
        self.node_params = new_node
        if new_node.rate_hz != old.rate_hz and self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / new_node.rate_hz, self._tick)
        if new_node.status_rate_hz != old.status_rate_hz:
            self.destroy_timer(self._status_timer)
            self._status_timer = self.create_timer(
                1.0 / new_node.status_rate_hz, self._publish_status
            )
        names = ", ".join(f"{p.name}={p.value}" for p in changes)
        self.get_logger().info(f"parameters changed: {names}")

    # -- inputs --------------------------------------------------------------------------------

    def _now(self) -> float:
        return float(self.get_clock().now().nanoseconds) * 1e-9

    def _on_operator(self, msg: OperatorInput) -> None:
        try:
            op = operator_from_msg(msg)
            validate_operator(op)
        except (ValueError, TypeError, OverflowError) as e:
            n = self.controller.note_rejected_input()
            self._last_rejection = str(e)
            self.get_logger().warning(
                f"operator input rejected ({n} so far): {e}", throttle_duration_sec=1.0
            )
            return
        self._op = op
        self._op_received = True
        self._op_t = self._now()
        if self._op_stale:
            self.get_logger().info("operator input back")
        self._op_stale = False
        if self.lockstep:
            self._lockstep_offer("operator", msg, op)

    def _on_state(self, msg: MachineState) -> None:
        self._state = msg
        self._state_t = self._now()
        if self.lockstep:
            self._lockstep_offer("state", msg, msg)

    def _lockstep_offer(self, name: str, msg: Any, value: Any) -> None:
        """A state or operator input of the lockstep: publish the command it completes, or the
        cached one when the plant asks again for a state already answered."""
        cmd = self._lockstep.offer(name, ns_of(msg.header.stamp), value)
        if cmd is not None:
            self._pub_cmd.publish(cmd)

    def _follow_plant_reset(self, last: int, key: int) -> bool:
        """Machine time went backwards: a new plant (restart, reset) begins again. Start afresh
        (the Responder cleared its caches), so that no t_k of the new run is answered from the
        old run's cache."""
        self.plant_resets += 1
        self.controller.reset()
        self.get_logger().warning(
            f"machine time went backwards from {ns_to_seconds(last):.3f} s to "
            f"{ns_to_seconds(key):.3f} s (plant restarted or reset): controller reset, "
            "lockstep caches cleared"
        )
        return True

    def _lockstep_step(self, key: int, inputs: dict[str, Any]) -> ActuatorCommand:
        """The command for machine_state(t_k) (and operator_input(t_k) when it came; else the
        latest good one) with t = t_k, stamped like the state."""
        state: MachineState = inputs["state"]
        op = inputs.get("operator", self._op)
        return self._control_step(ns_to_seconds(key), op, state, state.header.stamp)

    # -- control step --------------------------------------------------------------------------

    def _tick(self) -> None:
        t = self._now()
        stale = (
            self._state is None
            or self._state_t is None
            or t - self._state_t > self.node_params.state_timeout_s
        )
        timeout = self.node_params.operator_timeout_s
        if (
            timeout > 0.0
            and self._op_t is not None
            and t - self._op_t > timeout
            and not self._op_stale
        ):
            # the cab went silent: a stuck pedal must not stay in force
            self._op_stale = True
            self._op = OperatorCommand(drive_mode=self._op.drive_mode)
            self.get_logger().warning(
                f"no operator input for {timeout:g} s: neutral with the hold brake"
            )
        # nobody in the cab (no good input yet, or it timed out): park brake applied
        lost = self._op_stale or not self._op_received
        stamp = self.get_clock().now().to_msg()
        state = None if stale else self._state
        self._pub_cmd.publish(self._control_step(t, self._op, state, stamp, operator_lost=lost))

    def _control_step(
        self,
        t: float,
        op: OperatorCommand,
        state: MachineState | None,
        stamp: Any,
        *,
        operator_lost: bool = False,
    ) -> ActuatorCommand:
        """One control step at t, in lockstep and in real time: the command stamped ``stamp``;
        the safe output when ``state`` is None (stale) or the step fails."""
        self._invalid_state = False
        self._sensor_fault = ""
        self._stroke_fault = ""
        if state is None:
            out = self.controller.safe_output(stale=True)
        else:
            try:
                fb = feedback_from_msg(state, self.sensors)
                out = self.controller.update(t, op, fb, operator_lost=operator_lost)
                fault = out.sensor_fault or out.stroke_fault
                self._invalid_state = out.safe_state and not fault
                self._sensor_fault = out.sensor_fault
                self._stroke_fault = out.stroke_fault
            except Exception as e:  # noqa: BLE001 - never crash the control loop
                self.get_logger().error(f"control step failed: {e}", throttle_duration_sec=1.0)
                out = self.controller.safe_output(stale=False)
                self._invalid_state = True
        self._stale = state is None
        self._out = out
        if out.shift_event:
            self._last_shift_event = out.shift_event
            self.get_logger().info(f"gear: {out.shift_event} -> {out.gear_request}")
        self._ticks += 1
        msg = self._command_msg(out)
        msg.header.stamp = stamp
        return msg

    @staticmethod
    def _command_msg(out: ControllerOutput) -> ActuatorCommand:
        return to_msg(out)

    # -- status and diagnostics ----------------------------------------------------------------

    def _health(self, out: ControllerOutput, wall: float) -> tuple[bytes, str]:
        """The diagnostics level and message: the most severe condition wins."""
        if self._stale:
            return DiagnosticStatus.ERROR, "plant state stale" + (
                " (no MachineState received yet)" if self._state is None else ""
            )
        if self._sensor_fault:
            return DiagnosticStatus.ERROR, f"sensor fault: {self._sensor_fault}: safe state"
        if self._stroke_fault:
            return DiagnosticStatus.ERROR, f"stroke fault: {self._stroke_fault}: safe state"
        if self._invalid_state:
            return DiagnosticStatus.ERROR, "plant state invalid (NaN/inf): safe output"
        if self._op_stale:
            return DiagnosticStatus.WARN, "operator input timeout: neutral, hold brake, park brake"
        if not self._op_received and not self.lockstep:
            return DiagnosticStatus.WARN, "no operator input yet: neutral, hold brake, park brake"
        if wall < self._loss_warn_until:
            lost = ", ".join(f"{topic} {g.lost}" for topic, g in self.gaps.items() if g.lost)
            return DiagnosticStatus.WARN, f"messages lost before the callbacks (overload): {lost}"
        if out.status.supply_limited:
            return DiagnosticStatus.WARN, "supply limited: a solenoid current cannot be reached"
        if out.direction_change_pending:
            return (
                DiagnosticStatus.WARN,
                "direction change refused above the speed limit: destroking",
            )
        return DiagnosticStatus.OK, "ok"

    def _publish_status(self) -> None:
        out = self._out
        s = out.status
        stamp = self.get_clock().now().to_msg()
        msg = to_msg(
            replace(
                s,
                plant_state_stale=bool(self._stale),
                rejected_inputs=int(self.controller.rejected_inputs),
            )
        )
        msg.header.stamp = stamp
        self._pub_status.publish(msg)

        diag = DiagnosticStatus()
        diag.name = f"{self.get_fully_qualified_name()}: HST controller"
        diag.hardware_id = "mwm_hst_controller"
        lost = sum(g.lost for g in self.gaps.values())
        wall = time.monotonic()
        if lost > self._lost_reported:
            self._lost_reported = lost
            self._loss_warn_until = wall + 1.0
        diag.level, diag.message = self._health(out, wall)
        values = {
            "drive_mode": "optimal" if s.drive_mode == 1 else "normal",
            "direction": str(s.direction),
            "gear_demand": str(s.gear_demand),
            "engine_speed_demand_rad_s": f"{s.engine_speed_demand:.2f}",
            "pump_displacement_demand": f"{s.pump_displacement_demand:.3f}",
            "motor_displacement_demand": f"{s.motor_displacement_demand:.3f}",
            "pump_current_a_A": f"{out.pump_current_a:.3f}",
            "pump_current_b_A": f"{out.pump_current_b:.3f}",
            "motor_current_A": f"{out.motor_current:.3f}",
            "brake_torque_front_Nm": f"{out.brake_torque_front:.0f}",
            "brake_torque_rear_Nm": f"{out.brake_torque_rear:.0f}",
            "hold_brake_active": str(out.hold_brake_active),
            "park_brake_release": str(out.park_brake_release),
            "direction_change_pending": str(out.direction_change_pending),
            "supply_limited": str(s.supply_limited),
            "plant_state_stale": str(self._stale),
            "rejected_inputs": str(self.controller.rejected_inputs),
            "last_rejection": self._last_rejection,
            "operator_input_received": str(self._op_received),
            "operator_input_timeout": str(self._op_stale),
            "last_shift_event": self._last_shift_event,
            "control_ticks": str(self._ticks),
            "plant_resets": str(self.plant_resets),
            "sensor_fault": self._sensor_fault or "none",
            "sensor_fault_trips": str(self.controller.monitor.trips),
            # MachineState.active_faults texts that did not parse (not from a plant): ignored
            "fault_text_rejected": str(self.sensors.faults.rejected),
            "stroke_fault": self._stroke_fault or "none",
            "stroke_fault_trips": str(self.controller.stroke.trips),
            "active_faults": (self._state.active_faults if self._state is not None else "")
            or "none",
        }
        for topic, g in self.gaps.items():
            values[f"{topic}_received"] = str(g.received)
            values[f"{topic}_lost"] = str(g.lost)
        diag.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = stamp
        arr.status = [diag]
        self._pub_diag.publish(arr)


def main(args: list[str] | None = None) -> int:
    """Entry point ``controller_node``: a bad parameter is one line on stderr, exit code 2."""
    return run_node(NODE_NAME, ControllerNode, args, help_text=lambda: SCHEMA.help_text(USAGE))


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["ControllerNode", "feedback_from_msg", "main", "operator_from_msg"]
