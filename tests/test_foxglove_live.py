"""`mwm-graph --real-time --scenario none --foxglove-port 0`: a protocol client (written from the
Foxglove WebSocket specification, tests/helpers/foxglove_ws.py) sees every topic of the graph
with its ros2msg schema, gets machine_state at the plant's 100 Hz, and drives the machine by
publishing operator_input; a channel on another topic is refused, a malformed message counted,
an out-of-range pedal rejected by the controller as any other operator input."""

from __future__ import annotations

import re
import socket
import sys
import time
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from helpers.foxglove_ws import FoxgloveClient
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace
from rclpy.serialization import deserialize_message, serialize_message

from mwm_foxglove.foxglove_node import find_msg
from mwm_foxglove.msgdef import message_definition
from mwm_interfaces.msg import ControllerStatus, MachineState, OperatorInput

pytestmark = pytest.mark.ros_graph
NS = "/fx"

# the topics of plant_node + controller_node (+ foxglove_node's publishers) and their types
GRAPH_TOPICS = {
    f"{NS}/machine_state": "mwm_interfaces/msg/MachineState",
    f"{NS}/actuator_command": "mwm_interfaces/msg/ActuatorCommand",
    f"{NS}/controller_status": "mwm_interfaces/msg/ControllerStatus",
    f"{NS}/operator_input": "mwm_interfaces/msg/OperatorInput",
    f"{NS}/work_environment": "mwm_interfaces/msg/WorkEnvironment",
    f"{NS}/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    f"{NS}/inject_fault": "std_msgs/msg/String",
    "/rosout": "rcl_interfaces/msg/Log",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
}


def decoded(c: FoxgloveClient, sub: int, cls: Any) -> list[Any]:
    with c._cond:  # noqa: SLF001 - a snapshot under the reader's lock
        frames = list(c.messages.get(sub, []))
    return [deserialize_message(f[2], cls) for f in frames]


