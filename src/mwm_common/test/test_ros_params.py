"""A schema declared on a real rclpy node: descriptors, integers for doubles, bad overrides."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.msg import ParameterType  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from mwm_common.ros_params import declare  # noqa: E402
from mwm_common.schema import Param, ParameterError, Schema  # noqa: E402

S = Schema(
    "demo_node",
    (
        Param("rate_hz", 100.0, "tick rate", "Hz", 1.0, 1000.0, read_only=True),
        Param("count", 3, "retries", "", 0, 10),
        Param("surface", "asphalt", "terrain", choices=("asphalt", "gravel")),
        Param("engine.max_power_kw", 75.0, "maximum power", "kW", 5.0, 1000.0),
    ),
)


@pytest.fixture
def ctx() -> Iterator[None]:
    rclpy.init(args=[])
    yield
    rclpy.try_shutdown()


def _node(*overrides: Parameter) -> Node:
    return Node("demo_node", parameter_overrides=list(overrides))


def test_integer_override_of_a_double_keeps_the_type(ctx: None) -> None:
    node = _node(Parameter("engine.max_power_kw", value=100))
    values = declare(node, S)
    assert values["engine.max_power_kw"] == 100.0
    assert isinstance(values["engine.max_power_kw"], float)
    d = node.describe_parameter("engine.max_power_kw")
    assert d.type == ParameterType.PARAMETER_DOUBLE
    rng = d.floating_point_range[0]
    assert (rng.from_value, rng.to_value) == (5.0, 1000.0)
    # ros2 param set engine.max_power_kw 120 (an integer) is taken as 120.0
    result = node.set_parameters([Parameter("engine.max_power_kw", value=120)])[0]
    assert result.successful, result.reason
    assert node.get_parameter("engine.max_power_kw").value == 120.0
    # the range holds at run time
    assert not node.set_parameters([Parameter("engine.max_power_kw", value=2000.0)])[0].successful
    node.destroy_node()


def test_descriptors_show_read_only_choices_and_integer_ranges(ctx: None) -> None:
    node = _node()
    declare(node, S)
    rate = node.describe_parameter("rate_hz")
    assert rate.read_only and "read-only" in rate.description
    assert not node.set_parameters([Parameter("rate_hz", value=50.0)])[0].successful
    surface = node.describe_parameter("surface")
    assert "one of asphalt, gravel" in surface.description
    count = node.describe_parameter("count")
    assert (count.integer_range[0].from_value, count.integer_range[0].to_value) == (0, 10)
    node.destroy_node()


@pytest.mark.parametrize(
    ("override", "text"),
    [
        (Parameter("rate_hz", value=5000.0), "rate_hz: 5000.0 is out of range"),
        (Parameter("rate_hz", value="fast"), "rate_hz: must be a number in [1, 1000], got 'fast'"),
        (Parameter("surface", value="ice"), "surface: must be one of asphalt, gravel, got 'ice'"),
    ],
)
def test_bad_override_is_one_line_naming_the_key(ctx: None, override: Parameter, text: str) -> None:
    node = _node(override)
    with pytest.raises(ParameterError) as exc:
        declare(node, S)
    assert text in str(exc.value)
    node.destroy_node()
