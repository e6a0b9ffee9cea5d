"""The desk's signals: which message fields it shows and plots, in display units (no ROS).

Every signal is a field of an ``mwm_common.messages`` dataclass (the one place the fields of
the ``.msg`` files live, checked against them by mwm_common's tests): :data:`PLOTS` only names
fields, the SI unit of each comes from the field's metadata and its display unit and factor
from :data:`DISPLAY` by that SI unit. A name that is no field, or a unit without a display
rule, fails at import (and in ``test/test_catalogue.py``), so a renamed ``.msg`` field cannot
leave the desk showing nothing.

A signal's key is the MachineState field name (``engine_speed``) or, for the other messages,
``<topic>.<field>`` (``actuator_command.pump_current_a``): the value of the page's
``data-signal`` attribute.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, cast

from mwm_common.messages import ActuatorCommand, ControllerStatus, MachineState, Message

# the topics whose messages carry the signals, and their dataclasses
TOPICS: dict[str, type[Message]] = {
    "machine_state": MachineState,
    "actuator_command": ActuatorCommand,
    "controller_status": ControllerStatus,
}
PRIMARY = "machine_state"  # its fields' keys have no topic prefix

# SI unit -> (display unit, factor): display = factor * SI
DISPLAY: dict[str, tuple[str, float]] = {
    "rad/s": ("rpm", 30.0 / math.pi),
    "Pa": ("bar", 1e-5),
    "m/s": ("km/h", 3.6),
    "m^3/s": ("l/h", 3.6e6),
    "m^3": ("l", 1e3),
    "A": ("mA", 1e3),
    "1": ("%", 100.0),
    "N": ("kN", 1e-3),
    "N m": ("N m", 1.0),
    "rad": ("%", 0.0),  # a slope: 100 tan(theta) (see Signal.display)
    "m": ("m", 1.0),
    "kg": ("kg", 1.0),
    "s": ("s", 1.0),
    "W": ("kW", 1e-3),
    "m/s^2": ("m/s^2", 1.0),
    "": ("", 1.0),  # bool, int, str fields
}


@dataclass(frozen=True)
class Signal:
    key: str  # data-signal: a MachineState field, or <topic>.<field>
    topic: str
    field: str
    si_unit: str
    unit: str  # display unit
    factor: float
    kind: str  # float | int | bool | str

    def display(self, value: Any) -> Any:
        """The value in display units (floats), as it is (bool, int, str)."""
        if self.kind != "float":
            return value
        v = float(value)
        if self.si_unit == "rad":
            return 100.0 * math.tan(v)
        return self.factor * v

    def text(self, value: Any) -> str:
        if value is None:
            return "-"
        v = self.display(value)
        if self.kind == "bool":
            return "on" if v else "off"
        if self.kind != "float":
            return str(v) if v != "" else "none"
        a = abs(v)
        digits = 0 if a >= 1000 else 1 if a >= 100 else 2 if a >= 1 else 3
        return f"{v:.{digits}f}"


def signal(key: str) -> Signal:
    """The signal of a key (``engine_speed``, ``controller_status.duty_pump_a``); KeyError naming
    the key when it is no field of its message."""
    topic, _, name = key.rpartition(".")
    topic = topic or PRIMARY
    cls = TOPICS.get(topic)
    if cls is None:
        raise KeyError(f"signal {key!r}: no topic {topic!r} (known: {', '.join(TOPICS)})")
    fields = {f.name: f for f in dataclasses.fields(cast(Any, cls))}
    f = fields.get(name)
    if f is None:
        raise KeyError(f"signal {key!r}: no field {name!r} in {cls.__name__}")
    # the annotation as messages.py writes it (a string: from __future__ import annotations)
    kind = {"float": "float", "bool": "bool", "str": "str"}.get(str(f.type), "int")
    si = str(f.metadata.get("unit", ""))
    if si not in DISPLAY:
        raise KeyError(f"signal {key!r}: no display rule for the unit {si!r}")
    unit, factor = DISPLAY[si]
    return Signal(key, topic, name, si, unit, factor, kind)


# the plots of the desk: title -> the signals drawn in it (the list)
PLOT_KEYS: dict[str, tuple[str, ...]] = {
    "Engine speed and demand": ("engine_speed", "engine_speed_demand"),
    "Vehicle speed": ("velocity",),
    "Loop pressures": ("pressure_a", "pressure_b"),
    "Pump and motor displacement": ("pump_displacement_ratio", "motor_displacement_ratio"),
    "Solenoid currents": (
        "actuator_command.pump_current_a",
        "actuator_command.pump_current_b",
        "actuator_command.motor_current",
    ),
    "PWM duties": (
        "controller_status.duty_pump_a",
        "controller_status.duty_pump_b",
        "controller_status.duty_motor",
    ),
    "Slips": ("front_slip", "rear_slip"),
    "Tractive force": ("front_tractive_force", "rear_tractive_force"),
    "Brake torques": ("front_brake_torque", "rear_brake_torque", "park_brake_torque"),
    "Fuel rate": ("fuel_rate",),
}
# live values shown beside the plotted ones (states, counters)
EXTRA_VALUE_KEYS: tuple[str, ...] = (
    "gear",
    "gear_target",
    "fuel_used",
    "park_brake_applied",
    "diff_locked",
    "slope",
    "payload_mass",
    "loading_force",
    "distance",
    "engine_stalled",
    "active_faults",
)

PLOTS: dict[str, tuple[Signal, ...]] = {
    title: tuple(signal(k) for k in keys) for title, keys in PLOT_KEYS.items()
}
VALUES: tuple[Signal, ...] = tuple(
    dict.fromkeys(
        [s for sigs in PLOTS.values() for s in sigs] + [signal(k) for k in EXTRA_VALUE_KEYS]
    )
)
PLOTTED: tuple[Signal, ...] = tuple(dict.fromkeys(s for sigs in PLOTS.values() for s in sigs))
BY_KEY: dict[str, Signal] = {s.key: s for s in VALUES}


def plot_unit(signals: tuple[Signal, ...]) -> str:
    """The one display unit of a plot's signals (they share it)."""
    units = {s.unit for s in signals}
    if len(units) != 1:
        raise ValueError(f"a plot's signals must share one unit, got {sorted(units)}")
    return units.pop()


def values_of(latest: Mapping[str, Any]) -> dict[str, Any]:
    """``{key: raw value}`` of every signal from the latest message of each topic (a dataclass
    or an rclpy message: the same field names; None where no message came yet)."""
    out: dict[str, Any] = {}
    for s in VALUES:
        msg = latest.get(s.topic)
        out[s.key] = None if msg is None else getattr(msg, s.field)
    return out


for _title, _sigs in PLOTS.items():
    plot_unit(_sigs)  # fails at import when a plot mixes units
