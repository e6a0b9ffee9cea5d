"""An rclpy node inside the test process, on its own context and ROS_DOMAIN_ID.

    with RosProbe(domain_id, ns="/m1") as probe:
        probe.wait_for(lambda: probe.states, timeout=20)
        probe.publish_command(pump_current_a=0.6)
        probe.spin_for(1.0, every=0.01, action=lambda: probe.publish_command(...))

It records MachineState, DiagnosticArray and ActuatorCommand messages of its namespace.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from mwm_interfaces.msg import ActuatorCommand, MachineState, OperatorInput, WorkEnvironment

RELIABLE = QoSProfile(depth=200, reliability=QoSReliabilityPolicy.RELIABLE)


def diag_values(arr: DiagnosticArray, name_part: str = "") -> dict[str, str]:
    for st in arr.status:
        if name_part in st.name:
            out = {kv.key: kv.value for kv in st.values}
            out["_message"] = st.message
            out["_level"] = str(st.level[0] if isinstance(st.level, bytes) else st.level)
            return out
    return {}


class RosProbe:
    def __init__(self, domain_id: int, ns: str = "", name: str = "probe") -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node(name, namespace=ns or "/", context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.states: list[MachineState] = []
        self.diags: list[DiagnosticArray] = []
        self.commands: list[ActuatorCommand] = []
        n = self.node
        n.create_subscription(MachineState, "machine_state", self.states.append, RELIABLE)
        n.create_subscription(DiagnosticArray, "diagnostics", self.diags.append, 50)
        n.create_subscription(ActuatorCommand, "actuator_command", self.commands.append, RELIABLE)
        self.pub_cmd = n.create_publisher(ActuatorCommand, "actuator_command", RELIABLE)
        self.pub_env = n.create_publisher(WorkEnvironment, "work_environment", RELIABLE)
        self.pub_op = n.create_publisher(OperatorInput, "operator_input", RELIABLE)

    def __enter__(self) -> RosProbe:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.ctx)

    def spin_for(
        self, seconds: float, every: float = 0.01, action: Callable[[], Any] | None = None
    ) -> None:
        end = time.monotonic() + seconds
        nxt = time.monotonic()
        while time.monotonic() < end:
            if action is not None and time.monotonic() >= nxt:
                action()
                nxt += every
            self.executor.spin_once(timeout_sec=min(every, max(0.0, nxt - time.monotonic())))

    def wait_for(
        self,
        cond: Callable[[], Any],
        timeout: float = 30.0,
        action: Callable[[], Any] | None = None,
        every: float = 0.01,
    ) -> None:
        spin_until([self], cond, timeout, action, every, spin_s=every)

    def command(self, **fields: Any) -> ActuatorCommand:
        msg = ActuatorCommand()
        for k, v in fields.items():
            setattr(msg, k, v)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        return msg

    def publish_command(self, **fields: Any) -> None:
        self.pub_cmd.publish(self.command(**fields))

    def operator_sender(self, op: OperatorInput) -> Callable[[], None]:
        """A function that publishes ``op`` stamped now (an ``action`` of `wait_for`)."""

        def send() -> None:
            op.header.stamp = self.node.get_clock().now().to_msg()
            self.pub_op.publish(op)

        return send

    def set_params(self, node: str, values: dict[str, Any], timeout: float = 10.0) -> list[Any]:
        """ros2 param set for node (relative to the probe's namespace); returns the results."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        cli = self.node.create_client(SetParameters, f"{node}/set_parameters")
        if not cli.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{node}/set_parameters not available")
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        fut = cli.call_async(req)
        self.executor.spin_until_future_complete(fut, timeout_sec=timeout)
        res = fut.result()
        if res is None:
            raise TimeoutError("no answer from set_parameters")
        return list(res.results)

    def diags_saying(self, name_part: str, text: str) -> list[dict[str, str]]:
        """Every report so far (oldest first) of the status named ``name_part`` whose message
        contains ``text``."""
        found = (diag_values(arr, name_part) for arr in self.diags)
        return [d for d in found if d and text in d["_message"]]

    def last_diag(self, name_part: str = "plant") -> dict[str, str]:
        for arr in reversed(self.diags):
            d = diag_values(arr, name_part)
            if d:
                return d
        return {}


def spin_until(
    probes: list[RosProbe],
    cond: Callable[[], Any],
    timeout: float = 30.0,
    action: Callable[[], Any] | None = None,
    every: float = 0.01,
    spin_s: float = 0.002,
) -> None:
    """Spin every probe (``spin_s`` each) until ``cond()``; ``action()`` every ``every`` s;
    TimeoutError after ``timeout`` s."""
    end = time.monotonic() + timeout
    nxt = time.monotonic()
    while not cond():
        if time.monotonic() > end:
            raise TimeoutError(f"condition not met within {timeout} s")
        if action is not None and time.monotonic() >= nxt:
            action()
            nxt += every
        for p in probes:
            p.executor.spin_once(timeout_sec=spin_s)
