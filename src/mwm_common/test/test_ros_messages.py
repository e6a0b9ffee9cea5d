"""mwm_common.ros_messages without a ROS message class: the introspection check refuses a
class that differs from its dataclass, and decoded messages of other readers convert too."""

from __future__ import annotations

from typing import Any

import pytest

from mwm_common.messages import OperatorInput, WorkEnvironment
from mwm_common.ros_messages import from_msg, msg_to_dict


def _fake_ros_class(fields: dict[str, str]) -> type:
    """A stand-in of an rclpy message class: its module and name, its introspection."""

    class _Stamp:
        sec, nanosec = 1, 5

    class _Header:
        stamp = _Stamp()

    def introspect(cls: type) -> dict[str, str]:
        return dict(fields)

    ns: dict[str, Any] = {
        "__module__": "mwm_interfaces.msg._operator_input",
        "get_fields_and_field_types": classmethod(introspect),
        "header": _Header(),
    }
    value = {"double": 0.5, "boolean": True, "uint8": 1, "int8": -1}
    ns.update({name: value.get(t) for name, t in fields.items() if name != "header"})
    return type("OperatorInput", (), ns)


ROSIDL = {
    "header": "std_msgs/Header",
    "drive_mode": "uint8",
    "work_mode": "boolean",
    "direction": "int8",
    "accelerator_pedal": "double",
    "joystick": "double",
    "brake_pedal": "double",
    "gear_up": "boolean",
    "gear_down": "boolean",
    "diff_lock": "boolean",
}


def test_matching_introspection_converts() -> None:
    op = from_msg(_fake_ros_class(ROSIDL)(), OperatorInput)
    assert op.stamp_ns == 1_000_000_005 and op.accelerator_pedal == 0.5
    assert (op.drive_mode, op.direction, op.gear_up) == (1, -1, True)


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"joystick": "float"}, "joystick"),  # another type
        ({"horn": "boolean"}, "horn"),  # a field the dataclass lacks
    ],
)
def test_a_class_that_differs_from_its_dataclass_is_refused(
    change: dict[str, str], named: str
) -> None:
    with pytest.raises(RuntimeError, match=f"OperatorInput.*differ.*{named}"):
        from_msg(_fake_ros_class({**ROSIDL, **change})())


def test_field_order_must_match() -> None:
    swapped = dict(ROSIDL)
    swapped["gear_down"], swapped["gear_up"] = swapped.pop("gear_up"), swapped.pop("gear_down")
    with pytest.raises(RuntimeError, match="field order"):
        from_msg(_fake_ros_class(swapped)())


def test_wrong_expected_class() -> None:
    with pytest.raises(TypeError, match="expected a mwm_interfaces/msg/WorkEnvironment"):
        from_msg(_fake_ros_class(ROSIDL)(), WorkEnvironment)


def test_decoded_message_of_another_reader() -> None:
    """rosbags / mcap give objects with the attributes and ``__msgtype__``."""

    class Stamp:
        sec, nanosec = 0, 10_000_000

    class Header:
        stamp = Stamp()

    class Env:
        __msgtype__ = "mwm_interfaces/msg/WorkEnvironment"
        header = Header()
        slope, surface, rolling_resistance, loading_force, payload_mass = (
            0.1,
            "ice",
            -1.0,
            0.0,
            250.0,
        )

    assert msg_to_dict(Env(), "env_", stamp=False) == {
        "env_slope": 0.1,
        "env_surface": "ice",
        "env_rolling_resistance": -1.0,
        "env_loading_force": 0.0,
        "env_payload_mass": 250.0,
        "env_faults": "",  # a recording of a definition before the field: the default
    }
    assert msg_to_dict(Env())["stamp_ns"] == 10_000_000
