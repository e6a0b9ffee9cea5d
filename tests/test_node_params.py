"""plant_node, driver_node and recorder_node declare their parameter schemas as a ROS user
expects, checked on the real nodes as processes: an integer given for a double is accepted and
the parameter stays a double (read back through the node's get_parameters service), ranges and
read-only flags are in the descriptors (``~/describe_parameters``), and ``--help`` prints every
parameter and exits 0 without starting the node."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

from mwm_bringup.recorder_params import SCHEMA as RECORDER
from mwm_cycles.driver_params import SCHEMA as DRIVER
from mwm_plant.node_params import SCHEMA as PLANT
from mwm_plant.physics.surfaces import TERRAINS

pytestmark = pytest.mark.ros_graph

NS = "/np"


class ParamClient:
    """get_parameters / describe_parameters of a node, through its services (no ros2cli)."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node("param_client", namespace=NS, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def _call(self, srv_type: Any, name: str, request: Any) -> Any:
        cli = self.node.create_client(srv_type, name)
        assert cli.wait_for_service(timeout_sec=30.0), name
        fut = cli.call_async(request)
        self.executor.spin_until_future_complete(fut, timeout_sec=30.0)
        assert fut.result() is not None, name
        return fut.result()

    def get(self, node: str, names: list[str]) -> list[Any]:
        from rcl_interfaces.srv import GetParameters

        req = GetParameters.Request(names=names)
        return list(self._call(GetParameters, f"{node}/get_parameters", req).values)

    def describe(self, node: str, names: list[str]) -> list[Any]:
        from rcl_interfaces.srv import DescribeParameters

        req = DescribeParameters.Request(names=names)
        return list(self._call(DescribeParameters, f"{node}/describe_parameters", req).descriptors)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def client(ros_env: dict[str, str]) -> Iterator[ParamClient]:
    c = ParamClient(int(ros_env["ROS_DOMAIN_ID"]))
    try:
        yield c
    finally:
        c.close()


def _double(client: ParamClient, node: str, name: str) -> float:
    from rcl_interfaces.msg import ParameterType

    (value,) = client.get(node, [name])
    assert value.type == ParameterType.PARAMETER_DOUBLE, (name, value)
    return float(value.double_value)


def _integers_stay_doubles(
    procs: ProcessGroup,
    ws: Workspace,
    client: ParamClient,
    package: str,
    node: str,
    integers: dict[str, int],
) -> None:
    """Start ``node`` with ``-p key:=<integer>`` for double parameters; each reads back as
    that double."""
    spawn_node(procs, ws, package, node, NS, integers)
    for key, value in integers.items():
        assert isinstance(value, int)
        assert _double(client, node, key) == float(value), key


def _range(client: ParamClient, node: str, name: str) -> tuple[float, float, bool]:
    (d,) = client.describe(node, [name])
    assert len(d.floating_point_range) == 1, (name, d)
    r = d.floating_point_range[0]
    return r.from_value, r.to_value, d.read_only


def test_plant_node(procs: ProcessGroup, workspace: Workspace, client: ParamClient) -> None:
    integers = {"rate_hz": 50, "engine.max_power_kw": 100, "environment.slope_rad": 0}
    _integers_stay_doubles(procs, workspace, client, "mwm_plant", "plant_node", integers)
    assert _range(client, "plant_node", "rate_hz") == (1.0, 1000.0, True)
    assert _range(client, "plant_node", "command_timeout_s") == (0.005, 60.0, True)
    assert _range(client, "plant_node", "engine.max_power_kw") == (5.0, 1000.0, False)
    assert _range(client, "plant_node", "sim.step_s") == (0.0001, 0.005, True)
    lockstep, params_file, surface, subs = client.describe(
        "plant_node",
        ["lockstep", "params_file", "environment.surface", "lockstep_min_subscribers"],
    )
    assert lockstep.read_only and params_file.read_only and subs.read_only
    assert not surface.read_only
    assert (subs.integer_range[0].from_value, subs.integer_range[0].to_value) == (0, 100)
    for name in TERRAINS:  # the allowed surfaces are listed
        assert name in surface.additional_constraints and name in surface.description
    assert "[kW]" in client.describe("plant_node", ["engine.max_power_kw"])[0].description


def test_driver_node(procs: ProcessGroup, workspace: Workspace, client: ParamClient) -> None:
    integers = {"rate_hz": 50, "final_hold_s": 1, "stall_timeout_s": 0}
    _integers_stay_doubles(procs, workspace, client, "mwm_cycles", "driver_node", integers)
    assert _range(client, "driver_node", "rate_hz") == (1.0, 1000.0, True)
    assert _range(client, "driver_node", "stall_timeout_s") == (0.0, 3600.0, True)
    (mode,) = client.describe("driver_node", ["drive_mode"])
    assert mode.read_only and "normal" in mode.additional_constraints
    assert "optimal" in mode.additional_constraints


def test_recorder_node(
    procs: ProcessGroup, workspace: Workspace, client: ParamClient, tmp_path: Path
) -> None:
    exe = str(workspace.executable("mwm_bringup", "recorder_node"))
    out = tmp_path / "bag"
    args = ["-r", f"__ns:={NS}", "-p", f"output:={out}", "-p", "flush_period_s:=1"]
    proc = procs.spawn([exe, "--ros-args", *args], name="recorder_node")
    proc.wait_for_line("recorder_node ready", timeout=60)
    assert _double(client, "recorder_node", "flush_period_s") == 1.0
    assert _range(client, "recorder_node", "flush_period_s") == (0.05, 1.0, True)
    output, topics = client.describe("recorder_node", ["output", "topics"])
    assert output.read_only and topics.read_only
    (value,) = client.get("recorder_node", ["topics"])
    from mwm_bringup.recorder_params import TOPICS

    # the default: every topic the recorder knows, in its table's order (the CAN bridge's dtc too)
    assert list(value.string_array_value) == list(TOPICS)
    assert {"machine_state", "actuator_command", "dtc", "diagnostics", "/clock"} <= set(TOPICS)


@pytest.mark.parametrize(
    ("package", "node", "keys"),
    [
        ("mwm_plant", "plant_node", PLANT.keys()),
        ("mwm_cycles", "driver_node", DRIVER.keys()),
        ("mwm_bringup", "recorder_node", RECORDER.keys()),
    ],
)
def test_help_lists_every_parameter_and_does_not_start(
    workspace: Workspace, ros_env: dict[str, str], package: str, node: str, keys: list[str]
) -> None:
    exe = str(workspace.executable(package, node))
    res = subprocess.run([exe, "--help"], env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""  # no log line: the node was not started
    assert "ready" not in res.stdout
    listed = {ln.split()[0] for ln in res.stdout.splitlines() if ln.startswith("  ")}
    assert listed == set(keys)
    assert len(keys) >= (90 if node == "plant_node" else 3)
