"""ROS 2 node shell around the scenario driver (:class:`mwm_cycles.cycles.operator.ScenarioDriver`):
drives a working cycle live, the same operator and scenario code as ``mwm-sim run``.

Topics (relative names: ``--ros-args -r __ns:=/machine2`` drives a second machine):
  subscribes machine_state     mwm_interfaces/MachineState (reliable)
  publishes  work_environment  mwm_interfaces/WorkEnvironment (reliable)
             operator_input    mwm_interfaces/OperatorInput (reliable)

Parameters:
  scenario       name of a shipped scenario or a path (default mode_b)
  drive_mode     normal | optimal, overrides the scenario's ('' = the scenario's)
  scenario_set   scenario parameters, "rpm=1800,other=2" ('' = none)
  lockstep       deterministic sim-time mode (default false)
  rate_hz        publication rate in real-time mode (default 100)
  summary_file   when set, the run's summary JSON is written there at the end
  final_hold_s   how long the final neutral + brake input is given at the end (default 0.5)

Lockstep: for every machine_state stamped t_k the node publishes work_environment stamped t_k
first, then operator_input stamped t_k, both computed from that state only. A state with the
stamp of the last one (the plant asking again) is answered with the same two messages.
Real time: the driver steps on each new machine state (machine time ``sim_time``) and both
messages go out at ``rate_hz`` from the latest step.

At the end of the scenario the node gives the final input (neutral, lever released, brake pedal
down) for ``final_hold_s`` (machine time), writes the summary, logs it and exits: code 0 when
the cycle was completed, 1 when it failed (engine stall, time limit), 2 on a bad parameter or
scenario file.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from mwm_cycles.cycles.metrics import summarize
from mwm_cycles.cycles.operator import (
    DriverStep,
    EnvironmentData,
    OperatorInputData,
    ScenarioDriver,
)
from mwm_cycles.cycles.runner import Recorder, stamp_seconds
from mwm_cycles.cycles.scenario import ScenarioError, load_scenario, parse_set
from mwm_interfaces.msg import MachineState, OperatorInput, WorkEnvironment

NODE_NAME = "driver_node"


def msg_to_dict(msg: Any) -> dict[str, Any]:
    """A ROS message as a dict of its fields (nested messages as dicts, header dropped)."""
    out: dict[str, Any] = {}
    for name in msg.get_fields_and_field_types():
        if name == "header":
            continue
        v = getattr(msg, name)
        out[name] = msg_to_dict(v) if hasattr(v, "get_fields_and_field_types") else v
    return out


def state_from_msg(msg: MachineState) -> dict[str, Any]:
    """MachineState -> the dict ``Plant.state()`` gives (same names, Python types)."""
    st = msg_to_dict(msg)
    for k in ("gear", "gear_target"):
        st[k] = int(st[k])
    return st


def fill_operator(msg: OperatorInput, op: OperatorInputData) -> OperatorInput:
    msg.drive_mode = int(op.drive_mode)
    msg.work_mode = bool(op.work_mode)
    msg.direction = int(op.direction)
    msg.accelerator_pedal = float(op.accelerator_pedal)
    msg.joystick = float(op.joystick)
    msg.brake_pedal = float(op.brake_pedal)
    msg.gear_up = bool(op.gear_up)
    msg.gear_down = bool(op.gear_down)
    msg.diff_lock = bool(op.diff_lock)
    return msg


def fill_environment(msg: WorkEnvironment, env: EnvironmentData) -> WorkEnvironment:
    msg.slope = float(env.slope)
    msg.surface = str(env.surface)
    msg.rolling_resistance = float(env.rolling_resistance)
    msg.loading_force = float(env.loading_force)
    msg.payload_mass = float(env.payload_mass)
    return msg


class DriverNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.declare_parameter("scenario", "mode_b")
        self.declare_parameter("drive_mode", "")
        self.declare_parameter("scenario_set", "")
        self.declare_parameter("lockstep", False)
        self.declare_parameter("rate_hz", 100.0)
        self.declare_parameter("summary_file", "")
        self.declare_parameter("final_hold_s", 0.5)
        g = self.get_parameter
        name = str(g("scenario").value)
        mode = str(g("drive_mode").value) or None
        sets = [s for s in str(g("scenario_set").value).split(",") if s.strip()]
        self.scenario = load_scenario(name, parse_set(sets) if sets else None).with_drive_mode(mode)
        self.lockstep = bool(g("lockstep").value)
        self.rate_hz = float(g("rate_hz").value)
        if not 1.0 <= self.rate_hz <= 1000.0:
            raise ValueError(f"rate_hz = {self.rate_hz} out of range [1, 1000]")
        self.summary_file = str(g("summary_file").value)
        self.final_hold_s = float(g("final_hold_s").value)
        if not 0.0 <= self.final_hold_s <= 60.0:
            raise ValueError(f"final_hold_s = {self.final_hold_s} out of range [0, 60]")

        self.driver = ScenarioDriver(
            self.scenario, dt=1.0 / self.rate_hz if not self.lockstep else 0.01
        )
        self.rec = Recorder()
        self.first: dict[str, Any] | None = None
        self.last: dict[str, Any] | None = None
        self.last_stamp: Any = None
        self.last_key: int | None = None  # ns of the last state stepped
        self.step: DriverStep | None = None
        self.done_t: float | None = None
        self.end_state: dict[str, Any] | None = None
        self.finished = False
        self.exit_code = 0
        self.states = 0

        qos = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
        self.pub_env = self.create_publisher(WorkEnvironment, "work_environment", qos)
        self.pub_op = self.create_publisher(OperatorInput, "operator_input", qos)
        self.sub = self.create_subscription(MachineState, "machine_state", self._on_state, qos)
        self.msg_env = WorkEnvironment()
        self.msg_op = OperatorInput()
        if not self.lockstep:
            self.create_timer(1.0 / self.rate_hz, self._publish_latest)
        self.get_logger().info(
            f"driver_node ready: scenario {self.scenario.name} ({self.scenario.drive_mode} mode, "
            f"{len(self.scenario.segments)} segments), "
            f"{'lockstep' if self.lockstep else f'real time {self.rate_hz:g} Hz'}"
        )

    # -- states ---------------------------------------------------------------------------------

    def _on_state(self, msg: MachineState) -> None:
        if self.finished:
            return
        if self.lockstep:
            key = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            t = stamp_seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        else:
            t = float(msg.sim_time)
            key = round(t * 1e9)
        if key == self.last_key:
            if self.lockstep:
                self._publish(msg.header.stamp)  # the plant asks again: same answer
            return
        if self.last_key is not None and key < self.last_key:
            self.get_logger().warning("machine time went backwards (plant reset?): ignored")
            return
        self.last_key = key
        self.states += 1
        st = state_from_msg(msg)
        if self.first is None:
            self.first = st
        if self.done_t is None:
            step = self.driver.step(t, st)
            if step.done:
                self.done_t = t
                self.end_state = st
                self.rec.add(st, step, None)
                self.get_logger().info(
                    f"scenario {self.scenario.name} {self.driver.status} at t = {step.t:.2f} s"
                )
            else:
                self.rec.add(st, step, None)
            self.step = step
        else:
            self.step = self.driver.step(t, st)  # done: the final input
            if t - self.done_t >= self.final_hold_s - 1e-9:
                self._finish()
        self.last = st
        self.last_stamp = msg.header.stamp
        if self.lockstep:
            self._publish(msg.header.stamp)

    def _publish(self, stamp: Any) -> None:
        if self.step is None:
            return
        env = fill_environment(self.msg_env, self.step.env)
        env.header.stamp = stamp
        self.pub_env.publish(env)
        op = fill_operator(self.msg_op, self.step.op)
        op.header.stamp = stamp
        self.pub_op.publish(op)

    def _publish_latest(self) -> None:
        if self.finished or self.step is None:
            return
        self._publish(self.get_clock().now().to_msg())
        if self.done_t is not None and self.last is not None:
            # real time: hold the final input for final_hold_s of wall time as well
            if not hasattr(self, "_wall_done"):
                self._wall_done = time.monotonic()
            if time.monotonic() - self._wall_done >= self.final_hold_s:
                self._finish()

    # -- the end --------------------------------------------------------------------------------

    def summary(self) -> dict[str, Any]:
        assert self.first is not None and self.end_state is not None
        s = summarize(
            self.scenario,
            self.driver.status,
            self.first,
            self.end_state,
            self.rec.columns,
            self.driver.stops,
        )
        s["live"] = {"lockstep": self.lockstep, "states": self.states}
        return s

    def _finish(self) -> None:
        if self.finished:
            return
        self.finished = True
        s = self.summary()
        text = json.dumps(_clean(s), indent=2)
        if self.summary_file:
            path = Path(self.summary_file)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text + "\n", encoding="utf-8")
        self.get_logger().info(
            f"summary: fuel {s['fuel_l']:.4f} l, time {s['cycle_time_s']:.2f} s, "
            f"distance {s['distance_m']:.2f} m, status {s['status']}"
            + (f" (written to {self.summary_file})" if self.summary_file else "")
        )
        self.exit_code = 0 if s["completed"] else 1


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node: DriverNode | None = None
    code = 0
    try:
        node = DriverNode()
        while rclpy.ok() and not node.finished:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.finished:
            # let the last messages go out before the node goes away
            end = time.monotonic() + 0.2
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            code = node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130 if node is None or not node.finished else node.exit_code
    except (ScenarioError, FileNotFoundError, ValueError) as exc:
        print(f"driver_node: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
