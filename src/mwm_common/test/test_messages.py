"""The message dataclasses against the .msg files of mwm_interfaces (read as text), and their
dict forms."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
import typing
from pathlib import Path
from types import SimpleNamespace

import pytest

from mwm_common import lockstep, messages
from mwm_common.messages import (
    MESSAGES,
    EnergyBalance,
    MachineState,
    OperatorInput,
    WorkEnvironment,
    message_class,
)

MSG_DIR = Path(__file__).resolve().parents[2] / "mwm_interfaces" / "msg"
_LINE = re.compile(
    r"^(?P<type>[\w/]+)\s+(?P<name>\w+)\s*(?:=\s*(?P<value>[^#\s]+))?\s*(?:#\s*(?P<doc>.*))?$"
)
_UNIT = re.compile(r"^\[(?P<unit>[^\]]*)\]")


def parse_msg(text: str) -> tuple[dict[str, tuple[str, str]], dict[str, tuple[str, int]]]:
    """({field: (type, unit)}, {constant: (type, value)}) of a .msg file's text."""
    fields: dict[str, tuple[str, str]] = {}
    constants: dict[str, tuple[str, int]] = {}
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        m = _LINE.match(line)
        assert m, f"cannot parse .msg line {raw!r}"
        if m["value"] is not None:
            constants[m["name"]] = (m["type"], int(m["value"]))
            continue
        unit = _UNIT.match(m["doc"] or "")
        fields[m["name"]] = (m["type"], unit["unit"] if unit else "")
    return fields, constants


MSG_FILES = sorted(MSG_DIR.glob("*.msg"))


def test_one_dataclass_per_msg_file() -> None:
    assert len(MSG_FILES) == 6
    assert sorted(c.__name__ for c in MESSAGES) == [p.stem for p in MSG_FILES]


@pytest.mark.parametrize("path", MSG_FILES, ids=[p.stem for p in MSG_FILES])
def test_dataclass_matches_msg_file(path: Path) -> None:
    fields, constants = parse_msg(path.read_text(encoding="utf-8"))
    cls = message_class(f"mwm_interfaces/{path.stem}")
    # names, order and .msg types
    assert cls.ros_fields() == {k: t for k, (t, _u) in fields.items()}
    assert list(cls.ros_fields()) == list(fields)
    # units: the bracket at the start of each field's comment
    units = {
        ("header" if f.name == "stamp_ns" else f.name): f.metadata.get("unit", "")
        for f in dataclasses.fields(cls)
    }
    assert units == {k: u for k, (_t, u) in fields.items()}
    # defaults: the ROS ones (0, false, "", a default nested message)
    for f in dataclasses.fields(cls):
        default = f.default if f.default_factory is dataclasses.MISSING else f.default_factory()
        assert default in (0, 0.0, False, "") or default == type(default)(), f.name
    # constants: names, types and values
    hints = typing.get_type_hints(cls, include_extras=True)
    got = {}
    for name in constants:
        hint = hints[name]
        assert typing.get_origin(hint) is typing.ClassVar, name
        (inner,) = typing.get_args(hint)
        got[name] = (typing.get_args(inner)[1], getattr(cls, name))
    assert got == constants


def test_the_parser_sees_a_drift() -> None:
    """The parse is what the comparison rests on: a changed type, unit or name shows."""
    text = (MSG_DIR / "OperatorInput.msg").read_text(encoding="utf-8")
    drifted, _ = parse_msg(text.replace("float64 joystick", "float32 joystick"))
    assert OperatorInput.ros_fields()["joystick"] == "float64" != drifted["joystick"][0]
    drifted, _ = parse_msg(text.replace("brake_pedal", "brake_pedals"))
    assert "brake_pedals" in drifted and "brake_pedals" not in OperatorInput.ros_fields()
    fields, _ = parse_msg((MSG_DIR / "MachineState.msg").read_text(encoding="utf-8"))
    assert fields["fuel_rate"] == ("float64", "m^3/s")
    assert fields["energy"] == ("EnergyBalance", "")
    assert fields["header"] == ("std_msgs/Header", "")


