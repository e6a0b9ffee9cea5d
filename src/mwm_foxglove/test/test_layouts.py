"""The shipped layouts: generated from the message dataclasses, every path a real field."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest

from mwm_common import messages as m
from mwm_foxglove import layouts
from mwm_foxglove.params import CLIENT_TOPICS

LAYOUT_DIR = Path(__file__).resolve().parents[1] / "layouts"  # the shipped files (source tree)


def panel_ids(tree: Any) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    assert tree["direction"] in ("row", "column") and 0 < tree["splitPercentage"] < 100
    return panel_ids(tree["first"]) + panel_ids(tree["second"])


@pytest.mark.parametrize("kind", ["live", "recording"])
def test_shipped_file_is_the_generated_one(kind: str) -> None:
    shipped = (LAYOUT_DIR / layouts.FILES[kind]).read_text(encoding="utf-8")
    assert shipped == layouts.render(kind), "python ros2_ws/gen_docs.py --write"


@pytest.mark.parametrize("kind", ["live", "recording"])
def test_every_panel_is_placed_once_and_every_path_is_a_field(kind: str) -> None:
    doc = json.loads((LAYOUT_DIR / layouts.FILES[kind]).read_text(encoding="utf-8"))
    ids = panel_ids(doc["layout"])
    assert sorted(ids) == sorted(doc["configById"]) and len(set(ids)) == len(ids)
    by_topic = {"/machine_state": m.MachineState, "/actuator_command": m.ActuatorCommand}
    by_topic["/controller_status"] = m.ControllerStatus
    paths = []
    for pid, cfg in doc["configById"].items():
        paths += [p["value"] for p in cfg.get("paths", [])]
        if pid.startswith("Gauge!"):
            paths.append(cfg["path"])
    assert len(paths) == 14 + 3 + 5  # plotted, gauges, state transitions
    for p in paths:
        topic, _, name = p.partition(".")
        assert name in {f.name for f in fields(by_topic[topic])}, p
    kinds = {pid.split("!")[0] for pid in doc["configById"]}
    expected = {"Plot", "Gauge", "StateTransitions", "DiagnosticSummary"}
    assert kinds == expected | ({"Publish"} if kind == "live" else {"RawMessages"})


def test_gauge_ranges_are_the_plants() -> None:
    g = json.loads(layouts.render("live"))["configById"]
    # 2400 1/min = 251.33 rad/s; relief 420 bar + charge pressure: mwm_plant.machine
    assert g["Gauge!engine"]["maxValue"] == pytest.approx(
        2400 * 2 * 3.141592653589793 / 60, abs=0.05
    )
    from mwm_plant.machine import default_facts

    f = default_facts()
    assert f.relief_pressure_bar == 420.0
    assert g["Gauge!pressure_a"]["maxValue"] == round((420.0 + f.charge_pressure_bar) * 1e5, -5)


def test_publish_panels_carry_whole_messages_on_the_client_topics() -> None:
    cfg = json.loads(layouts.render("live"))["configById"]
    pubs = {k: v for k, v in cfg.items() if k.startswith("Publish!")}
    assert sorted(pubs) == ["Publish!forward", "Publish!slope", "Publish!stop"]
    for p in pubs.values():
        topic = p["topicName"].lstrip("/")
        assert p["datatype"] == CLIENT_TOPICS[topic]
        cls = m.message_class(p["datatype"])
        value = json.loads(p["value"])
        assert list(value) == [f.name for f in fields(cls) if f.name != "stamp_ns"]
        cls.from_dict(value)  # every value of the field's type
    fwd = json.loads(pubs["Publish!forward"]["value"])
    assert (fwd["direction"], fwd["accelerator_pedal"], fwd["brake_pedal"]) == (1, 0.5, 0.0)
    stop = json.loads(pubs["Publish!stop"]["value"])
    assert (stop["direction"], stop["accelerator_pedal"], stop["brake_pedal"]) == (0, 0.0, 1.0)


def test_a_renamed_field_fails_the_generation() -> None:
    with pytest.raises(KeyError, match="MachineState has no field 'engine_rpm'"):
        layouts.path("/machine_state", "engine_rpm")
