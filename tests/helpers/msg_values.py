"""Deterministic, non-default sample values for ROS 2 messages, and a plain-data view of them.

``sample(cls, seed)`` fills every field of a message class from its rosidl introspection
(``get_fields_and_field_types()``), recursing into nested messages, with values that differ from
the defaults and survive CDR exactly (small integers, floats with few mantissa bits). The same
``(cls, seed)`` always gives the same message, in any process, so a publisher and the test can
build the expected message independently. ``to_plain(msg)`` turns a message into JSON-able dicts
and lists for comparison and printing.

Importable both as ``helpers.msg_values`` (tests) and as ``msg_values`` (scripts in this folder).
"""

from __future__ import annotations

import array
import importlib
import re
from typing import Any

_INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-128, 127),
    "uint8": (0, 255),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_FLOATS = {"float", "double", "float32", "float64", "long double"}

_FIXED_ARRAY = re.compile(r"^(?P<elem>.+)\[(?P<n>\d+)\]$")
_SEQUENCE = re.compile(r"^sequence<(?P<elem>[^,>]+)(?:,\s*(?P<bound>\d+))?>$")
_BOUNDED_STRING = re.compile(r"^(?P<kind>w?string)<(?P<bound>\d+)>$")


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/Type`` or ``pkg/msg/Type``."""
    parts = type_name.split("/")
    if len(parts) == 2:
        pkg, name = parts
    elif len(parts) == 3 and parts[1] == "msg":
        pkg, name = parts[0], parts[2]
    else:
        raise ValueError(f"not a message type name: {type_name!r}")
    cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    assert isinstance(cls, type)
    return cls


def _scalar(type_str: str, k: int) -> Any:
    """A non-default value of a non-array field type for counter ``k`` (k >= 1)."""
    if type_str in _FLOATS:
        return float(k % 1000) + 0.25  # exact in float32 and float64
    if type_str in _INT_RANGES:
        low, high = _INT_RANGES[type_str]
        span = min(high, 100)
        value = 1 + (k % span)
        return -value if low < 0 and k % 2 else value
    if type_str == "boolean":
        return True
    if type_str in ("octet", "byte"):
        return bytes([1 + k % 255])
    if type_str == "char":
        return chr(ord("a") + k % 26)
    if type_str in ("string", "wstring"):
        return f"v{k}"
    bounded = _BOUNDED_STRING.match(type_str)
    if bounded:
        return f"v{k}"[: int(bounded["bound"])] or "v"
    if "/" in type_str:
        return sample(message_class(type_str), k)
    raise NotImplementedError(f"no sample value for field type {type_str!r}")


def _field_value(type_str: str, k: int) -> Any:
    fixed = _FIXED_ARRAY.match(type_str)
    if fixed:
        return [_scalar(fixed["elem"], k + i) for i in range(int(fixed["n"]))]
    seq = _SEQUENCE.match(type_str)
    if seq:
        n = 2 if seq["bound"] is None else min(2, int(seq["bound"]))
        return [_scalar(seq["elem"].strip(), k + i) for i in range(n)]
    return _scalar(type_str, k)


def sample(cls: type, seed: int = 1) -> Any:
    """An instance of message class ``cls`` with every field set to a non-default value."""
    msg = cls()
    for i, (field, type_str) in enumerate(msg.get_fields_and_field_types().items()):
        setattr(msg, field, _field_value(type_str, seed * 37 + i * 3 + 1))
    return msg


def to_plain(value: Any) -> Any:
    """Messages as dicts (field order kept), arrays as lists, bytes as lists of ints."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, bytes | bytearray):
        return list(value)
    if isinstance(value, array.array):
        return [to_plain(v) for v in value.tolist()]
    if hasattr(value, "tolist") and not isinstance(value, str | int | float | bool):
        return to_plain(value.tolist())  # numpy arrays and numpy scalars
    if isinstance(value, list | tuple):
        return [to_plain(v) for v in value]
    return value
