"""The parameters of ``can_bridge_node``: one schema, and the checks across parameters.

Plain Python (no ROS import), so that the checks are tested without a node. :data:`SCHEMA`
(:mod:`mwm_common.schema`) holds every parameter once: key, default, range or allowed values,
unit, description. The node declares it with ``mwm_common.ros_params.declare`` (ranges in
``ros2 param describe``, integers accepted for doubles, ``--help``); the shipped
``config/can_bridge.yaml`` and the README table are generated from it (golden tests).
:func:`settings_from` then checks what one parameter cannot check alone (addresses that must
differ, NAMEs, the JSON of ``can_kwargs``, ``max_speed`` above ``idle_speed``, the python-can
interface names) before anything is started. A wrong value raises
:class:`mwm_common.schema.ParameterError` (a ``UserError``) naming the key and what is allowed:
the node prints it as one line and exits with code 2.

The emulated engine's idle and maximum speed and its reference torque (SPN 544) are the
plant's (:mod:`mwm_plant.machine`): the defaults are the packaged plant's, and the graph refuses
a bridge file that contradicts the plant it runs (:func:`machine_mismatches`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

from mwm_common.errors import check_choice
from mwm_common.schema import Param, ParameterError, Schema
from mwm_plant.machine import RAD_S_TO_RPM, MachineFacts, default_facts, plant_key

from .j1939.address_claim import Name
from .j1939.bridge import (
    CAB,
    DEFAULT_NAMES,
    ECU,
    ENGINE,
    TRANSMISSION,
    BridgeConfig,
    Mode,
    default_rx_periods,
    default_tx_periods,
)

NODE_NAME = "can_bridge_node"
MAX_ADDRESS = 253  # 254 = null address (cannot claim), 255 = global
MAX_J1939_SPEED = 8031.875 * 2.0 * math.pi / 60.0  # rad/s, TSC1 SPN 898 data range


class IntParam(Param):
    """An integer parameter; a whole float is accepted (``-p bitrate:=250000.0``)."""

    def check(self, value: Any, source: str = "") -> Any:
        lo, hi = int(self.lo or 0), int(self.hi or 0)
        if isinstance(value, bool) or not isinstance(value, int):
            if not (isinstance(value, float) and value.is_integer()):
                raise ParameterError(
                    f"{self.key}: must be an integer in [{lo}, {hi}], got {value!r}"
                )
            value = int(value)
        if not lo <= value <= hi:
            raise ParameterError(f"{self.key}: {value!r} is out of range in [{lo}, {hi}]")
        return int(value)


class AddressParam(Param):
    """A J1939 source address; ``lo`` -1 allows -1 (= off / any)."""

    def check(self, value: Any, source: str = "") -> Any:
        lo = int(self.lo or 0)
        if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
            raise ParameterError(
                f"{self.key}: must be a J1939 source address in [{lo}, {MAX_ADDRESS}], "
                f"got {value!r}"
            )
        v = int(value)
        if not lo <= v <= MAX_ADDRESS:
            extra = " (-1 = off/any)" if lo < 0 else ""
            raise ParameterError(
                f"{self.key}: {value!r} is not a J1939 source address (allowed: "
                f"{lo}..{MAX_ADDRESS}{extra}; 254 is the null and 255 the global address)"
            )
        return v


NAME_DOC = "64-bit J1939 NAME (hex string); '' = default"


def _schema(m: MachineFacts) -> Schema:
    modes = tuple(x.value for x in Mode)
    params: list[Param] = [
        Param("interface", "socketcan", "python-can interface; '' = python-can configuration"),
        Param("channel", "vcan0", "CAN channel; '' = python-can configuration"),
        IntParam(
            "bitrate", 250000, "J1939: 250000 or 500000; the bus load base", "bit/s", 1e4, 1e6
        ),
        Param("can_kwargs", "", "extra can.Bus keyword arguments as a JSON object"),
        Param("dbc_file", "", "DBC file; '' = installed share/mwm_can_bridge/dbc/mwm_j1939.dbc"),
        Param(
            "mode", "ecu", "ecu: ECU frames -> actuator_command; mirror: the reverse", choices=modes
        ),
        AddressParam("engine_address", 0x00, "source address of the emulated engine", "", 0, 253),
        AddressParam("transmission_address", 0x03, "... of the emulated transmission", "", 0, 253),
        AddressParam(
            "cab_address", 0x05, "... of the emulated cab controls (OPI1); -1 = off", "", -1, 253
        ),
        AddressParam(
            "ecu_address", 0x27, "HST controller ECU (expected source; -1 = any)", "", -1, 253
        ),
        Param("engine_name", "", NAME_DOC),
        Param("transmission_name", "", NAME_DOC),
        Param("cab_name", "", NAME_DOC),
        Param("ecu_name", "", "NAME of the mirrored controller in mirror mode; '' = default"),
        Param(
            "reference_torque",
            m.reference_torque_nm,
            "engine reference torque (SPN 544) = 100 % in EEC1; the plant's peak torque",
            "N m",
            1.0,
            1e5,
        ),
        Param(
            "command_timeout_periods", 3.0, "missed periods before a command times out", "", 1, 100
        ),
        Param(
            "idle_speed",
            m.idle_speed_rad_s,
            "engine speed request without TSC1 and pedal; the plant's engine.idle_speed_rpm",
            "rad/s",
            0.0,
            MAX_J1939_SPEED,
        ),
        Param(
            "max_speed",
            m.max_speed_rad_s,
            "request at full pedal without TSC1; the plant's engine.max_speed_rpm",
            "rad/s",
            0.0,
            MAX_J1939_SPEED,
        ),
        Param("state_timeout", 0.5, "without machine_state: 'not available'", "s", 0.01, 60.0),
        Param("operator_timeout", 1.0, "without operator_input: pedal unknown", "s", 0.01, 60.0),
        Param("forward_operator_input", True, "subscribe operator_input: EEC2 pedal, OPI1"),
        IntParam("tx_retries", 2, "retries of a frame when the transmit queue is full", "", 0, 100),
        Param("reconnect_backoff_max", 5.0, "maximum wait between reconnects", "s", 0.1, 600.0),
        IntParam(
            "rx_buffer_bytes",
            0,
            "SocketCAN receive buffer asked of the kernel; 0 = its default (rmem_default)",
            "byte",
            0,
            1e8,
        ),
        Param("poll_period_ms", 0.5, "minimum sleep of the timer thread", "ms", 0.1, 10.0),
        IntParam(
            "rx_queue_size", 256, "frames queued; when full the oldest is dropped", "", 8, 1e5
        ),
        IntParam(
            "realtime_priority",
            0,
            "SCHED_FIFO priority (1-99) of the node's threads; 0 = normal scheduling (off); "
            "refused without the right: one warning, normal scheduling",
            "",
            0,
            99,
        ),
        Param("diagnostics_period", 1.0, "between diagnostics messages", "s", 0.05, 60.0),
    ]
    for k, v in default_tx_periods().items():
        params.append(Param(f"tx_period_ms.{k}", v * 1e3, f"period of {k}", "ms", 1.0, 1e4))
    for k, v in default_rx_periods().items():
        params.append(
            Param(f"rx_period_ms.{k}", v * 1e3, f"expected period of {k}", "ms", 1.0, 1e4)
        )
    return Schema(NODE_NAME, params, "J1939 bridge between the ROS graph and a CAN bus")


SCHEMA = _schema(default_facts())


def declarations() -> list[tuple[str, Any, str]]:
    """(name, default, description) of every parameter, in the order they are logged."""
    return [(p.key, p.default, p.description()) for p in SCHEMA]


@dataclass
class NodeSettings:
    """Everything the node needs, validated."""

    config: BridgeConfig
    interface: str
    channel: str
    bitrate: int
    can_kwargs: dict[str, Any]
    dbc_file: str
    forward_operator_input: bool
    tx_retries: int
    reconnect_backoff_max: float
    rx_buffer_bytes: int
    poll_period: float  # s
    rx_queue_size: int
    diagnostics_period: float  # s
    names: dict[str, Name] = field(default_factory=dict)
    realtime_priority: int = 0  # SCHED_FIFO of every thread; 0 = off


def _name(key: str, value: str) -> Name | None:
    text = value.strip()
    if not text:
        return None
    try:
        return Name.parse(text)
    except ValueError:
        raise ParameterError(
            f"{key}: {value!r} is not a 64-bit J1939 NAME (allowed: a hex string such as "
            "'0x000000000001A001', 0..0xFFFFFFFFFFFFFFFF, or '' for the default)"
        ) from None


def _interface(text: str) -> str:
    if not text:
        return text
    try:
        from can.interfaces import VALID_INTERFACES
    except ImportError:  # pragma: no cover - python-can always has it
        return text
    return str(check_choice("interface", text, sorted(VALID_INTERFACES)))


def _can_kwargs(value: str) -> dict[str, Any]:
    text = value.strip()
    if not text:
        return {}
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ParameterError(
            f"can_kwargs: not valid JSON ({exc.msg} at column {exc.colno}); allowed: a JSON "
            "object of can.Bus keyword arguments, e.g. '{\"receive_own_messages\": false}'"
        ) from None
    if not isinstance(obj, dict):
        raise ParameterError(f"can_kwargs: must be a JSON object ({{...}}), got {text!r}")
    return obj


def _addresses(v: dict[str, Any], mode: Mode) -> None:
    """The addresses in use must differ; mirror mode transmits from ecu_address."""
    if mode is Mode.MIRROR and v["ecu_address"] < 0:
        raise ParameterError("ecu_address: mirror mode transmits from it: allowed 0..253, not -1")
    keys = ("engine_address", "transmission_address", "cab_address", "ecu_address")
    by_address: dict[int, str] = {}
    for key in keys:
        addr = v[key]
        if addr < 0:
            continue
        if addr in by_address:
            raise ParameterError(
                f"{key}: address {addr} is already {by_address[addr]}; must differ"
            )
        by_address[addr] = key


def settings_from(values: dict[str, Any]) -> NodeSettings:
    """Validate the parameter values (name -> value) and build the settings."""
    v = SCHEMA.validate(values)
    mode = Mode(v["mode"])
    names = dict(DEFAULT_NAMES)
    for node in (ENGINE, TRANSMISSION, CAB, ECU):
        n = _name(f"{node}_name", v[f"{node}_name"])
        if n is not None:
            names[node] = n
    _addresses(v, mode)
    if v["max_speed"] < v["idle_speed"]:
        raise ParameterError(
            f"max_speed: {v['max_speed']!r} is out of range (allowed: a number in "
            f"[idle_speed {v['idle_speed']:g}, {MAX_J1939_SPEED:g}])"
        )
    cfg = BridgeConfig(
        mode=mode,
        engine_address=v["engine_address"],
        transmission_address=v["transmission_address"],
        cab_address=v["cab_address"],
        ecu_address=v["ecu_address"],
        names=names,
        reference_torque=v["reference_torque"],
        command_timeout_periods=v["command_timeout_periods"],
        tx_periods={k: v[f"tx_period_ms.{k}"] / 1e3 for k in default_tx_periods()},
        rx_periods={k: v[f"rx_period_ms.{k}"] / 1e3 for k in default_rx_periods()},
        idle_speed=v["idle_speed"],
        max_speed=v["max_speed"],
        state_timeout=v["state_timeout"],
        operator_timeout=v["operator_timeout"],
        bitrate=v["bitrate"],
    )
    return NodeSettings(
        config=cfg,
        interface=_interface(v["interface"]),
        channel=v["channel"],
        bitrate=v["bitrate"],
        can_kwargs=_can_kwargs(v["can_kwargs"]),
        dbc_file=v["dbc_file"],
        forward_operator_input=v["forward_operator_input"],
        tx_retries=v["tx_retries"],
        reconnect_backoff_max=v["reconnect_backoff_max"],
        rx_buffer_bytes=v["rx_buffer_bytes"],
        poll_period=v["poll_period_ms"] / 1e3,
        rx_queue_size=v["rx_queue_size"],
        diagnostics_period=v["diagnostics_period"],
        names=names,
        realtime_priority=v["realtime_priority"],
    )


# ---------------------------------------------------------------------------------------------
# the machine
# ---------------------------------------------------------------------------------------------


def machine_mismatches(values: dict[str, Any], facts: MachineFacts) -> list[str]:
    """Bridge values (``SCHEMA`` keys; missing ones take the defaults) that contradict the
    plant's ``facts``, one line each naming both keys."""
    v = {**SCHEMA.defaults(), **values}
    out = []
    for key, fact in (("idle_speed", "idle_speed_rpm"), ("max_speed", "max_speed_rpm")):
        rpm, plant = float(v[key]) * RAD_S_TO_RPM, float(getattr(facts, fact))
        if not math.isclose(rpm, plant, rel_tol=1e-9):
            out.append(
                f"can_bridge {key} {float(v[key]):g} rad/s ({rpm:g} 1/min) differs from plant "
                f"{plant_key(fact)} {plant:g}"
            )
    if float(v["reference_torque"]) != facts.reference_torque_nm:
        out.append(
            f"can_bridge reference_torque {float(v['reference_torque']):g} differs from the "
            f"plant's peak torque {facts.reference_torque_nm:g} N m (engine.max_power_kw, "
            "engine.max_speed_rpm, engine.torque_rise)"
        )
    return out


# ---------------------------------------------------------------------------------------------
# generated documents and --help
# ---------------------------------------------------------------------------------------------

YAML_HEADER = (
    'can_bridge_node parameters (the defaults; see the package README, "Parameters").',
    "ros2 run mwm_can_bridge can_bridge_node --ros-args --params-file <this file>",
    "The engine's idle and maximum speed and reference torque are the packaged plant's",
    "(mwm_plant.machine). GENERATED from mwm_can_bridge.params.SCHEMA: do not edit;",
    "regenerate with `python ros2_ws/gen_docs.py --write`.",
)


def render_params_yaml() -> str:
    """``config/can_bridge.yaml``: every parameter for any node name (``/**``)."""
    return Schema("/**", SCHEMA, SCHEMA.title).to_yaml(None, YAML_HEADER)


USAGE = "usage: ros2 run mwm_can_bridge can_bridge_node [--ros-args -p KEY:=VALUE ...]"
"""The first line of ``can_bridge_node --help`` (``SCHEMA.help_text(USAGE)``)."""
