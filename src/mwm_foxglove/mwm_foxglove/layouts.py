"""The shipped Foxglove / Lichtblick layouts, generated here; plain Python, no ROS import.

    python ros2_ws/gen_docs.py --write    # rewrites src/mwm_foxglove/layouts/*.json from here

Two layouts in the layout file format both Foxglove ("Import from file") and Lichtblick read
(``configById`` + the ``layout`` tree of panel ids): `live` for the WebSocket server
(``mwm-graph --foxglove``) and `recording` for a rosbag2 / MCAP recording (``mwm-graph --record``).
Every message path is built from the message dataclasses of `mwm_common.messages` (a field that
is renamed or removed fails the generation, and a test, instead of leaving a blank plot); the
topics are the root namespace's (``/machine_state``, ...). The publish panels' messages carry
every field of OperatorInput / WorkEnvironment but the header.
"""

from __future__ import annotations

import json
from dataclasses import fields
from typing import Any

from mwm_common import messages as m

FILES = {"live": "mwm_live.json", "recording": "mwm_recording.json"}

TOPICS: dict[str, type[m.Message]] = {
    "/machine_state": m.MachineState,
    "/actuator_command": m.ActuatorCommand,
    "/controller_status": m.ControllerStatus,
    "/operator_input": m.OperatorInput,
    "/work_environment": m.WorkEnvironment,
}
LIVE_WINDOW_S = 60.0  # the live plots' sliding window


def path(topic: str, name: str) -> str:
    """``/topic.field``, the field checked against the message dataclass."""
    names = {f.name for f in fields(TOPICS[topic])}
    if name not in names:
        raise KeyError(f"{TOPICS[topic].__name__} has no field {name!r}")
    return f"{topic}.{name}"


def unit(topic: str, name: str) -> str:
    f = next(f for f in fields(TOPICS[topic]) if f.name == name)
    u = f.metadata.get("unit", "")
    return f" [{u}]" if u and u != "1" else ""


def series(topic: str, name: str) -> dict[str, Any]:
    return {
        "value": path(topic, name),
        "enabled": True,
        "timestampMethod": "receiveTime",
        "label": f"{name}{unit(topic, name)}",
    }


def plot(signals: list[tuple[str, str]], live: bool) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "paths": [series(t, n) for t, n in signals],
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "showLegend": True,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": True,
        "isSynced": True,
        "xAxisVal": "timestamp",
        "sidebarDimension": 240,
    }
    if live:
        cfg["followingViewWidth"] = LIVE_WINDOW_S
    return cfg


def gauge(topic: str, name: str, lo: float, hi: float) -> dict[str, Any]:
    return {
        "path": path(topic, name),
        "minValue": lo,
        "maxValue": hi,
        "colorMap": "red-yellow-green",
        "colorMode": "colormap",
        "gradient": ["#0000ff", "#ff00ff"],
        "reverse": False,
    }


def states(signals: list[tuple[str, str]]) -> dict[str, Any]:
    return {"paths": [series(t, n) for t, n in signals], "isSynced": True, "showPoints": True}


def publish(topic: str, title: str, values: dict[str, Any]) -> dict[str, Any]:
    cls = TOPICS[topic]
    names = [f.name for f in fields(cls) if f.name != "stamp_ns"]
    if list(values) != names:
        raise KeyError(f"{cls.__name__} publish panel: fields {list(values)} != {names}")
    return {
        "topicName": topic,
        "datatype": cls.ros_type(),
        "buttonText": title,
        "buttonTooltip": f"publish one {cls.__name__} on {topic}",
        "buttonColor": "#00A871",
        "advancedView": True,
        "value": json.dumps(values, indent=2),
    }


def operator(direction: int, pedal: float, brake: float) -> dict[str, Any]:
    return {
        "drive_mode": 0,
        "work_mode": False,
        "direction": direction,
        "accelerator_pedal": pedal,
        "joystick": 0.0,
        "brake_pedal": brake,
        "gear_up": False,
        "gear_down": False,
        "diff_lock": False,
    }


def split(first: Any, second: Any, direction: str, percent: float = 50.0) -> dict[str, Any]:
    return {"first": first, "second": second, "direction": direction, "splitPercentage": percent}


MS, AC, CS = "/machine_state", "/actuator_command", "/controller_status"