def test_flat_dict_names_nested_fields_with_a_prefix() -> None:
    st = MachineState(stamp_ns=20_000_000, sim_time=0.02, gear=2, energy=EnergyBalance(1.5))
    d = st.as_dict()
    assert list(d)[:3] == ["stamp_ns", "sim_time", "engine_speed"]
    assert d["energy_fuel_energy"] == 1.5 and d["gear"] == 2 and "energy" not in d
    assert len(d) == 1 + 52 + 17  # stamp, the 52 own fields, the 17 of EnergyBalance
    assert list(d) == MachineState.keys()
    assert MachineState.from_dict(d) == st
    nested = st.as_dict(stamp=False, nested=True)
    assert nested["energy"]["fuel_energy"] == 1.5 and "stamp_ns" not in nested
    assert MachineState.from_dict(nested) == dataclasses.replace(st, stamp_ns=0)
    op = OperatorInput(direction=-1, brake_pedal=0.5)
    assert op.as_dict("op_", stamp=False) == {
        "op_drive_mode": 0,
        "op_work_mode": False,
        "op_direction": -1,
        "op_accelerator_pedal": 0.0,
        "op_joystick": 0.0,
        "op_brake_pedal": 0.5,
        "op_gear_up": False,
        "op_gear_down": False,
        "op_diff_lock": False,
    }


def test_from_dict_converts_types_and_refuses_unknown_keys() -> None:
    env = WorkEnvironment.from_dict({"slope": 0, "surface": "ice", "payload_mass": 100})
    assert env == WorkEnvironment(slope=0.0, surface="ice", payload_mass=100.0)
    assert isinstance(env.slope, float) and isinstance(env.payload_mass, float)
    op = OperatorInput.from_dict({"direction": -1.0, "gear_up": 1})
    assert op.direction == -1 and type(op.direction) is int and op.gear_up is True
    with pytest.raises(ValueError, match="WorkEnvironment: no such field.*: slop"):
        WorkEnvironment.from_dict({"slop": 0.1})
    # with a prefix: the message's keys out of a larger row
    row = {"t": 1.0, "env_slope": 0.1, "env_surface": "ice"}
    assert WorkEnvironment.from_dict(row, "env_") == WorkEnvironment(slope=0.1, surface="ice")


def test_from_object_reads_attributes_and_the_header_stamp() -> None:
    msg = SimpleNamespace(
        header=SimpleNamespace(stamp=SimpleNamespace(sec=3, nanosec=250_000_000)),
        slope=-0.1,
        surface="asphalt_dry",
        rolling_resistance=-1.0,
        loading_force=500.0,
        payload_mass=0.0,
    )
    env = WorkEnvironment.from_object(msg)
    assert env.stamp_ns == 3_250_000_000
    assert (env.slope, env.surface, env.rolling_resistance, env.loading_force) == (
        -0.1,
        "asphalt_dry",
        -1.0,
        500.0,
    )


def test_stamp_conversions() -> None:
    assert lockstep.stamp_ns(12, 345) == 12_000_000_345
    assert lockstep.ns_to_sec_nsec(12_000_000_345) == (12, 345)
    assert lockstep.ns_to_sec_nsec(round(6448 * 0.01 * 1e9)) == (64, 480_000_000)
    assert lockstep.stamp_ns(*lockstep.ns_to_sec_nsec(10**18)) == 10**18


def test_message_class_names() -> None:
    assert message_class("mwm_interfaces/msg/MachineState") is MachineState
    assert message_class("mwm_interfaces/MachineState") is MachineState
    assert MachineState.ros_type() == "mwm_interfaces/msg/MachineState"
    with pytest.raises(KeyError, match="std_msgs/Header"):
        message_class("std_msgs/Header")


def test_messages_import_no_ros() -> None:
    code = (
        "import sys\n"
        "import mwm_common.messages\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'mwm_interfaces')]\n"
        "assert not bad, bad\n"
    )
    root = Path(messages.__file__).resolve().parents[1]
    r = subprocess.run(
        [sys.executable, "-c", code],
        env={"PYTHONPATH": str(root)},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
