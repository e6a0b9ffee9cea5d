"""Parameter set: thesis defaults, YAML loading, validation errors naming the key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from mwm_hst_controller.control.params import (
    RPM,
    ControllerParams,
    NodeParams,
    control_keys,
    flatten,
    load_params_file,
    load_params_yaml,
    params_from_flat,
    params_to_flat,
)

CONFIG = Path(__file__).resolve().parents[1] / "config" / "controller.yaml"


def test_thesis_defaults() -> None:
    p = ControllerParams()
    assert p.engine.n_idl_rpm == 850.0
    assert p.engine.n_max_rpm == 2400.0
    assert p.normal.n_ps_rpm == 1600.0
    assert p.optimal.n_ps_rpm == 1100.0
    assert p.normal.n_pump_start_rpm == 850.0
    assert p.normal.motor_min_ratio == 0.4
    assert (p.edc.threshold_current, p.edc.end_current, p.edc.max_current) == (0.35, 0.82, 0.92)
    assert (p.d8.start_current, p.d8.end_current, p.d8.max_current) == (0.32, 0.594, 0.75)
    assert p.edc.resistance_20c == 14.20 and p.edc.resistance_80c == 17.52
    assert p.d8.resistance_20c == 21.2
    assert p.edc.pwm_frequency_hz == 100.0 and p.d8.pwm_frequency_hz == 100.0
    assert p.brake.front_max_torque == 8000.0 and p.brake.rear_max_torque == 8000.0
    assert p.brake.hold_torque == 3000.0
    assert p.direction.change_max_speed == 0.5
    assert math.isclose(850.0 * RPM, 89.0118, rel_tol=1e-5)


def test_yaml_file_holds_the_defaults() -> None:
    params, node = load_params_file(CONFIG)
    assert params == ControllerParams()
    assert node == NodeParams()


def test_yaml_is_a_ros_params_file_with_every_key() -> None:
    doc = yaml.safe_load(CONFIG.read_text())
    section = doc["controller_node"]["ros__parameters"]
    flat = flatten(section)
    for key in control_keys():
        assert key in flat
        assert isinstance(flat[key], float), f"{key} should be written as a float for ROS"
    assert flat["normal.n_ps_rpm"] == 1600.0


def test_yaml_with_wildcard_and_namespaced_node_names() -> None:
    text = CONFIG.read_text()
    for name in ("/**", "/machine2/controller_node"):
        p, _ = load_params_yaml(text.replace("controller_node:", f"{name!r}:", 1))
        assert p == ControllerParams()


def test_flat_roundtrip() -> None:
    p = ControllerParams()
    assert params_from_flat(params_to_flat(p)) == p


def test_ints_are_accepted_for_floats() -> None:
    flat = params_to_flat(ControllerParams())
    flat["normal.n_ps_rpm"] = 1500
    p = params_from_flat(flat)
    assert p.normal.n_ps_rpm == 1500.0 and isinstance(p.normal.n_ps_rpm, float)


def _err(flat: dict[str, object], **kw: bool) -> str:
    with pytest.raises(ValueError) as ei:
        params_from_flat(flat, **kw)
    return str(ei.value)


def test_unknown_key_named() -> None:
    flat: dict[str, object] = dict(params_to_flat(ControllerParams()))
    flat["normal.n_pss_rpm"] = 1600.0
    assert "normal.n_pss_rpm" in _err(flat)


def test_missing_key_named() -> None:
    flat: dict[str, object] = dict(params_to_flat(ControllerParams()))
    del flat["brake.inching_end"]
    assert "brake.inching_end" in _err(flat)
    # allowed when asked for: keeps the default
    p = params_from_flat(flat, allow_missing=True)
    assert p.brake.inching_end == 0.3


@pytest.mark.parametrize("bad", ["1600", True, None, [1.0]])
def test_wrong_type_named(bad: object) -> None:
    flat: dict[str, object] = dict(params_to_flat(ControllerParams()))
    flat["normal.n_ps_rpm"] = bad
    assert "normal.n_ps_rpm" in _err(flat)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("edc.pwm_frequency_hz", 60.0),
        ("edc.pwm_frequency_hz", 250.0),
        ("d8.pwm_frequency_hz", 90.0),
        ("d8.pwm_frequency_hz", 201.0),
        ("brake.inching_end", 1.0),
        ("brake.hold_torque", -1.0),
        ("pwm_driver.supply_voltage", 0.0),
        ("normal.motor_min_ratio", 1.5),
        ("engine.n_idl_rpm", float("nan")),
        ("direction.change_max_speed", float("inf")),
    ],
)
def test_out_of_range_named(key: str, value: float) -> None:
    flat: dict[str, object] = dict(params_to_flat(ControllerParams()))
    flat[key] = value
    assert key in _err(flat)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("optimal.n_ps_rpm", 800.0),  # below n_pump_start
        ("normal.n_motor_end_rpm", 1500.0),  # below n_ps
        ("normal.n_pump_start_rpm", 800.0),  # below idle
        ("engine.n_max_rpm", 800.0),  # below idle
        ("edc.end_current", 0.95),  # above max current
        ("d8.end_current", 0.3),  # below start current
        ("normal.motor_min_ratio", 0.3),  # below the motor's hardware minimum (d8)
    ],
)
def test_orderings_named(key: str, value: float) -> None:
    flat: dict[str, object] = dict(params_to_flat(ControllerParams()))
    flat[key] = value
    assert key in _err(flat)


def test_node_params_validation() -> None:
    text = CONFIG.read_text().replace("rate_hz: 100.0", "rate_hz: 0.0")
    with pytest.raises(ValueError, match="rate_hz"):
        load_params_yaml(text)
    text = CONFIG.read_text().replace("status_rate_hz: 10.0", "status_rate_hz: 50.0")
    with pytest.raises(ValueError, match="status_rate_hz"):
        load_params_yaml(text)


def test_yaml_unknown_key_in_file_named() -> None:
    text = CONFIG.read_text().replace("    engine:\n", "    engine:\n      n_foo_rpm: 1.0\n")
    with pytest.raises(ValueError, match="engine.n_foo_rpm"):
        load_params_yaml(text)


def test_yaml_without_section() -> None:
    with pytest.raises(ValueError, match="controller_node"):
        load_params_yaml("other_node:\n  ros__parameters: {}\n")


def test_yaml_file_is_the_rendered_defaults() -> None:
    """config/controller.yaml is render_params_yaml() (regenerate it after changing defaults)."""
    from mwm_hst_controller.control.params import render_params_yaml

    assert CONFIG.read_text() == render_params_yaml()


README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_table_is_the_schema() -> None:
    """The README's parameter table is the schema's (regenerate: python ros2_ws/gen_docs.py
    --write)."""
    from mwm_common.schema import extract_block
    from mwm_hst_controller.control.params import SCHEMA

    table = extract_block(README.read_text(), "controller_node parameters")
    assert table == SCHEMA.markdown_table(), (
        "README table drifted: python ros2_ws/gen_docs.py --write"
    )
    rows = [ln for ln in table.splitlines() if ln.startswith("| `")]
    assert len(rows) == len(SCHEMA) == 55


def test_every_parameter_has_a_range_and_launch_keys_are_read_only() -> None:
    from mwm_hst_controller.control.params import SCHEMA

    floats = [p for p in SCHEMA if p.kind == "float"]
    assert len(floats) == 52 and all(p.lo is not None and p.hi is not None for p in floats)
    assert {p.key for p in SCHEMA if p.read_only} == {
        "params_file",
        "lockstep",
        "lockstep_wait_operator",
    }
    assert SCHEMA["edc.pwm_frequency_hz"].lo == 70.0 and SCHEMA["edc.pwm_frequency_hz"].hi == 200.0


def test_typed_config_has_exactly_the_schema_keys() -> None:
    """The dataclasses of the law and the schema name the same parameters, in the same order."""
    from mwm_hst_controller.control.params import FILE_SCHEMA, control_schema, node_params_to_flat

    assert list(params_to_flat(ControllerParams())) == control_schema().keys()
    assert params_to_flat(ControllerParams()) == control_schema().defaults()
    assert [*node_params_to_flat(NodeParams()), *control_keys()] == FILE_SCHEMA.keys()