def ros_topics(domain_id: int, expected: set[str]) -> dict[str, list[str]]:
    """The graph's topics and types as a node of another process sees them (once ``expected``
    are discovered)."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        node = rclpy.create_node("fx_topics_probe", context=ctx)
        end = time.monotonic() + 10
        while True:
            topics = dict(node.get_topic_names_and_types())
            if expected <= set(topics) or time.monotonic() > end:
                return topics
            time.sleep(0.1)  # DDS discovery has no event to wait on in rclpy
    finally:
        rclpy.shutdown(context=ctx)


def plant_samples(c: FoxgloveClient, sub: int) -> list[tuple[float, int]]:
    """(sim_time_s, states_published) of each plant diagnostics received."""
    out = []
    for arr in decoded(c, sub, DiagnosticArray):
        for s in arr.status:
            if s.name.endswith(": plant"):
                v = {kv.key: kv.value for kv in s.values}
                out.append((float(v["sim_time_s"]), int(v["states_published"])))
    return out


def fox_status(c: FoxgloveClient, sub: int) -> dict[str, str]:
    for arr in reversed(decoded(c, sub, DiagnosticArray)):
        for s in arr.status:
            if s.name.endswith(": foxglove server"):
                return {kv.key: kv.value for kv in s.values}
    return {}


@pytest.mark.timeout(60)
def test_foxglove_streams_the_graph_and_its_client_drives(
    procs: ProcessGroup, ros_env: dict[str, str]
) -> None:
    args = [sys.executable, "-m", "mwm_bringup.run", "--real-time", "--scenario", "none"]
    args += ["--namespace", NS, "--foxglove-port", "0", "--no-health"]
    graph = procs.spawn(args, env={**ros_env, "MWM_GRAPH_VERBOSE": "1"}, name="mwm-graph")
    line = graph.wait_for_line("foxglove_node ready", timeout=30)
    url = re.search(r"ws://127\.0\.0\.1:\d+", line)
    assert url is not None, line
    assert f"clients may publish on {NS}/operator_input, {NS}/work_environment" in line
    graph.wait_for_line("plant_node ready", timeout=30)
    graph.wait_for_line("controller_node ready", timeout=30)
    c = FoxgloveClient(url.group(0))
    try:
        c.wait(
            lambda: set(GRAPH_TOPICS) <= {ch["topic"] for ch in c.channels.values()},
            10,
            "every topic of the graph advertised",
        )
        assert c.subprotocol == "foxglove.sdk.v1"
        # and every topic the graph has, as an outside node sees it, with its type
        graph_topics = ros_topics(int(ros_env["ROS_DOMAIN_ID"]), set(GRAPH_TOPICS))
        c.wait(
            lambda: set(graph_topics) <= {ch["topic"] for ch in c.channels.values()},
            5,
            f"a channel for every topic of the graph: {sorted(graph_topics)}",
        )
        for topic, types in graph_topics.items():
            assert types == [c.channel(topic)["schemaName"]], topic
        for topic, typ in GRAPH_TOPICS.items():
            ch = c.channel(topic)
            assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == (
                "cdr",
                "ros2msg",
                typ,
            )
            assert ch["schema"] == message_definition(typ, find_msg), topic
        c.subscribe(1, c.channel(f"{NS}/machine_state")["id"])
        c.subscribe(2, c.channel(f"{NS}/diagnostics")["id"])
        c.subscribe(3, c.channel(f"{NS}/controller_status")["id"])
        # full rate: every state the plant published between two of its diagnostics (its
        # states_published counter and sim_time_s at the same instant) reached this client
        c.wait(lambda: len(plant_samples(c, 2)) >= 3, 10, "three plant diagnostics")
        (t1, n1), (t2, n2) = plant_samples(c, 2)[-2:]
        c.wait(lambda: decoded(c, 1, MachineState)[-1].sim_time > t2, 5, "the states up to t2")
        states = [s for s in decoded(c, 1, MachineState) if t1 < s.sim_time <= t2 + 1e-9]
        assert n2 - n1 >= 50  # a second of states, at most half lost to the load
        assert len(states) >= 0.98 * (n2 - n1), (len(states), n2 - n1)
        window = [
            f
            for f in c.messages[1]
            if t1 < deserialize_message(f[2], MachineState).sim_time <= t2 + 1e-9
        ]
        rate = (len(window) - 1) / ((window[-1][1] - window[0][1]) * 1e-9)
        assert 70.0 <= rate <= 120.0, rate  # 100 Hz unless the plant is starved
        assert states[-1].park_brake_applied and abs(states[-1].velocity) < 0.01  # nobody drives

        # drive: operator_input published by the client at 20 Hz (CDR from rclpy)
        cid = 11
        c.advertise(cid, f"{NS}/operator_input", "mwm_interfaces/msg/OperatorInput")
        forward = serialize_message(OperatorInput(direction=1, accelerator_pedal=0.8))
        end = time.monotonic() + 15
        while time.monotonic() < end:
            c.publish(cid, forward)
            last = decoded(c, 1, MachineState)[-1]
            if last.velocity > 0.5:
                break
            time.sleep(0.05)
        assert last.velocity > 0.5 and not last.park_brake_applied, last
        # an out-of-range pedal: forwarded, rejected by the controller (its own validation)
        c.publish(cid, serialize_message(OperatorInput(direction=1, accelerator_pedal=1.5)))
        c.publish(cid, b"\x00\x01\x00\x00\x07")  # malformed CDR: counted here, never forwarded
        c.advertise(12, f"{NS}/actuator_command", "mwm_interfaces/msg/ActuatorCommand")
        c.publish(12, forward)
        c.wait(lambda: any("not allowed" in s["message"] for s in c.statuses), 5, "refusal")
        assert c.statuses[-1]["message"] == (
            f"publishing on '{NS}/actuator_command' is not allowed "
            f"(allowed: {NS}/operator_input, {NS}/work_environment)"
        )
        c.wait(
            lambda: any(s.rejected_inputs >= 1 for s in decoded(c, 3, ControllerStatus)),
            5,
            "the controller's rejected_inputs",
        )
        c.wait(lambda: fox_status(c, 2).get("client_messages_malformed") == "1", 5, "malformed")
        d = fox_status(c, 2)
        assert d["client_channels_accepted"] == "1" and d["client_channels_refused"] == "1"
        assert d["client_messages_refused"] == "1"
        assert int(d["client_messages_forwarded"]) >= 2
        assert int(d[f"sent.{NS}/machine_state"]) >= len(window)
        assert f"dropped.{NS}/machine_state" in d
        # the client falls silent: the controller's operator timeout (1 s) holds the machine
        c.wait(lambda: decoded(c, 1, MachineState)[-1].park_brake_applied, 10, "park brake")
        assert graph.running
    finally:
        c.close()


@pytest.mark.timeout(60)
def test_a_port_in_use_is_one_line_exit_2(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        exe = str(workspace.executable("mwm_foxglove", "foxglove_node"))
        node = procs.spawn([exe, "--ros-args", "-p", f"foxglove_port:={port}"], name="fox")
        assert node.wait(30) == 2
    assert node.lines == [
        f"foxglove_node: cannot serve Foxglove on 127.0.0.1:{port}: FoxgloveError: Failed to "
        "bind port: Address already in use (os error 98)"
    ]
