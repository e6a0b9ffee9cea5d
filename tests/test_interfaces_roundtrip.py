"""Every mwm_interfaces message survives a publish/subscribe round trip between two processes.

A publisher process and a subscriber process, both started from the built workspace with the
venv's python, on a ROS_DOMAIN_ID of their own, localhost only. The publisher fills every field
of each message type with a deterministic non-default value (helpers.msg_values.sample); the
subscriber prints what it received; each type must come back field for field.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import pytest
from helpers.msg_values import message_class, sample, to_plain
from helpers.procs import DomainIdAllocator, ProcessGroup, ros_environment
from helpers.workspace import Workspace, require_sourced_workspace

MESSAGE_TYPES = [
    "mwm_interfaces/MachineState",
    "mwm_interfaces/EnergyBalance",
    "mwm_interfaces/ActuatorCommand",
    "mwm_interfaces/OperatorInput",
    "mwm_interfaces/WorkEnvironment",
    "mwm_interfaces/ControllerStatus",
]
SEED = 3


@pytest.fixture(scope="module")
def received(workspace: Workspace, domain_ids: DomainIdAllocator) -> Iterator[dict[str, Any]]:
    """Run the publisher/subscriber pair once; the messages the subscriber got, by type."""
    require_sourced_workspace()
    domain_id = domain_ids.acquire()
    group = ProcessGroup(env=ros_environment(domain_id))
    types = ",".join(MESSAGE_TYPES)
    try:
        sub = group.spawn_python(workspace.helpers / "roundtrip_sub.py", "--types", types)
        sub.wait_for_line("SUBSCRIBED", timeout=30)
        pub = group.spawn_python(
            workspace.helpers / "roundtrip_pub.py", "--types", types, "--seed", str(SEED)
        )
        pub.wait_for_line("MATCHED", timeout=45)
        sub.wait_for_line("ALL_RECEIVED", timeout=45)
        got: dict[str, Any] = {}
        for line in sub.lines:
            if line.startswith("RECEIVED "):
                item = json.loads(line[len("RECEIVED ") :])
                got[item["type"]] = item["data"]
        yield got
    except TimeoutError as exc:
        pytest.fail(f"round trip did not complete: {exc}\n{group.report()}", pytrace=False)
    finally:
        group.stop_all()
        domain_ids.release(domain_id)


@pytest.mark.ros_graph
@pytest.mark.parametrize("type_name", MESSAGE_TYPES)
def test_message_roundtrip(type_name: str, received: dict[str, Any]) -> None:
    cls = message_class(type_name)
    expected = to_plain(sample(cls, SEED))
    # the sample really is non-default, so an all-defaults message cannot pass
    assert expected != to_plain(cls())
    assert type_name in received, f"{type_name} not received"
    assert received[type_name] == expected


def test_machine_state_nests_energy_balance() -> None:
    require_sourced_workspace()
    msg = message_class("mwm_interfaces/MachineState")()
    assert type(msg.energy).__name__ == "EnergyBalance"
    assert msg.get_fields_and_field_types()["header"] == "std_msgs/Header"


@pytest.mark.parametrize("type_name", MESSAGE_TYPES)
def test_to_msg_and_from_msg_are_inverse(type_name: str) -> None:
    """mwm_common.ros_messages: the dataclass of a message with every field non-default holds
    the message's values (read here by name), and converts back to the same message."""
    require_sourced_workspace()
    from mwm_common.ros_messages import from_msg, to_msg

    msg = sample(message_class(type_name), SEED)
    plain = to_plain(msg)
    expected = dict(plain)
    if "header" in plain:
        msg.header.frame_id = ""  # the dataclasses carry the stamp only
        header = expected.pop("header")
        stamp = header["stamp"]
        assert stamp["sec"] > 0 and stamp["nanosec"] > 0
        expected = {"stamp_ns": stamp["sec"] * 10**9 + stamp["nanosec"], **expected}
    data = from_msg(msg)
    assert type(data).__name__ == type_name.split("/")[-1]
    assert data.as_dict(nested=True) == expected
    assert data != type(data)()
    back = to_msg(data)
    assert type(back) is type(msg)
    assert to_plain(back) == to_plain(msg)
    assert from_msg(back) == data


def test_plant_state_is_the_machine_state_message() -> None:
    """Plant.state() (the offline runner's time series) has exactly MachineState's fields, in
    the message's order and of its types, so that the offline and the recorded (mwm-analyze)
    time series have the same columns."""
    from mwm_common.messages import EnergyBalance, MachineState
    from mwm_plant.physics import Plant

    st = Plant().state()
    data = MachineState.from_dict(st)
    assert data.as_dict(stamp=False, nested=True) == st
    assert list(st) == list(MachineState.field_names(stamp=False))
    assert list(st["energy"]) == list(EnergyBalance.field_names())
    assert [type(v).__name__ for k, v in st.items() if k != "energy"] == [
        type(getattr(data, k)).__name__ for k in st if k != "energy"
    ]
