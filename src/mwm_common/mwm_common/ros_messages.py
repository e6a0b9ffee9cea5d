"""The message dataclasses of `mwm_common.messages` to and from ROS messages, and the one
message-to-dict converter.

Conversion goes by introspection: the first time a ROS message class is converted, its
``get_fields_and_field_types()`` is compared with the dataclass's fields (names, order, types)
and a difference is a RuntimeError naming it, so a message and its dataclass cannot drift apart
unnoticed. The ROS message classes (``mwm_interfaces.msg``) are imported when first needed, so
that importing this module imports no ROS package.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, TypeVar, overload

from .lockstep import ns_to_sec_nsec
from .messages import INTERFACES, Message, message_class

M = TypeVar("M", bound=Message)

# .msg spelling -> rosidl introspection spelling
_ROSIDL = {"float64": "double", "bool": "boolean"}
_CONVERT: dict[str, Callable[[Any], Any]] = {
    "double": float,
    "boolean": bool,
    "string": str,
    "uint8": int,
    "int8": int,
    "uint32": int,
}


_ROS_CLASSES: dict[type, Any] = {}


def ros_class(cls: type[Message]) -> Any:
    """The rclpy message class of a message dataclass (or of a subclass of one)."""
    ros_cls = _ROS_CLASSES.get(cls)
    if ros_cls is None:
        name = message_class(cls).__name__
        ros_cls = getattr(importlib.import_module(f"{INTERFACES}.msg"), name)
        _ROS_CLASSES[cls] = ros_cls
    return ros_cls


def split_type(ros_type: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (``pkg``, ``Type``); ValueError for anything else."""
    parts = ros_type.split("/")
    if len(parts) == 3 and parts[1] == "msg" and all(parts):
        return parts[0], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    raise ValueError(f"not a ROS 2 message type: {ros_type!r} (pkg/msg/Type)")


def ros_type_class(ros_type: str) -> Any:
    """The rclpy message class of any ``pkg/msg/Type`` (imported on the call)."""
    package, name = split_type(ros_type)
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _rosidl_fields(cls: type[Message]) -> dict[str, str]:
    out = {}
    for name, t in cls.ros_fields().items():
        if t in _ROSIDL:
            out[name] = _ROSIDL[t]
        elif t[:1].isupper():  # a nested message of the package
            out[name] = f"{INTERFACES}/{t}"
        else:
            out[name] = t
    return out


# per rclpy class: its dataclass and (field, converter or None for a nested message)
_CHECKED: dict[type, tuple[type[Message], tuple[tuple[str, Callable[[Any], Any] | None], ...]]] = {}


def _checked(
    ros_cls: type,
) -> tuple[type[Message], tuple[tuple[str, Callable[[Any], Any] | None], ...]]:
    """The dataclass of an rclpy message class and the conversion plan, after comparing the
    two once."""
    done = _CHECKED.get(ros_cls)
    if done is not None:
        return done
    pkg = ros_cls.__module__.split(".")[0]
    cls = message_class(f"{pkg}/msg/{ros_cls.__name__}")
    ros = dict(ros_cls.get_fields_and_field_types())  # type: ignore[attr-defined]
    ours = _rosidl_fields(cls)
    if ros != ours:
        diff = sorted(set(ros.items()) ^ set(ours.items()))
        raise RuntimeError(
            f"{cls.ros_type()} and mwm_common.messages.{cls.__name__} differ: {diff} "
            "(rebuild mwm_interfaces, or update mwm_common/messages.py)"
        )
    if list(ros) != list(ours):
        raise RuntimeError(f"{cls.ros_type()}: field order differs from the dataclass")
    plan = tuple((name, _CONVERT.get(t)) for name, t in ros.items())
    _CHECKED[ros_cls] = done = (cls, plan)
    return done


@overload
def from_msg(msg: Any) -> Message: ...
@overload
def from_msg(msg: Any, cls: type[M]) -> M: ...


def from_msg(msg: Any, cls: type[Message] | None = None) -> Message:
    """The dataclass of a ROS message: an rclpy message (checked against the dataclass by
    introspection), or one that rosbags / mcap decoded (it names its type in ``__msgtype__``).
    ``cls``: the dataclass expected (TypeError for a message of another type)."""
    if hasattr(type(msg), "get_fields_and_field_types"):
        found = _checked(type(msg))[0]
    else:
        found = message_class(msg.__msgtype__)
    if cls is not None and found is not cls:
        raise TypeError(f"expected a {cls.ros_type()}, got a {found.ros_type()}")
    return found.from_object(msg)


def to_msg(obj: Message, msg: Any = None) -> Any:
    """The rclpy message of a message dataclass (or of a subclass: its message's fields);
    filled into ``msg`` when given (reused, as a node does per publication; its header stamp
    and nested messages are replaced by new objects, the frame id is kept)."""
    ros_cls = ros_class(type(obj))
    plan = _checked(ros_cls)[1]
    if msg is None:
        msg = ros_cls()
    for name, convert in plan:
        if name == "header":
            # a new stamp object: the old one may be shared (a stamp assigned from another
            # message)
            sec, nanosec = ns_to_sec_nsec(obj.stamp_ns)  # type: ignore[attr-defined]
            msg.header.stamp = type(msg.header.stamp)(sec=sec, nanosec=nanosec)
        elif convert is not None:
            setattr(msg, name, convert(getattr(obj, name)))
        else:
            setattr(msg, name, to_msg(getattr(obj, name)))
    return msg


def msg_to_dict(
    msg: Any, prefix: str = "", *, stamp: bool = True, nested: bool = False
) -> dict[str, Any]:
    """A ROS message as a dict: ``from_msg(msg).as_dict(...)`` (flat, nested messages as
    ``<field>_<name>``; ``nested``: as dicts, the form of ``Plant.state()``)."""
    return from_msg(msg).as_dict(prefix, stamp=stamp, nested=nested)
