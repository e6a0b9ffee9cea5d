"""ROS 2 message definitions as Foxglove's ``ros2msg`` schema text; plain Python, no ROS import.

Foxglove (and Lichtblick) decode a ``cdr`` channel with the ``ros2msg`` schema of its type: the
type's ``.msg`` text followed, for every nested type it uses (recursively), by a separator line
of 80 ``=``, ``MSG: <package>/<Type>`` and that type's text. That is the text rosbag2 stores
in an MCAP recording (and `rosbags`' ``generate_msgdef``, which the project's recorder uses).

    text = message_definition("mwm_interfaces/msg/MachineState", find_msg)

``find_msg(package, name)`` returns the text of the installed ``<share>/<package>/msg/<name>.msg``
(the node passes one over ``ament_index_python``). Comments and blank lines are dropped, the
order of fields and constants is kept, and a nested type of the same package is written with
its package (``diagnostic_msgs/KeyValue[] values``), as rosbag2 and `rosbags` write it. A type
whose file (or a nested type's) is missing raises `MissingDefinition` naming it.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from mwm_common.ros_messages import split_type

SEPARATOR = "=" * 80
PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string wstring".split()
)
_ARRAY = re.compile(r"\[[^\]]*\]$")
_BOUND = re.compile(r"<=\d+$")

FindMsg = Callable[[str, str], str]


class MissingDefinition(LookupError):
    """The .msg file of a type (or of a type it uses) is not installed."""


def strip(text: str) -> list[str]:
    """The definition lines of a .msg text: comments, trailing spaces and blank lines dropped."""
    out = []
    for line in text.splitlines():
        # a '#' inside a string constant's value is part of it: only cut comments of fields
        # and of non-string constants (the .msg grammar: a string constant's value runs to EOL)
        body = line.strip()
        if not body or body.startswith("#"):
            continue
        fields = body.split(None, 1)
        if fields[0] in ("string", "wstring") and "=" in body.split("#", 1)[0]:
            out.append(body)
            continue
        body = body.split("#", 1)[0].rstrip()
        if body:
            out.append(" ".join(body.split()))
    return out


def field_type(line: str, package: str) -> tuple[str, str] | None:
    """The nested message type (package, Type) of one definition line, None for a primitive or
    a constant. A type without a package is of the same package (``Header`` is ROS 1 only)."""
    head = line.split(None, 2)
    if len(head) < 2 or "=" in head[1]:
        return None  # a constant: ``TYPE NAME=VALUE``
    base = _BOUND.sub("", _ARRAY.sub("", head[0]))
    if base in PRIMITIVES:
        return None
    if "/" in base:
        return split_type(base)
    return package, base


def message_definition(ros_type: str, find_msg: FindMsg) -> str:
    """The ``ros2msg`` schema text of ``ros_type`` with every nested type, each once, in the
    order they are first used (depth first)."""
    package, name = split_type(ros_type)
    sections: list[tuple[str, list[str]]] = []
    seen: set[tuple[str, str]] = set()

    def visit(pkg: str, typ: str, chain: tuple[str, ...]) -> None:
        seen.add((pkg, typ))
        try:
            text = find_msg(pkg, typ)
        except (OSError, LookupError) as exc:
            used = f" (used by {' -> '.join(chain)})" if chain else ""
            raise MissingDefinition(f"no .msg file for {pkg}/msg/{typ}{used}: {exc}") from None
        lines = []
        for line in strip(text):
            nested = field_type(line, pkg)
            if nested is not None and "/" not in line.split(None, 1)[0]:
                line = f"{nested[0]}/{line}"  # qualified, as rosbag2 and rosbags write it
            lines.append(line)
        sections.append((f"{pkg}/{typ}", lines))
        for line in lines:
            nested = field_type(line, pkg)
            if nested is not None and nested not in seen:
                visit(*nested, (*chain, f"{pkg}/{typ}"))

    visit(package, name, ())
    parts = ["\n".join(sections[0][1])]
    for ident, lines in sections[1:]:
        parts.append(f"{SEPARATOR}\nMSG: {ident}\n" + "\n".join(lines))
    return "\n".join(parts) + "\n"


def schema_name(ros_type: str) -> str:
    """The schema name of a channel: ``pkg/msg/Type`` (what rosbag2 and the ROS bridges use)."""
    package, name = split_type(ros_type)
    return f"{package}/msg/{name}"
