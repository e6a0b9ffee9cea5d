"""A :class:`mwm_common.schema.Schema` declared on an rclpy node (the ROS side of the schema).

``values = declare(node, schema)`` declares every parameter of the schema with a
``ParameterDescriptor`` derived from it: the type of its default, ``floating_point_range`` /
``integer_range`` from its range, ``read_only`` from the schema, and a description naming the
unit and the allowed values (``ros2 param describe`` shows them all). Before declaring, every
value given on the command line or in a parameter file is checked against the schema, so that a
bad value is one line naming the key and what is allowed (``UserError``, exit 2 through
``run_node``), and an integer given for a double (``-p engine.max_power_kw:=100``) is taken as
that double: the parameter keeps its type. The same holds for ``ros2 param set`` later: a
pre-set callback turns integers into doubles for double parameters before rclpy checks types.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from .schema import Param, Schema

_TYPES = {
    "float": Parameter.Type.DOUBLE,
    "int": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "str": Parameter.Type.STRING,
    "str_list": Parameter.Type.STRING_ARRAY,
}


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of one schema parameter."""
    d = ParameterDescriptor(
        name=p.key,
        type=_TYPES[p.kind].value,
        description=p.description(),
        read_only=p.read_only,
    )
    if p.choices:
        d.additional_constraints = "one of: " + ", ".join(p.choices)
    if p.kind == "float" and p.lo is not None and p.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=p.lo, to_value=p.hi, step=0.0)]
    elif p.kind == "int" and p.lo is not None and p.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
    return d


def _overrides(node: Node) -> dict[str, Parameter]:
    overrides: dict[str, Parameter] = getattr(node, "_parameter_overrides", {})
    return overrides


def declare(node: Node, schema: Schema, source: str = "") -> dict[str, Any]:
    """Declare ``schema`` on ``node``; return the typed values (defaults, overridden by ``-p``
    and ``--params-file``). ParameterError (a UserError) names a bad override."""
    overrides = _overrides(node)
    where = source or "parameter"
    for p in schema:
        given = overrides.get(p.key)
        if given is None or given.type_ == Parameter.Type.NOT_SET:
            continue
        value = p.check(given.value, where if source else "")
        if p.kind == "float" and given.type_ != Parameter.Type.DOUBLE:
            overrides[p.key] = Parameter(p.key, Parameter.Type.DOUBLE, value)
    for p in schema:
        node.declare_parameter(p.key, p.default, descriptor(p))
    _install_int_to_float(node)
    kinds = getattr(node, "_mwm_float_keys", set())
    kinds.update(p.key for p in schema if p.kind == "float")
    node._mwm_float_keys = kinds  # type: ignore[attr-defined]
    return {p.key: node.get_parameter(p.key).value for p in schema}


def _install_int_to_float(node: Node) -> None:
    if getattr(node, "_mwm_int_to_float", False):
        return
    node._mwm_int_to_float = True  # type: ignore[attr-defined]

    def to_float(params: list[Parameter]) -> list[Parameter]:
        floats: set[str] = getattr(node, "_mwm_float_keys", set())
        return [
            Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.name in floats and p.type_ == Parameter.Type.INTEGER
            else p
            for p in params
        ]

    node.add_pre_set_parameters_callback(to_float)


def changed_values(params: list[Parameter], schema: Schema) -> dict[str, Any]:
    """The new values of the parameters of ``schema`` among ``params`` (a set-parameters
    callback's argument), checked; ParameterError names a bad one."""
    return {p.name: schema[p.name].check(p.value) for p in params if p.name in schema}


def values_of(node: Node, schema: Schema) -> dict[str, Any]:
    """The node's current values of every parameter of ``schema``."""
    return {p.key: node.get_parameter(p.key).value for p in schema}
