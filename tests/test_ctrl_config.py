"""Configuration errors of controller_node and driver_node, started as processes: one line on
stderr naming the key and what is allowed, exit code 2, no traceback; an integer given for a
float parameter is accepted and the parameter stays a float."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph

CTL = ("mwm_hst_controller", "controller_node")
DRV = ("mwm_cycles", "driver_node")

BAD_YAML = "{node}:\n  ros__parameters:\n    rate_hz: [1\n"

CASES = [
    # (node, ros args, the parts the one line must contain)
    (CTL, ["-p", "rate_hz:=0.0"], ["'rate_hz'", "0.0", "[1.0, 1000.0]"]),
    (CTL, ["-p", "rate_hz:=fast"], ["'rate_hz'", "'fast'", "[1.0, 1000.0]"]),
    (CTL, ["-p", "state_timeout_s:=-1.0"], ["'state_timeout_s'", "-1.0", "[0.001, 60.0]"]),
    (CTL, ["-p", "operator_timeout_s:=-1.0"], ["'operator_timeout_s'", "[0.0, 60.0]"]),
    (CTL, ["-p", "lockstp:=true"], ["unknown parameter 'lockstp'", "did you mean 'lockstep'"]),
    (CTL, ["--params-file", "{yaml}"], ["params file", "line 3"]),
    (CTL, ["-p", "params_file:={yaml}"], ["params_file", "bad.yaml", "not valid YAML", "line 3"]),
    (CTL, ["-p", "params_file:=/nonexistent/c.yaml"], ["params_file", "No such file"]),
    (DRV, ["-p", "rate_hz:=0.0"], ["rate_hz", "0.0", "[1, 1000]"]),
    (DRV, ["-p", "rate_hz:=fast"], ["rate_hz", "'fast'", "[1, 1000]"]),
    (DRV, ["-p", "stall_timeout_s:=-1.0"], ["stall_timeout_s", "-1.0", "[0, 3600]"]),
    (DRV, ["-p", "final_hold_s:=-0.5"], ["final_hold_s", "-0.5", "[0, 60]"]),
    (DRV, ["-p", "drive_mode:=fast"], ["drive_mode", "'fast'", "normal, optimal"]),
    (DRV, ["-p", "scenario:=mode_z"], ["scenario", "'mode_z'", "mode_b"]),
    (DRV, ["-p", "scenario_set:=rpm"], ["scenario_set", "NAME=VALUE", "'rpm'"]),
    (DRV, ["-p", "scenario:=mode_a", "-p", "scenario_set:=rpmx=3"], ["scenario", "'rpmx'", "rpm"]),
    (DRV, ["-p", "scenaro:=mode_a"], ["unknown parameter 'scenaro'", "did you mean 'scenario'"]),
    (DRV, ["--params-file", "{yaml}"], ["params file", "line 3"]),
    (DRV, ["-p", "summary_file:=/proc/no/summary.json"], ["summary_file", "/proc/no"]),
]


@pytest.mark.parametrize(("node", "args", "parts"), CASES)
def test_bad_configuration_one_line_exit_2(
    workspace: Workspace,
    ros_env: dict[str, str],
    tmp_path: Path,
    node: tuple[str, str],
    args: list[str],
    parts: list[str],
) -> None:
    yaml = tmp_path / "bad.yaml"
    yaml.write_text(BAD_YAML.format(node=node[1]))
    exe = str(workspace.executable(*node))
    argv = [exe, "--ros-args", *[a.format(yaml=yaml) for a in args]]
    res = subprocess.run(argv, env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stdout + res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    ours = [ln for ln in res.stderr.splitlines() if ln.startswith(f"{node[1]}: ")]
    assert len(ours) == 1, res.stderr
    for part in parts:
        assert part in ours[0], ours[0]
    assert "ready" not in res.stdout + res.stderr  # refused before it started


def _parameter(ros_env: dict[str, str], node: str, name: str) -> tuple[int, float]:
    """(type, value) of a double parameter of a running node, via its get_parameters service."""
    import rclpy
    from rcl_interfaces.srv import GetParameters
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        n = Node("param_probe", namespace="/cfg", context=ctx)
        cli = n.create_client(GetParameters, f"{node}/get_parameters")
        assert cli.wait_for_service(timeout_sec=20.0)
        fut = cli.call_async(GetParameters.Request(names=[name]))
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(n)
        ex.spin_until_future_complete(fut, timeout_sec=20.0)
        assert fut.result() is not None
        v = fut.result().values[0]
        n.destroy_node()
        return int(v.type), float(v.double_value)
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("node", [CTL, DRV])
def test_integer_for_float_parameter_keeps_float(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str], node: tuple[str, str]
) -> None:
    from rcl_interfaces.msg import ParameterType

    proc = spawn_node(procs, workspace, *node, "/cfg", {"rate_hz": 50})
    assert proc.running
    kind, value = _parameter(ros_env, node[1], "rate_hz")
    assert kind == ParameterType.PARAMETER_DOUBLE
    assert value == 50.0


BRIDGE = ("mwm_can_bridge", "can_bridge_node")


@pytest.mark.parametrize(
    ("node", "line_parts"),
    [
        (CTL, ["engine.n_idl_rpm", "= 850.0", "[1/min]", "a number in [300, 3000]"]),
        (CTL, ["lockstep ", "= false", "(read-only)"]),
        (BRIDGE, ["idle_speed", "= 89.0117918517108", "[rad/s]"]),
        (BRIDGE, ["bitrate", "= 250000", "[bit/s]", "a whole number in [10000, 1e+06]"]),
    ],
)
def test_help_lists_the_parameters_and_exits_0(
    workspace: Workspace, ros_env: dict[str, str], node: tuple[str, str], line_parts: list[str]
) -> None:
    exe = str(workspace.executable(*node))
    res = subprocess.run([exe, "--help"], env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith(f"usage: ros2 run {node[0]} {node[1]}")
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith(f"  {line_parts[0]}")]
    assert len(lines) == 1, res.stdout
    for part in line_parts[1:]:
        assert part in lines[0], lines[0]
    assert "ready" not in res.stdout + res.stderr and "J1939 bridge on" not in res.stdout


def _describe(ros_env: dict[str, str], node: str) -> dict[str, Any]:
    """name -> ParameterDescriptor of every parameter of a running node (ros2 param describe)."""
    import rclpy
    from rcl_interfaces.srv import DescribeParameters, ListParameters
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        n = Node("describe_probe", namespace="/cfg", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(n)

        def call(srv: Any, name: str, req: Any) -> Any:
            cli = n.create_client(srv, f"{node}/{name}")
            assert cli.wait_for_service(timeout_sec=20.0)
            fut = cli.call_async(req)
            ex.spin_until_future_complete(fut, timeout_sec=20.0)
            assert fut.result() is not None
            return fut.result()

        names = list(call(ListParameters, "list_parameters", ListParameters.Request()).result.names)
        descs = call(
            DescribeParameters, "describe_parameters", DescribeParameters.Request(names=names)
        )
        n.destroy_node()
        return {d.name: d for d in descs.descriptors}
    finally:
        rclpy.try_shutdown(context=ctx)


def test_describe_shows_ranges_and_read_only_flags(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    from rcl_interfaces.msg import ParameterType

    spawn_node(procs, workspace, *CTL, "/cfg")
    d = _describe(ros_env, "controller_node")
    ours = {
        k: v for k, v in d.items() if k not in ("use_sim_time", "start_type_description_service")
    }
    doubles = [v for v in ours.values() if v.type == ParameterType.PARAMETER_DOUBLE]
    from mwm_hst_controller.control.params import SCHEMA

    # every parameter of the schema is declared, no other (55 with the 6 stroke.* ones)
    assert set(ours) == {p.key for p in SCHEMA} and len(ours) == 55 and len(doubles) == 52
    assert all(len(v.floating_point_range) == 1 for v in doubles)
    r = d["rate_hz"].floating_point_range[0]
    assert (r.from_value, r.to_value) == (1.0, 1000.0)
    assert {k for k, v in ours.items() if v.read_only} == {
        "params_file",
        "lockstep",
        "lockstep_wait_operator",
    }
    assert "[1/min]" in d["engine.n_idl_rpm"].description