PLOTS: dict[str, list[tuple[str, str]]] = {
    "Plot!speeds": [(MS, "engine_speed"), (MS, "engine_speed_demand"), (MS, "motor_speed")],
    "Plot!velocity": [(MS, "velocity"), (MS, "acceleration")],
    "Plot!pressures": [(MS, "pressure_a"), (MS, "pressure_b")],
    "Plot!displacements": [
        (MS, "pump_displacement_ratio"),
        (MS, "motor_displacement_ratio"),
        (CS, "pump_displacement_demand"),
        (CS, "motor_displacement_demand"),
    ],
    "Plot!currents": [(AC, "pump_current_a"), (AC, "pump_current_b"), (AC, "motor_current")],
}
VELOCITY_RANGE = 12.0  # m/s: the velocity gauge shows -12 .. 12 m/s (43 km/h either way)


def gauges() -> dict[str, tuple[str, str, float, float]]:
    """Engine speed up to the packaged plant's maximum, line A pressure up to its relief
    setting plus the charge pressure (mwm_plant.machine's facts: one place)."""
    from mwm_plant.machine import default_facts

    facts = default_facts()
    p_max = (facts.relief_pressure_bar + facts.charge_pressure_bar) * 1e5  # Pa
    return {
        "Gauge!engine": (MS, "engine_speed", 0.0, round(facts.max_speed_rad_s, 1)),
        "Gauge!velocity": (MS, "velocity", -VELOCITY_RANGE, VELOCITY_RANGE),
        "Gauge!pressure_a": (MS, "pressure_a", 0.0, round(p_max, -5)),
    }


STATES: list[tuple[str, str]] = [
    (MS, "gear"),
    (CS, "direction"),
    (CS, "drive_mode"),
    (MS, "diff_locked"),
    (MS, "park_brake_applied"),
]


def layout(kind: str) -> dict[str, Any]:
    """The ``live`` or ``recording`` layout as a JSON-ready dict."""
    live = kind == "live"
    if kind not in FILES:
        raise ValueError(f"layout must be one of {', '.join(FILES)}, got {kind!r}")
    config: dict[str, Any] = {k: plot(v, live) for k, v in PLOTS.items()}
    config.update({k: gauge(*v) for k, v in gauges().items()})
    config["StateTransitions!modes"] = states(STATES)
    config["DiagnosticSummary!health"] = {
        "minLevel": 0,
        "pinnedIds": [],
        "hardwareIdFilter": "",
        "topicToRender": "/diagnostics",
        "sortByLevel": True,
    }
    plots = split(
        split("Plot!speeds", "Plot!velocity", "column"),
        split(
            "Plot!pressures",
            split("Plot!displacements", "Plot!currents", "column"),
            "column",
            33.0,
        ),
        "column",
        40.0,
    )
    dials = split("Gauge!engine", split("Gauge!velocity", "Gauge!pressure_a", "row"), "row", 33.0)
    side_bottom: Any = "DiagnosticSummary!health"
    if live:
        config["Publish!forward"] = publish(
            "/operator_input", "forward, pedal 50 %", operator(1, 0.5, 0.0)
        )
        config["Publish!stop"] = publish(
            "/operator_input", "neutral, full brake", operator(0, 0.0, 1.0)
        )
        config["Publish!slope"] = publish(
            "/work_environment",
            "slope 0.1 rad",
            {
                "slope": 0.1,
                "surface": "",
                "rolling_resistance": -1.0,
                "loading_force": 0.0,
                "payload_mass": 0.0,
                "faults": "",
            },
        )
        side_bottom = split(
            split("Publish!forward", split("Publish!stop", "Publish!slope", "row"), "row", 33.0),
            "DiagnosticSummary!health",
            "column",
            45.0,
        )
    else:
        config["RawMessages!status"] = {
            "topicPath": "/controller_status",
            "diffTopicPath": "",
            "diffMethod": "custom",
            "diffEnabled": False,
            "showFullMessageForDiff": False,
        }
        side_bottom = split("DiagnosticSummary!health", "RawMessages!status", "column")
    side = split(split(dials, "StateTransitions!modes", "column", 40.0), side_bottom, "column")
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": split(plots, side, "row", 60.0),
    }


def render(kind: str) -> str:
    return json.dumps(layout(kind), indent=2) + "\n"
