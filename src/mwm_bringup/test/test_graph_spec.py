"""The graph description shared by the launch file and mwm-graph."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from mwm_bringup.graph import (
    LOOP_COMMAND_TOPIC,
    GraphConfig,
    LockstepRefused,
    clock_topic,
    graph_nodes,
    remappings,
)

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "mwm_graph.launch.py"


def names(cfg: GraphConfig) -> list[str]:
    return [n.name for n in graph_nodes(cfg)]


def test_default_graph_is_lockstep_mode_b() -> None:
    nodes = {n.name: n for n in graph_nodes(GraphConfig())}
    assert list(nodes) == ["plant_node", "controller_node", "driver_node"]
    assert nodes["plant_node"].parameters == {
        "lockstep": True,
        "lockstep_min_subscribers": 2,
        "lockstep_wait_environment": True,
    }
    assert nodes["controller_node"].parameters["use_sim_time"] is True
    assert nodes["controller_node"].parameters["lockstep_wait_operator"] is True
    assert nodes["driver_node"].parameters["scenario"] == "mode_b"


def test_recorder_counts_as_subscriber_and_args() -> None:
    cfg = GraphConfig(
        record="/tmp/x", drive_mode="optimal", namespace="/m2", plant_params="/p.yaml"
    )
    nodes = {n.name: n for n in graph_nodes(cfg)}
    assert nodes["plant_node"].parameters["lockstep_min_subscribers"] == 3
    assert nodes["driver_node"].parameters["drive_mode"] == "optimal"
    args = nodes["plant_node"].ros_args(cfg.namespace)
    assert args[:5] == ["--ros-args", "-r", "__node:=plant_node", "-r", "__ns:=/m2"]
    assert "params_file:=/p.yaml" in args and "lockstep:=true" in args


def test_real_time_and_can_bridge() -> None:
    cfg = GraphConfig(lockstep=False, controller="can", can_params="/c.yaml", scenario="")
    nodes = graph_nodes(cfg)
    assert [n.name for n in nodes] == ["plant_node", "can_bridge_node"]
    assert nodes[0].parameters == {"lockstep": False}
    assert nodes[1].ros_args("")[-4:] == ["--params-file", "/c.yaml", "-p", "mode:=ecu"]


@pytest.mark.parametrize(
    "kwargs",
    [dict(drive_mode="eco"), dict(controller="ecu"), dict(controller="can", lockstep=True)],
)
def test_bad_config_rejected(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        GraphConfig(**kwargs)


def test_launch_file_declares_every_config_field() -> None:
    tree = ast.parse(LAUNCH.read_text())
    args = next(
        n
        for n in tree.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "ARGS"
    )
    keys = {k.value for k in args.value.keys}  # type: ignore[union-attr]
    fields = set(GraphConfig.__dataclass_fields__)
    assert keys == fields


def test_readme_names_every_launch_argument() -> None:
    """The root README's `ros2 launch` row lists the launch file's arguments, in its order."""
    tree = ast.parse(LAUNCH.read_text())
    args = next(
        n
        for n in tree.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "ARGS"
    )
    keys = [k.value for k in args.value.keys]  # type: ignore[union-attr]
    readme = (LAUNCH.parents[3] / "README.md").read_text()
    row = next(ln for ln in readme.splitlines() if ln.startswith("| `ros2 launch mwm_bringup"))
    listed = row.split("(arguments: ", 1)[1].split(")", 1)[0].split(", ")
    assert listed == keys


def test_a_namespace_has_its_own_clock() -> None:
    assert clock_topic("") == clock_topic("/") == "/clock"
    assert clock_topic("/m2") == clock_topic("/m2/") == "/m2/clock"
    assert clock_topic("/site/m2") == "/site/m2/clock"
    assert remappings("") == []
    assert remappings("/m2") == [("/clock", "/m2/clock")]
    for node in graph_nodes(GraphConfig(namespace="/m2", record="/tmp/x")):
        args = node.ros_args("/m2")
        assert args[3:7] == ["-r", "__ns:=/m2", "-r", "/clock:=/m2/clock"], node.name
    assert "/clock:=/clock" not in " ".join(graph_nodes(GraphConfig())[0].ros_args(""))
    assert "*remappings(cfg.namespace)" in LAUNCH.read_text()  # the launch file too


def test_ecu_graph_with_hub_and_bus_and_no_driver() -> None:
    cfg = GraphConfig(
        lockstep=False,
        controller="can",
        scenario="none",
        can_interface="remote",
        can_channel="ws://127.0.0.1:54321/",
        can_bitrate=500000,
        can_hub_port=54321,
    )
    nodes = {n.name: n for n in graph_nodes(cfg)}
    assert list(nodes) == ["can_hub", "plant_node", "can_bridge_node"]  # 'none': no driver
    assert nodes["can_hub"].ros_args("/m") == ["--port", "54321"]  # no ROS node
    assert nodes["can_bridge_node"].ros_args("")[-8:] == [
        "-p",
        "mode:=ecu",
        "-p",
        "interface:=remote",
        "-p",
        "channel:=ws://127.0.0.1:54321/",
        "-p",
        "bitrate:=500000",
    ]


def test_ecu_graph_drives_the_scenario_over_opi1() -> None:
    nodes = names(GraphConfig(lockstep=False, controller="can", scenario="mode_b"))
    assert nodes == ["plant_node", "can_bridge_node", "driver_node"]


def test_loop_graph_puts_the_controller_on_the_bus() -> None:
    nodes = {n.name: n for n in graph_nodes(GraphConfig(lockstep=False, controller="loop"))}
    assert list(nodes) == [
        "plant_node",
        "controller_node",
        "can_bridge_node",
        "can_bridge_mirror",
        "driver_node",
    ]
    # a NAME is a hex string: quoted, or ROS would read it as an integer
    assert "engine_name:='0x000000000001A080'" in nodes["can_bridge_mirror"].ros_args("")
    remap = f"actuator_command:={LOOP_COMMAND_TOPIC}"
    assert remap in nodes["controller_node"].ros_args("")
    assert remap in nodes["can_bridge_mirror"].ros_args("")
    assert remap not in nodes["can_bridge_node"].ros_args("")
    mirror = nodes["can_bridge_mirror"].parameters
    assert mirror["mode"] == "mirror" and mirror["cab_address"] == -1
    # the mirror's emulated engine and transmission must not contend with the ECU bridge's
    from mwm_can_bridge.params import SCHEMA, settings_from

    ecu = settings_from(SCHEMA.defaults())
    mir = settings_from({**SCHEMA.defaults(), **mirror})
    assert mir.config.engine_address not in (ecu.config.engine_address, 0x27)
    assert mir.config.transmission_address != ecu.config.transmission_address
    assert mir.names["engine"] != ecu.names["engine"]
    assert mir.names["transmission"] != ecu.names["transmission"]


@pytest.mark.parametrize("controller", ["can", "loop"])
def test_an_ecu_on_the_bus_refuses_lockstep(controller: str) -> None:
    with pytest.raises(LockstepRefused):
        GraphConfig(controller=controller, lockstep=True)


def test_compose_puts_plant_controller_and_driver_in_one_process() -> None:
    from mwm_bringup.compose import parse

    cfg = GraphConfig(namespace="/m3", record="/tmp/x", compose=True)
    specs = graph_nodes(cfg)
    assert [s.name for s in specs] == ["composition", "recorder_node"]
    comp = specs[0]
    assert (comp.package, comp.executable, comp.ros) == ("mwm_bringup", "composition", False)
    executor, parts = parse(comp.ros_args("/m3"))
    assert executor == "events"
    alone = {s.name: s for s in graph_nodes(GraphConfig(namespace="/m3", record="/tmp/x"))}
    # each node gets exactly the arguments it gets as a process of its own
    assert [(p.target, p.node_name) for p in parts] == [
        ("mwm_plant/plant_node", "plant_node"),
        ("mwm_hst_controller/controller_node", "controller_node"),
        ("mwm_cycles/driver_node", "driver_node"),
    ]
    for p in parts:
        assert list(p.args) == alone[p.node_name].ros_args("/m3")
    # the plant still waits for 3 subscribers of machine_state: controller, driver, recorder
    assert "lockstep_min_subscribers:=3" in parts[0].args
    # without a driver: plant and controller
    names = [
        p.node_name
        for p in parse(graph_nodes(GraphConfig(scenario="none", compose=True))[0].args)[1]
    ]
    assert names == ["plant_node", "controller_node"]
    with pytest.raises(ValueError, match="lockstep only"):
        GraphConfig(compose=True, lockstep=False)


# --- Foxglove live view (mwm_foxglove) ---


def test_foxglove_server_is_its_own_process_on_the_packaged_port() -> None:
    from mwm_bringup.graph import FOXGLOVE_PORT
    from mwm_foxglove.params import DEFAULT_PORT, SCHEMA

    assert FOXGLOVE_PORT == DEFAULT_PORT == SCHEMA["foxglove_port"].default == 8765
    assert "foxglove_node" not in names(GraphConfig())
    for cfg in (GraphConfig(foxglove=True), GraphConfig(foxglove=True, compose=True)):
        fox = [n for n in graph_nodes(cfg) if n.name == "foxglove_node"]
        assert [(n.package, n.executable, n.parameters) for n in fox] == [
            ("mwm_foxglove", "foxglove_node", {"foxglove_port": 8765})
        ]
    nodes = graph_nodes(GraphConfig(foxglove=True, foxglove_port=0, namespace="/m2"))
    assert "foxglove_port:=0" in nodes[-1].ros_args("/m2")
    with pytest.raises(ValueError) as err:
        GraphConfig(foxglove=True, foxglove_port=65536)
    assert str(err.value) == (
        "foxglove_port 65536: must be a whole number in [0, 65535] (TCP port of the WebSocket "
        "server; 0 = a free port (logged))"
    )


def test_the_launch_files_foxglove_port_problem_names_its_argument() -> None:
    from mwm_bringup.graph import foxglove_port_problem

    assert foxglove_port_problem(8765, "foxglove_port:=") == ""
    assert foxglove_port_problem("x", "foxglove_port:=").startswith(
        "foxglove_port:='x': must be a whole number in [0, 65535]"
    )


def test_mwm_graph_foxglove_port_out_of_range_is_one_line(capsys: pytest.CaptureFixture) -> None:
    from mwm_bringup.run import main

    assert main(["--foxglove-port", "70000"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "mwm-graph: --foxglove-port 70000: must be a whole number in [0, 65535] (TCP port of "
        "the WebSocket server; 0 = a free port (logged))\n"
    )
