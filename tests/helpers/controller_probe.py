"""Test driver of the HST controller node (tests/test_controller_node.py).

Plays plant and operator for a running ``controller_node``: publishes ``operator_input`` and
``machine_state`` under the namespace given by ``--ns``, listens to ``actuator_command``,
``controller_status`` and ``diagnostics``, and goes through fixed phases. After each phase it
prints one line ``RESULT {json}`` with what it observed; ``DONE`` at the end.

Phases:
  prestate   no MachineState yet (operator asks for full drive): outputs must be safe
  drive      MachineState at 100 Hz (1600 rpm, 1 m/s, gear 1), operator forward, pedal 1
  drive2000  the same at 2000 rpm (secondary regulation)
  nan        operator input with a NaN pedal (rejected, output unchanged)
  param_bad  set brake.inching_end = 2.0 (must be rejected)
  param_ok   set normal.n_ps_rpm = 1500 (an integer: accepted), outputs follow
  stale      MachineState stops: time until the outputs are safe
  op_lost    MachineState again (standing), no OperatorInput for 1.5 s (operator timeout)
  op_back    OperatorInput again
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node

from mwm_common.ros_messages import msg_to_dict
from mwm_interfaces.msg import ActuatorCommand, ControllerStatus, MachineState, OperatorInput

RPM = 2.0 * math.pi / 60.0


class Probe(Node):
    def __init__(self, ns: str) -> None:
        super().__init__("controller_probe", namespace=ns)
        self.pub_op = self.create_publisher(OperatorInput, "operator_input", 10)
        self.pub_state = self.create_publisher(MachineState, "machine_state", 10)
        self.cmds: list[tuple[float, ActuatorCommand]] = []
        self.status: ControllerStatus | None = None
        self.diag: DiagnosticArray | None = None
        self.create_subscription(ActuatorCommand, "actuator_command", self._on_cmd, 50)
        self.create_subscription(ControllerStatus, "controller_status", self._on_status, 10)
        self.create_subscription(DiagnosticArray, "diagnostics", self._on_diag, 10)
        self.param_client = self.create_client(SetParameters, "controller_node/set_parameters")

    def _on_cmd(self, msg: ActuatorCommand) -> None:
        self.cmds.append((time.monotonic(), msg))

    def _on_status(self, msg: ControllerStatus) -> None:
        self.status = msg

    def _on_diag(self, msg: DiagnosticArray) -> None:
        self.diag = msg

    def spin_for(
        self,
        seconds: float,
        state: MachineState | None,
        op: OperatorInput | None,
        op_every: int = 5,
    ) -> None:
        """Spin, publishing state at ~100 Hz and the operator input every ``op_every`` ticks."""
        end = time.monotonic() + seconds
        k = 0
        while time.monotonic() < end:
            if state is not None:
                self.pub_state.publish(state)
            if op is not None and k % op_every == 0:
                self.pub_op.publish(op)
            k += 1
            rclpy.spin_once(self, timeout_sec=0.0)
            t_next = time.monotonic() + 0.01
            while time.monotonic() < t_next:
                rclpy.spin_once(self, timeout_sec=max(0.0, t_next - time.monotonic()))

    def set_param(self, name: str, value: Any) -> dict[str, Any]:
        pv = ParameterValue()
        if isinstance(value, int):
            pv.type = ParameterType.PARAMETER_INTEGER
            pv.integer_value = value
        else:
            pv.type = ParameterType.PARAMETER_DOUBLE
            pv.double_value = float(value)
        req = SetParameters.Request()
        req.parameters = [ParameterMsg(name=name, value=pv)]
        future = self.param_client.call_async(req)
        rclpy.spin_until_future_complete(self, future, timeout_sec=10.0)
        res = future.result()
        if res is None:
            return {"successful": False, "reason": "no reply"}
        r = res.results[0]
        return {"successful": bool(r.successful), "reason": r.reason}


def cmd_dict(msg: ActuatorCommand | None) -> dict[str, Any] | None:
    return None if msg is None else msg_to_dict(msg, stamp=False)


def diag_dict(arr: DiagnosticArray | None) -> dict[str, Any] | None:
    if arr is None or not arr.status:
        return None
    s = arr.status[0]
    level = s.level if isinstance(s.level, int) else int.from_bytes(s.level, "little")
    return {
        "level": level,
        "message": s.message,
        "name": s.name,
        "values": {kv.key: kv.value for kv in s.values},
    }


def status_dict(s: ControllerStatus | None) -> dict[str, Any] | None:
    return None if s is None else msg_to_dict(s, stamp=False)


def make_state(rpm: float, v: float, gear: int) -> MachineState:
    st = MachineState()
    st.engine_speed = rpm * RPM
    st.velocity = v
    st.gear = gear
    st.gear_target = gear
    # the stroke the law commands (the controller's stroke monitor compares): full stroke driving
    # (1600 and 2000 rpm), neutral at idle; the motor at maximum (at or above any command)
    st.pump_displacement_ratio = 1.0 if rpm > 850.0 else 0.0
    st.motor_displacement_ratio = 1.0
    return st


def report(phase: str, probe: Probe, **extra: Any) -> None:
    last = probe.cmds[-1][1] if probe.cmds else None
    out = {
        "phase": phase,
        "cmd": cmd_dict(last),
        "status": status_dict(probe.status),
        "diag": diag_dict(probe.diag),
        "n_cmds": len(probe.cmds),
    }
    out.update(extra)
    print("RESULT " + json.dumps(out), flush=True)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/")
    args = ap.parse_args()
    rclpy.init()
    probe = Probe(args.ns)

    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        rclpy.spin_once(probe, timeout_sec=0.05)
        if (
            probe.pub_op.get_subscription_count() > 0
            and probe.pub_state.get_subscription_count() > 0
            and probe.cmds
            and probe.param_client.service_is_ready()
        ):
            break
    else:
        print("NOT MATCHED", flush=True)
        return 1
    print("MATCHED", flush=True)

    op = OperatorInput()
    op.drive_mode = 0
    op.direction = 1
    op.accelerator_pedal = 1.0

    probe.spin_for(0.5, None, op)
    report("prestate", probe)

    probe.spin_for(1.0, make_state(1600.0, 1.0, 1), op)
    report("drive", probe)

    probe.spin_for(1.0, make_state(2000.0, 1.0, 1), op)
    report("drive2000", probe)

    bad = OperatorInput()
    bad.drive_mode = 0
    bad.direction = 1
    bad.accelerator_pedal = float("nan")
    probe.spin_for(0.5, make_state(2000.0, 1.0, 1), bad, op_every=10)
    report("nan", probe)

    res_bad = probe.set_param("brake.inching_end", 2.0)
    probe.spin_for(0.3, make_state(1600.0, 1.0, 1), op)
    report("param_bad", probe, result=res_bad)

    res_ok = probe.set_param("normal.n_ps_rpm", 1500)
    probe.spin_for(0.5, make_state(1600.0, 1.0, 1), op)
    report("param_ok", probe, result=res_ok)

    t_stop = time.monotonic()
    probe.cmds.clear()
    probe.spin_for(1.0, None, op)
    t_safe = None
    for t, c in probe.cmds:
        if c.pump_current_a == 0.0 and c.pump_current_b == 0.0 and c.motor_current == 0.0:
            t_safe = t
            break
    report("stale", probe, safe_after=None if t_safe is None else t_safe - t_stop)

    probe.spin_for(1.5, make_state(850.0, 0.0, 1), None)  # the cab goes silent (timeout 1 s)
    report("op_lost", probe)
    probe.spin_for(0.5, make_state(850.0, 0.0, 1), op)
    report("op_back", probe)

    print("DONE", flush=True)
    probe.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
