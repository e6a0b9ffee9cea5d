"""The bridge's parameter schema: the shipped YAML and the README table are the schema's, every
number has a range, the engine facts are the plant's, and the checks across parameters."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from mwm_can_bridge.params import (
    SCHEMA,
    machine_mismatches,
    render_params_yaml,
    settings_from,
)
from mwm_common.errors import UserError
from mwm_common.schema import extract_block, find_section, flatten
from mwm_plant.machine import machine_facts
from mwm_plant.physics import load_params

PKG = Path(__file__).resolve().parents[1]


def test_yaml_file_is_the_schema() -> None:
    text = (PKG / "config" / "can_bridge.yaml").read_text()
    assert text == render_params_yaml(), "drifted: python ros2_ws/gen_docs.py --write"
    values = flatten(find_section(yaml.safe_load(text), "can_bridge_node"))
    assert values == SCHEMA.defaults()
    assert len(values) == 43 and values["rx_period_ms.HCMD1"] == 10.0


def test_readme_table_is_the_schema() -> None:
    table = extract_block((PKG / "README.md").read_text(), "can_bridge_node parameters")
    assert table == SCHEMA.markdown_table(), "drifted: python ros2_ws/gen_docs.py --write"


def test_every_number_has_a_range() -> None:
    numbers = [p for p in SCHEMA if p.kind in ("int", "float")]
    assert len(numbers) == 9 + 9 + 11 + 4  # integers, doubles, tx and rx periods
    assert all(p.lo is not None and p.hi is not None for p in numbers)
    assert SCHEMA["mode"].choices == ("ecu", "mirror")


def test_engine_defaults_are_the_plants() -> None:
    v = load_params()
    cfg = settings_from(SCHEMA.defaults()).config
    assert cfg.idle_speed == pytest.approx(v["engine.idle_speed_rpm"] * math.pi / 30.0)
    assert cfg.max_speed == pytest.approx(v["engine.max_speed_rpm"] * math.pi / 30.0)
    assert cfg.reference_torque == 345.0
    assert machine_mismatches({}, machine_facts(v)) == []


def test_a_bridge_contradicting_the_plant_is_named() -> None:
    v = load_params(overrides={"engine.idle_speed_rpm": 900.0})
    bad = machine_mismatches({}, machine_facts(v))
    assert bad == [
        "can_bridge idle_speed 89.0118 rad/s (850 1/min) differs from plant "
        "engine.idle_speed_rpm 900"
    ]
    v = load_params(overrides={"engine.max_power_kw": 90.0})
    assert "reference_torque 345 differs from the plant's peak torque 414 N m" in " ".join(
        machine_mismatches({}, machine_facts(v))
    )


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"transmission_address": 0}, ["transmission_address", "address 0"]),
        ({"max_speed": 50.0}, ["max_speed", "idle_speed"]),
        ({"mode": "mirror", "ecu_address": -1}, ["ecu_address", "mirror"]),
        ({"can_kwargs": "[1]"}, ["can_kwargs", "JSON object"]),
        ({"bitrate": 2.5}, ["bitrate", "integer", "2.5"]),
        ({"ecu_address": 999}, ["ecu_address", "999", "-1..253"]),
    ],
)
def test_checks_name_the_key(change: dict[str, object], words: list[str]) -> None:
    with pytest.raises(UserError) as exc:
        settings_from({**SCHEMA.defaults(), **change})
    for w in words:
        assert w in str(exc.value)
