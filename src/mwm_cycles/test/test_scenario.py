"""Scenario files: the shipped catalogue loads; validation errors name the file and the line."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import pytest

from mwm_cycles.cycles.catalogue import CATALOGUE
from mwm_cycles.cycles.scenario import (
    ScenarioError,
    load_scenario,
    loads_scenario,
    shipped_dir,
    shipped_names,
)

GOOD = """\
name: t
segments:
  - length_m: 10
    engine_speed_rpm: 1500
    stop: true
events:
  - loading_force_n: 100
    from_m: 2
    to_m: 4
"""


def error_of(text: str) -> str:
    with pytest.raises(ScenarioError) as exc:
        loads_scenario(textwrap.dedent(text), source="s.yaml")
    return str(exc.value)


def test_catalogue_is_shipped_and_valid() -> None:
    names = set(shipped_names())
    assert set(CATALOGUE) <= names, set(CATALOGUE) - names
    for n in names:
        sc = load_scenario(n)
        assert sc.segments and sc.name == n


def test_mode_b_is_table_6_2() -> None:
    sc = load_scenario("mode_b")
    assert [s.length_m for s in sc.segments] == [15.0, 15.0, 15.0, 15.0]
    assert [s.direction for s in sc.segments] == [1, -1, 1, -1]
    assert all(s.stop and s.gear == "1" and s.engine_speed_rpm == 2000.0 for s in sc.segments)
    assert all(s.surface.startswith("field_path") for s in sc.segments)
    (load,) = [e for e in sc.events if e.loading_force_n]
    (pay,) = [e for e in sc.events if e.payload_kg]
    assert (load.loading_force_n, load.basis, load.start, load.end) == (2000.0, "path", 13.0, 15.0)
    assert (pay.payload_kg, pay.basis, pay.start, pay.end) == (500.0, "path", 15.0, 45.0)
    assert sc.thesis is not None and sc.thesis.table == "6.2"


def test_mode_a_files_share_one_route() -> None:
    base = load_scenario("mode_a")
    route = [(s.length_m, s.slope_pct, s.surface) for s in base.segments]
    assert sum(s.length_m or 0 for s in base.segments) == 500.0
    for rpm in (1500, 1800, 2000, 2200):
        sc = load_scenario(f"mode_a_{rpm}")
        assert [(s.length_m, s.slope_pct, s.surface) for s in sc.segments] == route
        assert {s.engine_speed_rpm for s in sc.segments} == {float(rpm)}
        assert str(rpm) in sc.title and "$" not in sc.title
        assert sc.thesis is not None and (sc.thesis.table, sc.thesis.row) == ("6.1", str(rpm))
    assert load_scenario("mode_a", {"rpm": 1700}).segments[0].engine_speed_rpm == 1700.0


def test_good_scenario_parses_with_defaults() -> None:
    sc = loads_scenario(GOOD)
    (seg,) = sc.segments
    assert seg.direction == 1 and seg.gear == "auto" and seg.shift_at_s == 4.0
    assert seg.surface == "field_path_dry" and seg.rolling_resistance == -1.0
    assert sc.drive_mode == "normal" and sc.time_limit_s == 900.0
    (ev,) = sc.events
    assert ev.active(3.0, 0.0) and not ev.active(4.0, 0.0) and not ev.active(1.9, 0.0)
    assert math.isclose(
        loads_scenario(GOOD.replace("stop: true", "slope_pct: 10")).segments[0].slope_rad,
        math.atan(0.1),
    )


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (GOOD.replace("stop: true", "stopp: true"), 5, ["unknown key 'stopp'", "segment 1"]),
        (GOOD.replace("length_m: 10", "length_m: -3"), 3, ["'length_m' = -3", "out of range"]),
        # a length is > 0: the bound says so (it said "in [0.0, 100000.0]" of 0)
        (GOOD.replace("length_m: 10", "length_m: 0"), 3, ["'length_m' = 0", "in (0, 100000]"]),
        (GOOD.replace("length_m: 10", "length_m: ten"), 3, ["'length_m' must be a number"]),
        (GOOD.replace("engine_speed_rpm: 1500", "engine_speed_rpm: 9000"), 4, ["engine_speed_rpm"]),
        (
            GOOD.replace("    stop: true", "    stop: true\n    surface: lava"),
            6,
            ["unknown surface"],
        ),
        (
            GOOD.replace("    stop: true", "    stop: yes please"),
            5,
            ["'stop' must be true or false"],
        ),
        (GOOD.replace("length_m: 10", "duration_s: 10\n    length_m: 10"), 3, ["exactly one"]),
        (GOOD.replace("  - length_m: 10\n", "  - slope_pct: 1\n"), 3, ["exactly one"]),
        (GOOD.replace("to_m: 4", "to_m: 1"), 9, ["'to_m' (1) must be after 'from_m' (2)"]),
        (GOOD.replace("from_m: 2", "from_s: 2"), 7, ["path window", "time window"]),
        (GOOD.replace("name: t", "name: t\nname: u"), 2, ["duplicate key 'name'", "line 1"]),
        (GOOD.replace("    stop: true", "    stop: [true"), 6, ["YAML syntax error"]),
        (GOOD + "drive_mode: fast\n", 10, ["'drive_mode' = 'fast'", "normal, optimal"]),
        (GOOD.replace("length_m: 10", "length_m: $len"), 3, ["unknown parameter '$len'"]),
        ("segments: []\n", 1, ["non-empty list"]),
        ("name: only\n", 1, ["missing key 'segments'"]),
    ],
)
def test_errors_name_the_line(text: str, line: int, words: list[str]) -> None:
    msg = error_of(text)
    assert msg.startswith(f"s.yaml:{line}: "), msg
    for w in words:
        assert w in msg, msg


def test_parameters_and_extends(tmp_path: Path) -> None:
    base = tmp_path / "base.yaml"
    base.write_text(
        "parameters: {v: 1200}\nsegments:\n  - {length_m: 5, engine_speed_rpm: $v}\n"
        "  - {length_m: 5, engine_speed_rpm: $v, surface: $surf}\n"
    )
    child = tmp_path / "child.yaml"
    child.write_text("extends: base\nname: kid\nparameters: {v: 1800, surf: snow}\n")
    sc = load_scenario(child)
    assert sc.name == "kid" and [s.engine_speed_rpm for s in sc.segments] == [1800.0, 1800.0]
    assert sc.segments[1].surface == "snow"
    # an error in an inherited key names the base file and its line
    child.write_text("extends: base\nparameters: {v: 99999, surf: snow}\n")
    with pytest.raises(ScenarioError, match=r"base\.yaml:3: 'engine_speed_rpm' = 99999"):
        load_scenario(child)
    # `mwm-sim --set` for a parameter the scenario does not have
    with pytest.raises(ScenarioError, match="no parameter 'rpm'"):
        load_scenario(base, {"rpm": 1})


def test_unknown_scenario_lists_the_shipped_ones() -> None:
    with pytest.raises(FileNotFoundError, match="mode_b"):
        load_scenario("no_such_cycle")
    assert (shipped_dir() / "mode_b.yaml").is_file()
