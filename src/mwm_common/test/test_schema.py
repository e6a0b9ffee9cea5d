"""The parameter schema: checks, derived YAML / table / help, the one section finder."""

from __future__ import annotations

import pytest
import yaml

from mwm_common.errors import UserError
from mwm_common.schema import (
    Param,
    ParameterError,
    Schema,
    extract_block,
    find_section,
    flatten,
    load_section,
    replace_block,
)

S = Schema(
    "demo_node",
    (
        Param("rate_hz", 100.0, "tick rate", "Hz", 1.0, 1000.0, read_only=True),
        Param("count", 3, "retries", "", 0, 10),
        Param("lockstep", False, "deterministic mode", read_only=True),
        Param("surface", "asphalt", "terrain", choices=("asphalt", "gravel", "mud")),
        Param("engine.max_power_kw", 75.0, "maximum power", "kW", 5.0, 1000.0, source="[A.1]"),
        Param("engine.idle_speed_rpm", 850.0, "idle speed", "1/min", 300.0, 1500.0),
        Param("body.mass_kg", 7000.0, "mass", "kg", 100.0, 1e5),
    ),
)


def test_integer_accepted_for_a_double_and_typed() -> None:
    assert S["engine.max_power_kw"].check(100) == 100.0
    assert isinstance(S["engine.max_power_kw"].check(100), float)
    assert S["count"].check(4.0) == 4 and isinstance(S["count"].check(4.0), int)


@pytest.mark.parametrize(
    ("key", "value", "text"),
    [
        ("rate_hz", 0.5, "rate_hz: 0.5 is out of range (allowed: a number in [1, 1000])"),
        ("rate_hz", "fast", "rate_hz: must be a number in [1, 1000], got 'fast'"),
        ("rate_hz", float("nan"), "rate_hz: must be a number in [1, 1000], got nan"),
        ("rate_hz", True, "rate_hz: must be a number in [1, 1000], got True"),
        ("count", 2.5, "count: must be a whole number in [0, 10], got 2.5"),
        ("count", 11, "count: 11 is out of range (allowed: a whole number in [0, 10])"),
        ("lockstep", 1, "lockstep: must be true or false, got 1"),
        ("surface", "ice", "surface: must be one of asphalt, gravel, mud, got 'ice'"),
    ],
)
def test_bad_values_name_the_key_and_what_is_allowed(key: str, value: object, text: str) -> None:
    with pytest.raises(ParameterError) as exc:
        S[key].check(value)
    assert str(exc.value) == text
    assert isinstance(exc.value, UserError) and isinstance(exc.value, ValueError)


def test_validate_unknown_missing_and_base() -> None:
    with pytest.raises(ParameterError, match=r"f.yaml: unknown parameter 'rate_h' \(did you mean"):
        S.validate({"rate_h": 5.0}, source="f.yaml")
    with pytest.raises(ParameterError, match="missing parameter 'rate_hz' \\(and 6 more\\)"):
        S.validate({}, require_all=True)
    out = S.validate({"count": 5})
    assert out["count"] == 5 and out["rate_hz"] == 100.0 and len(out) == 7
    out2 = S.validate({"rate_hz": 50}, base=out)
    assert out2["count"] == 5 and out2["rate_hz"] == 50.0


def test_yaml_round_trip_gives_the_defaults_back() -> None:
    text = S.to_yaml(header=["demo"], group_titles={"engine": "diesel engine"})
    assert text.startswith("# demo\ndemo_node:\n  ros__parameters:\n")
    assert (
        "    # --- diesel engine\n    engine:\n      max_power_kw: 75.0  # maximum power [kW]"
    ) in text
    doc = yaml.safe_load(text)
    flat = flatten(find_section(doc, "demo_node"))
    assert flat == S.defaults()
    assert S.validate(flat, require_all=True) == S.defaults()


def test_markdown_table_and_help_list_every_key() -> None:
    table = S.markdown_table().splitlines()
    assert len(table) == 2 + 7
    row = "| `rate_hz` | `100.0` | Hz | a number in [1, 1000] | tick rate (read-only) |"
    assert table[2] == row
    assert "| `surface` | `asphalt` |  | one of asphalt, gravel, mud | terrain |" in table
    text = S.help_text()
    assert all(k in text for k in S.keys())
    assert "engine.max_power_kw   = 75.0  [kW] a number in [5, 1000]; maximum power" in text


def test_description_names_unit_range_source_and_read_only() -> None:
    assert S["engine.max_power_kw"].description() == (
        "maximum power [kW]; a number in [5, 1000] [A.1]"
    )
    assert S["rate_hz"].description().endswith("; read-only at run time")


def test_with_defaults_checks_the_new_defaults() -> None:
    s2 = S.with_defaults({"rate_hz": 50})
    assert s2["rate_hz"].default == 50.0 and S["rate_hz"].default == 100.0
    with pytest.raises(ParameterError, match="rate_hz"):
        S.with_defaults({"rate_hz": 5000.0})


@pytest.mark.parametrize(
    "doc",
    [
        {"demo_node": {"ros__parameters": {"count": 1}}},
        {"/demo_node": {"ros__parameters": {"count": 1}}},
        {"/m2/demo_node": {"ros__parameters": {"count": 1}}},
        {"/**": {"ros__parameters": {"count": 1}}},
        {"ros__parameters": {"count": 1}},
        {"count": 1},
    ],
)
def test_find_section_as_ros_does(doc: dict) -> None:
    assert dict(find_section(doc, "demo_node")) == {"count": 1}


def test_find_section_names_what_is_there() -> None:
    with pytest.raises(ParameterError, match="f.yaml: no 'demo_node' section \\(sections: other"):
        find_section({"other": {"ros__parameters": {}}}, "demo_node", "f.yaml")
    with pytest.raises(ParameterError, match="'demo_node' needs a 'ros__parameters' mapping"):
        find_section({"demo_node": {"count": 1}}, "demo_node")


def test_load_section_errors_name_the_file_and_line(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("demo_node:\n  ros__parameters:\n    count: [1, 2\n")
    with pytest.raises(ParameterError, match=r"bad.yaml: line 3: not valid YAML"):
        load_section(bad, "demo_node")
    with pytest.raises(ParameterError, match="cannot read the parameter file"):
        load_section(tmp_path / "missing.yaml", "demo_node")
    good = tmp_path / "good.yaml"
    good.write_text("demo_node:\n  ros__parameters:\n    engine:\n      max_power_kw: 90\n")
    assert load_section(good, "demo_node") == {"engine.max_power_kw": 90}


def test_generated_blocks() -> None:
    text = "a\n<!-- generated: t -->\nold\n<!-- end generated: t -->\nb\n"
    new = replace_block(text, "t", "new\n")
    assert new == "a\n<!-- generated: t -->\nnew\n<!-- end generated: t -->\nb\n"
    assert extract_block(new, "t") == "new\n"
    with pytest.raises(ValueError, match="not found"):
        extract_block("x", "t")


def test_duplicate_keys_refused() -> None:
    with pytest.raises(ValueError, match="declared twice"):
        Schema("n", (Param("a", 1.0, "x"), Param("a", 2.0, "y")))
