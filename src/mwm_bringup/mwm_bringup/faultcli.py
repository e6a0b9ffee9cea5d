"""`mwm-fault`: inject and clear faults in a running plant, and list the fault catalogue.

    mwm-fault list                                   the catalogue (targets, modes, VALUE)
    mwm-fault inject 'engine_speed.not_available;edc_a.open' [--duration 2]
    mwm-fault clear 'edc_a.open'                     by TARGET.MODE; `mwm-fault clear` clears all
    mwm-fault status                                 the faults active in the plant now

It calls plant_node's ``~/inject_fault`` service (mwm_interfaces/srv/InjectFault) of the plant
in ``--namespace`` (default: none), on the ROS_DOMAIN_ID of the environment; the same as
``ros2 service call /plant_node/inject_fault mwm_interfaces/srv/InjectFault "{faults: '...'}"``
under a stock ROS 2, for machines without ros2cli. The fault text is checked here first (one
line naming what is allowed, exit 2); a refusal by the plant prints its message, exit 1; no
plant answering within ``--timeout`` s: exit 1. ``status`` reads ``active_faults`` of the
next ``machine_state`` (the scenario's and the runtime faults).
"""

from __future__ import annotations

import sys
from typing import Any

from mwm_common.cli import ArgumentParser, run_tool
from mwm_common.faults import FaultError, markdown_table, parse_faults

from .graph import namespace_problem

SERVICE = "plant_node/inject_fault"


def _call(namespace: str, faults: str, clear: bool, duration: float, timeout: float) -> Any:
    import rclpy
    from rclpy.node import Node

    from mwm_interfaces.srv import InjectFault

    rclpy.init()
    try:
        node = Node("mwm_fault", namespace=namespace or "/")
        cli = node.create_client(InjectFault, SERVICE)
        name = node.resolve_service_name(SERVICE)
        if not cli.wait_for_service(timeout_sec=timeout):
            print(f"mwm-fault: no plant answers on {name} within {timeout:g} s", file=sys.stderr)
            return None
        req = InjectFault.Request(faults=faults, clear=clear, duration=float(duration))
        fut = cli.call_async(req)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
        if not fut.done():
            print(f"mwm-fault: {name} did not answer within {timeout:g} s", file=sys.stderr)
            return None
        return fut.result()
    finally:
        rclpy.try_shutdown()


def _status(namespace: str, timeout: float) -> str | None:
    import rclpy
    from rclpy.node import Node

    from mwm_interfaces.msg import MachineState

    rclpy.init()
    try:
        node = Node("mwm_fault", namespace=namespace or "/")
        got: list[str] = []
        sub = node.create_subscription(
            MachineState, "machine_state", lambda m: got.append(m.active_faults), 10
        )
        end = node.get_clock().now().nanoseconds + int(timeout * 1e9)
        while not got and node.get_clock().now().nanoseconds < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not got:
            print(f"mwm-fault: no {sub.topic_name} within {timeout:g} s", file=sys.stderr)
            return None
        return got[0]
    finally:
        rclpy.try_shutdown()


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(
        prog="mwm-fault",
        description="Inject or clear faults in a running plant_node; list the fault catalogue.",
    )
    ap.add_argument(
        "action",
        choices=["inject", "clear", "status", "list"],
        help="inject or clear FAULTS (clear without FAULTS: all), status: the active faults, "
        "list: the catalogue",
    )
    ap.add_argument(
        "faults",
        nargs="?",
        default="",
        metavar="FAULTS",
        help="TARGET.MODE[=VALUE], several joined with ';' (mwm-fault list)",
    )
    ap.add_argument(
        "--duration",
        type=float,
        default=0.0,
        metavar="S",
        help="inject for S s of machine time, then clear (default 0: until cleared)",
    )
    ap.add_argument("--namespace", default="", metavar="NS", help="the plant's namespace, e.g. /m2")
    ap.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds to wait for the plant to answer (default 10)",
    )
    a = ap.parse_args(argv)
    if a.action == "list":
        print(markdown_table())
        return 0
    if a.action == "inject" and not a.faults.strip():
        print("mwm-fault: inject needs FAULTS, e.g. 'edc_a.open' (mwm-fault list)", file=sys.stderr)
        return 2
    if a.duration < 0:
        print(f"mwm-fault: --duration must be >= 0, got {a.duration:g}", file=sys.stderr)
        return 2
    if a.timeout <= 0:
        print(f"mwm-fault: --timeout must be > 0 s, got {a.timeout:g}", file=sys.stderr)
        return 2
    problem = namespace_problem(a.namespace, "--namespace")
    if problem:
        print(f"mwm-fault: {problem}", file=sys.stderr)
        return 2
    try:
        parse_faults(a.faults)
    except FaultError as exc:
        print(f"mwm-fault: {exc}", file=sys.stderr)
        return 2
    if a.action == "status":
        active = _status(a.namespace, a.timeout)
        if active is None:
            return 1
        print(f"active faults: {active or '(none)'}")
        return 0
    resp = _call(a.namespace, a.faults, a.action == "clear", a.duration, a.timeout)
    if resp is None:
        return 1
    if not resp.accepted:
        print(f"mwm-fault: refused: {resp.message}", file=sys.stderr)
        return 1
    print(f"active runtime faults: {resp.active_faults or '(none)'}")
    return 0


if __name__ == "__main__":
    sys.exit(run_tool("mwm-fault", main))
