"""The parameters of ``can_bridge_node``: declaration list and validation at the edge.

Plain Python (no ROS import), so that the checks are tested without a node. Every value is
checked here, once, before anything is started: a wrong one raises
:class:`mwm_common.errors.UserError` naming the key and what is allowed (the node prints it as
one line and exits with code 2). The node declares the parameters with dynamic typing, so that
``-p bitrate:=fast`` reaches this check (and gets its message) instead of an rclpy type error.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

from mwm_common.errors import UserError, check_choice, check_number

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

MAX_ADDRESS = 253  # 254 = null address (cannot claim), 255 = global
MAX_J1939_SPEED = 8031.875 * 2.0 * math.pi / 60.0  # rad/s, TSC1 SPN 898 data range
BITRATE_RANGE = (10_000, 1_000_000)  # bit/s, classic CAN
PERIOD_MS_RANGE = (1.0, 10_000.0)


def declarations() -> list[tuple[str, Any, str]]:
    """(name, default, description) of every parameter, in the order they are logged."""
    out: list[tuple[str, Any, str]] = [
        ("interface", "socketcan", "python-can interface; '' = python-can configuration"),
        ("channel", "vcan0", "CAN channel; '' = python-can configuration"),
        ("bitrate", 250000, "bit/s (J1939: 250000 or 500000); used for the bus load too"),
        ("can_kwargs", "", "extra can.Bus keyword arguments as a JSON object"),
        ("dbc_file", "", "DBC file; '' = installed share/mwm_can_bridge/dbc/mwm_j1939.dbc"),
        ("mode", "ecu", "ecu: ECU commands -> actuator_command; mirror: actuator_command -> bus"),
        ("engine_address", 0x00, "source address of the emulated engine ECU"),
        ("transmission_address", 0x03, "source address of the emulated transmission ECU"),
        ("cab_address", 0x05, "source address of the emulated cab controls (OPI1); -1 = off"),
        ("ecu_address", 0x27, "HST controller ECU address (expected source; -1 = any)"),
        ("engine_name", "", "64-bit J1939 NAME (hex string); '' = default"),
        ("transmission_name", "", "64-bit J1939 NAME (hex string); '' = default"),
        ("cab_name", "", "64-bit J1939 NAME (hex string); '' = default"),
        ("ecu_name", "", "NAME of the mirrored controller in mirror mode; '' = default"),
        ("reference_torque", 345.0, "N m, engine reference torque (SPN 544) for EEC1 %"),
        ("command_timeout_periods", 3.0, "missed periods before a command times out"),
        ("idle_speed", 89.0, "rad/s, engine speed request without TSC1 and pedal"),
        ("max_speed", 251.3, "rad/s, engine speed request at full pedal without TSC1"),
        ("state_timeout", 0.5, "s without machine_state before sending 'not available'"),
        ("operator_timeout", 1.0, "s without operator_input before the pedal is unknown"),
        ("forward_operator_input", True, "subscribe operator_input: EEC2 pedal, OPI1"),
        ("tx_retries", 2, "retries of a frame when the transmit queue is full (ENOBUFS)"),
        ("reconnect_backoff_max", 5.0, "s, maximum wait between reconnect attempts"),
        ("poll_period_ms", 0.5, "ms, minimum sleep of the transmit/timeout timer thread"),
        ("rx_queue_size", 256, "frames the receive queue holds; when full the oldest is dropped"),
        ("diagnostics_period", 1.0, "s between diagnostics messages"),
    ]
    for k, v in default_tx_periods().items():
        out.append((f"tx_period_ms.{k}", float(v * 1000.0), f"ms, period of {k}"))
    for k, v in default_rx_periods().items():
        out.append((f"rx_period_ms.{k}", float(v * 1000.0), f"ms, expected period of {k}"))
    return out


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
    poll_period: float  # s
    rx_queue_size: int
    diagnostics_period: float  # s
    names: dict[str, Name] = field(default_factory=dict)


def _int(key: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise UserError(f"{key}: must be an integer in [{lo}, {hi}], got {value!r}")
    check_number(key, value, lo, hi)
    return int(value)


def _str(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise UserError(f"{key}: must be a string, got {value!r}")
    return value


def _bool(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise UserError(f"{key}: must be true or false, got {value!r}")
    return value


def _address(key: str, value: Any, allow_off: bool) -> int:
    lo = -1 if allow_off else 0
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise UserError(
            f"{key}: must be a J1939 source address in [{lo}, {MAX_ADDRESS}], got {value!r}"
        )
    v = int(value)
    if not lo <= v <= MAX_ADDRESS:
        extra = " (-1 = off/any)" if allow_off else ""
        raise UserError(
            f"{key}: {value!r} is not a J1939 source address (allowed: {lo}..{MAX_ADDRESS}{extra}; "
            "254 is the null and 255 the global address)"
        )
    return v


def _name(key: str, value: Any) -> Name | None:
    text = _str(key, value).strip()
    if not text:
        return None
    try:
        return Name.parse(text)
    except ValueError:
        raise UserError(
            f"{key}: {value!r} is not a 64-bit J1939 NAME (allowed: a hex string such as "
            "'0x000000000001A001', 0..0xFFFFFFFFFFFFFFFF, or '' for the default)"
        ) from None


def _interface(value: Any) -> str:
    text = _str("interface", value)
    if not text:
        return text
    try:
        from can.interfaces import VALID_INTERFACES
    except ImportError:  # pragma: no cover - python-can always has it
        return text
    return str(check_choice("interface", text, sorted(VALID_INTERFACES)))


def _can_kwargs(value: Any) -> dict[str, Any]:
    text = _str("can_kwargs", value).strip()
    if not text:
        return {}
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise UserError(
            f"can_kwargs: not valid JSON ({exc.msg} at column {exc.colno}); allowed: a JSON "
            "object of can.Bus keyword arguments, e.g. '{\"receive_own_messages\": false}'"
        ) from None
    if not isinstance(obj, dict):
        raise UserError(f"can_kwargs: must be a JSON object ({{...}}), got {text!r}")
    return obj


def settings_from(values: dict[str, Any]) -> NodeSettings:
    """Validate the parameter values (name -> value) and build the settings."""
    v = values
    mode_text = check_choice("mode", v["mode"], [m.value for m in Mode])
    mode = Mode(mode_text)
    names = dict(DEFAULT_NAMES)
    for node in (ENGINE, TRANSMISSION, CAB, ECU):
        n = _name(f"{node}_name", v[f"{node}_name"])
        if n is not None:
            names[node] = n
    engine = _address("engine_address", v["engine_address"], allow_off=False)
    transmission = _address("transmission_address", v["transmission_address"], allow_off=False)
    cab = _address("cab_address", v["cab_address"], allow_off=True)
    ecu = _address("ecu_address", v["ecu_address"], allow_off=True)
    if mode is Mode.MIRROR and ecu < 0:
        raise UserError("ecu_address: mirror mode transmits from it: allowed 0..253, not -1")
    used = {"engine_address": engine, "transmission_address": transmission}
    if cab >= 0:
        used["cab_address"] = cab
    if ecu >= 0:
        used["ecu_address"] = ecu
    by_address: dict[int, str] = {}
    for key, addr in used.items():
        if addr in by_address:
            raise UserError(f"{key}: address {addr} is already {by_address[addr]}; must differ")
        by_address[addr] = key
    tx = default_tx_periods()
    for k in tx:
        tx[k] = check_number(f"tx_period_ms.{k}", v[f"tx_period_ms.{k}"], *PERIOD_MS_RANGE) / 1e3
    rx = default_rx_periods()
    for k in rx:
        rx[k] = check_number(f"rx_period_ms.{k}", v[f"rx_period_ms.{k}"], *PERIOD_MS_RANGE) / 1e3
    idle = check_number("idle_speed", v["idle_speed"], 0.0, MAX_J1939_SPEED)
    max_speed = check_number("max_speed", v["max_speed"], idle, MAX_J1939_SPEED)
    bitrate = _int("bitrate", v["bitrate"], *BITRATE_RANGE)
    cfg = BridgeConfig(
        mode=mode,
        engine_address=engine,
        transmission_address=transmission,
        cab_address=cab,
        ecu_address=ecu,
        names=names,
        reference_torque=check_number("reference_torque", v["reference_torque"], 1.0, 1e5),
        command_timeout_periods=check_number(
            "command_timeout_periods", v["command_timeout_periods"], 1.0, 100.0
        ),
        tx_periods=tx,
        rx_periods=rx,
        idle_speed=idle,
        max_speed=max_speed,
        state_timeout=check_number("state_timeout", v["state_timeout"], 0.01, 60.0),
        operator_timeout=check_number("operator_timeout", v["operator_timeout"], 0.01, 60.0),
        bitrate=bitrate,
    )
    return NodeSettings(
        config=cfg,
        interface=_interface(v["interface"]),
        channel=_str("channel", v["channel"]),
        bitrate=bitrate,
        can_kwargs=_can_kwargs(v["can_kwargs"]),
        dbc_file=_str("dbc_file", v["dbc_file"]),
        forward_operator_input=_bool("forward_operator_input", v["forward_operator_input"]),
        tx_retries=_int("tx_retries", v["tx_retries"], 0, 100),
        reconnect_backoff_max=check_number(
            "reconnect_backoff_max", v["reconnect_backoff_max"], 0.1, 600.0
        ),
        poll_period=check_number("poll_period_ms", v["poll_period_ms"], 0.1, 10.0) / 1e3,
        rx_queue_size=_int("rx_queue_size", v["rx_queue_size"], 8, 100_000),
        diagnostics_period=check_number("diagnostics_period", v["diagnostics_period"], 0.05, 60.0),
        names=names,
    )
