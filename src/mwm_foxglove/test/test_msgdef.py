"""The ros2msg schema text, by hand on a small package, and equal to the recordings' schemas."""

from __future__ import annotations

from typing import Any

import pytest

from mwm_common.ros_messages import split_type
from mwm_foxglove.msgdef import (
    SEPARATOR,
    MissingDefinition,
    field_type,
    message_definition,
    schema_name,
)

PKG = {
    ("demo", "Outer"): (
        "# a comment line\n"
        "uint8 MODE_A=1   # a constant\n"
        "string NAME=a#b\n"
        "std_msgs/Header header\n"
        "\n"
        "Inner[] items     # same package, unbounded array\n"
        "demo/Inner[3] fixed\n"
        "string<=8 short\n"
        "float64[<=4] bounded\n"
    ),
    ("demo", "Inner"): "builtin_interfaces/Time stamp\nint32 value 7\n",
    ("std_msgs", "Header"): "builtin_interfaces/Time stamp\nstring frame_id\n",
    ("builtin_interfaces", "Time"): "int32 sec\nuint32 nanosec\n",
}


def find(package: str, name: str) -> str:
    try:
        return PKG[(package, name)]
    except KeyError:
        raise FileNotFoundError(f"{package}/msg/{name}.msg") from None


def test_nested_types_each_once_depth_first_and_qualified() -> None:
    text = message_definition("demo/msg/Outer", find)
    expected = (
        "uint8 MODE_A=1\n"
        "string NAME=a#b\n"
        "std_msgs/Header header\n"
        "demo/Inner[] items\n"
        "demo/Inner[3] fixed\n"
        "string<=8 short\n"
        "float64[<=4] bounded\n"
        f"{SEPARATOR}\nMSG: std_msgs/Header\n"
        "builtin_interfaces/Time stamp\nstring frame_id\n"
        f"{SEPARATOR}\nMSG: builtin_interfaces/Time\n"
        "int32 sec\nuint32 nanosec\n"
        f"{SEPARATOR}\nMSG: demo/Inner\n"
        "builtin_interfaces/Time stamp\nint32 value 7\n"
    )
    assert text == expected
    assert len(SEPARATOR) == 80 and set(SEPARATOR) == {"="}


def test_field_types() -> None:
    assert field_type("uint8 MODE_A=1", "demo") is None
    assert field_type("float64[<=4] bounded", "demo") is None
    assert field_type("string<=8 short", "demo") is None
    assert field_type("Inner[] items", "demo") == ("demo", "Inner")
    assert field_type("std_msgs/Header header", "demo") == ("std_msgs", "Header")
    assert split_type("a/msg/B") == split_type("a/B") == ("a", "B")
    assert schema_name("a/B") == "a/msg/B"
    with pytest.raises(ValueError, match="pkg/msg/Type"):
        split_type("a/srv/B")


def test_missing_nested_type_names_the_chain() -> None:
    bad = dict(PKG)
    del bad[("builtin_interfaces", "Time")]

    def find_bad(package: str, name: str) -> str:
        if (package, name) not in bad:
            raise FileNotFoundError(f"{package}/msg/{name}.msg")
        return bad[(package, name)]

    with pytest.raises(
        MissingDefinition,
        match=r"builtin_interfaces/msg/Time \(used by "
        r"demo/Outer -> std_msgs/Header\)",
    ):
        message_definition("demo/msg/Outer", find_bad)


GRAPH_TYPES = [
    "mwm_interfaces/msg/MachineState",
    "mwm_interfaces/msg/ActuatorCommand",
    "mwm_interfaces/msg/OperatorInput",
    "mwm_interfaces/msg/WorkEnvironment",
    "mwm_interfaces/msg/ControllerStatus",
    "diagnostic_msgs/msg/DiagnosticArray",
    "rosgraph_msgs/msg/Clock",
    "rcl_interfaces/msg/Log",
    "rcl_interfaces/msg/ParameterEvent",
    "std_msgs/msg/String",
]


@pytest.mark.parametrize("ros_type", GRAPH_TYPES)
def test_installed_types_equal_the_recordings_schemas(ros_type: str) -> None:
    """The live channels' schema is the recorder's (mwm_bringup.bagwriter: rosbags'
    generate_msgdef), so one Foxglove layout reads both."""
    pytest.importorskip("ament_index_python")
    from mwm_bringup.bagio import typestore
    from mwm_foxglove.foxglove_node import find_msg

    live = message_definition(ros_type, find_msg)
    recorded, _ = typestore().generate_msgdef(ros_type, ros_version=2)
    assert live == recorded


def test_a_recording_opens_with_the_schemas_foxglove_decodes(tmp_path: Any) -> None:
    """What Foxglove / Lichtblick need of an MCAP: ros2msg schemas with the full definitions
    and cdr channels. The project's recorder (BagWriter) writes a MachineState; a ROS 2 MCAP
    decoder that knows no types (mcap-ros2-support, the same approach as Foxglove's) decodes
    it from the schema alone, and the schema is the live server's."""
    pytest.importorskip("ament_index_python")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message

    from mwm_bringup.bagio import typestore
    from mwm_bringup.bagwriter import BagWriter
    from mwm_foxglove.foxglove_node import find_msg
    from mwm_interfaces.msg import MachineState

    w = BagWriter(tmp_path / "bag", typestore())
    cid = w.add_topic("/machine_state", "mwm_interfaces/msg/MachineState")
    w.start()
    msg = MachineState(sim_time=1.25, engine_speed=150.5, gear=2, velocity=-0.75)
    msg.energy.fuel_energy = 12345.0
    w.write(cid, 1_000_000_000, serialize_message(msg))
    w.close()
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        ((schema, channel, _message, decoded),) = list(reader.iter_decoded_messages())
    assert (schema.name, schema.encoding, channel.message_encoding) == (
        "mwm_interfaces/msg/MachineState",
        "ros2msg",
        "cdr",
    )
    assert schema.data.decode() == message_definition(schema.name, find_msg)
    assert (decoded.sim_time, decoded.engine_speed, decoded.gear, decoded.velocity) == (
        1.25,
        150.5,
        2,
        -0.75,
    )
    assert decoded.energy.fuel_energy == 12345.0
