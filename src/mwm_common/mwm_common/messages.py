"""One plain dataclass per mwm_interfaces message (plain Python, no ROS import).

Each class has the fields of its ``.msg`` file (src/mwm_interfaces/msg), in the same order, with
the same types and the ROS defaults (0, false, ""); the unit of a field is in its metadata
(``unit``), the meaning of each field is documented in the ``.msg`` file. A message with a
``std_msgs/Header`` has the header's stamp as the integer nanoseconds ``stamp_ns`` (the frame id
is not carried); a nested message is a nested dataclass (``MachineState.energy``). The test
``test_messages.py`` parses the ``.msg`` files and fails when a class and its file differ.

- ``as_dict()`` / ``from_dict()``: a flat dict; nested fields as ``<field>_<name>``
  (``energy_fuel_energy``), the column names of the time series of ``mwm-sim`` and
  ``mwm-analyze``; ``as_dict(nested=True)`` gives the nested form of ``Plant.state()``, which
  ``from_dict`` reads too.
- ``from_object()``: from any object with the message's attributes (an rclpy message, a message
  that rosbags or mcap decoded); ``mwm_common.ros_messages`` converts to and from rclpy messages.
"""

from __future__ import annotations

import dataclasses
import operator
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Self, TypeVar

from .lockstep import stamp_ns

INTERFACES = "mwm_interfaces"

# .msg types that a Python annotation alone does not name (int widths, the header)
UInt8 = Annotated[int, "uint8"]
Int8 = Annotated[int, "int8"]
UInt32 = Annotated[int, "uint32"]
Stamp = Annotated[int, "std_msgs/Header"]  # the header: its stamp in integer nanoseconds
_PLAIN_TYPES = {float: "float64", bool: "bool", str: "string"}


def si(unit: str) -> Any:
    """A float64 field with its unit (default 0.0)."""
    return field(default=0.0, metadata={"unit": unit})


@dataclass(frozen=True)
class _Field:
    name: str
    ros_type: str  # as the .msg file spells it ("" for a subclass's own field)
    convert: Callable[[Any], Any]  # to the field's type (from_dict)
    nested: type[Message] | None = None
    stamp: bool = False


class _Spec:
    """What converting a message dataclass (or a subclass of one) needs, computed once."""

    def __init__(self, cls: type) -> None:
        hints = typing.get_type_hints(cls, include_extras=True)
        fields: list[_Field] = []
        for f in dataclasses.fields(cls):
            hint = hints[f.name]
            if typing.get_origin(hint) is Annotated:
                base, ros = typing.get_args(hint)
                fields.append(_Field(f.name, ros, base, stamp=ros == "std_msgs/Header"))
            elif isinstance(hint, type) and issubclass(hint, Message):
                fields.append(_Field(f.name, hint.__name__, hint.from_dict, nested=hint))
            elif hint in _PLAIN_TYPES:
                fields.append(_Field(f.name, _PLAIN_TYPES[hint], hint))
            else:  # a subclass's own field (ControllerOutput.shift_event, ...)
                fields.append(_Field(f.name, "", lambda v: v))
        self.fields = tuple(fields)
        self.items = tuple((f.name, f.nested) for f in fields)
        self.stamp = next((f.name for f in fields if f.stamp), None)
        self.nested = tuple((f.name, f.nested) for f in fields if f.nested is not None)
        plain = [f.name for f in fields if not f.stamp]
        self.get_plain = operator.attrgetter(*plain) if len(plain) > 1 else None
        self.plain = tuple(plain)
        self.convert = {f.name: f.convert for f in fields if f.nested is None}
        self.defaults: dict[str, Any] = {
            d.name: d.default if d.default_factory is dataclasses.MISSING else d.default_factory()
            for d in dataclasses.fields(cls)
        }
        self.flat_keys: list[str] = []
        for fl in fields:
            if fl.nested is not None:
                self.flat_keys += [f"{fl.name}_{k}" for k in _spec(fl.nested).flat_keys]
            else:
                self.flat_keys.append(fl.name)
        self.known = frozenset(self.flat_keys) | {fl.name for fl in fields}


_SPECS: dict[type, _Spec] = {}
M = TypeVar("M", bound="Message")


def _spec(cls: type) -> _Spec:
    spec = _SPECS.get(cls)
    if spec is None:
        spec = _SPECS[cls] = _Spec(cls)
    return spec


def _build(cls: type[M], values: dict[str, Any]) -> M:
    """An instance with ``values`` (every field, in order, of the field types) without the
    generated ``__init__`` (a frozen one sets each field through ``object.__setattr__``,
    several times slower: this runs per message in the nodes)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj


class Message:
    """Conversions shared by the message dataclasses (a mixin without fields)."""

    @classmethod
    def field_names(cls, *, stamp: bool = True) -> tuple[str, ...]:
        """The top-level field names, in message order (``stamp_ns`` left out on request)."""
        return tuple(f.name for f in _spec(cls).fields if stamp or not f.stamp)

    @classmethod
    def keys(cls, prefix: str = "", *, stamp: bool = True) -> list[str]:
        """The keys of ``as_dict(prefix, stamp=stamp)``."""
        spec = _spec(cls)
        return [prefix + k for k in spec.flat_keys if stamp or k != spec.stamp]

    def as_dict(
        self, prefix: str = "", *, stamp: bool = True, nested: bool = False
    ) -> dict[str, Any]:
        """The fields as a flat dict (nested messages as ``<field>_<name>`` keys), or with
        ``nested`` the nested messages as dicts; keys prefixed with ``prefix``."""
        spec = _spec(type(self))
        values = self.__dict__
        skip = None if stamp else spec.stamp
        out: dict[str, Any] = {}
        for name, sub in spec.items:
            if sub is None:
                if name != skip:
                    out[prefix + name] = values[name]
            elif nested:
                out[prefix + name] = values[name].as_dict(stamp=stamp, nested=True)
            else:
                out.update(values[name].as_dict(f"{prefix}{name}_", stamp=stamp))
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "") -> Self:
        """From ``as_dict``'s flat or nested form (values converted to the field types; a
        missing field keeps its default). Without ``prefix`` a key that is no field is a
        ValueError naming it."""
        spec = _spec(cls)
        if not prefix:
            unknown = [k for k in d if k not in spec.known]
            if unknown:
                raise ValueError(f"{cls.__name__}: no such field(s): {', '.join(unknown)}")
        values = dict(spec.defaults)
        for name, convert in spec.convert.items():
            key = prefix + name
            if key in d:
                values[name] = convert(d[key])
        for name, sub in spec.nested:
            key = prefix + name
            part = d.get(key)
            if isinstance(part, Mapping):
                values[name] = sub.from_dict(part)
            else:
                values[name] = sub.from_dict(d, key + "_")
        return _build(cls, values)

    @classmethod
    def from_object(cls, obj: Any) -> Self:
        """From any object with the message's attributes (a ROS message of this type: rclpy,
        rosbags, mcap; the values as it holds them: a ROS message holds the field types),
        ``header.stamp`` as ``stamp_ns``."""
        spec = _spec(cls)
        values: dict[str, Any] = {}
        if spec.stamp is not None:
            st = obj.header.stamp
            values[spec.stamp] = stamp_ns(st.sec, st.nanosec)
        try:
            if spec.get_plain is not None:
                values.update(zip(spec.plain, spec.get_plain(obj), strict=True))
            else:
                values.update((name, getattr(obj, name)) for name in spec.plain)
        except AttributeError:  # a recording of an older definition: missing fields default
            values.update((n, getattr(obj, n, spec.defaults[n])) for n in spec.plain)
        for name, sub in spec.nested:
            values[name] = sub.from_object(values[name])
        return _build(cls, values)

    @classmethod
    def ros_fields(cls) -> dict[str, str]:
        """``{field: type}`` as the ``.msg`` file has them (``header: std_msgs/Header``)."""
        fields = _spec(message_class(cls)).fields
        return {("header" if f.stamp else f.name): f.ros_type for f in fields}

    @classmethod
    def ros_type(cls) -> str:
        """``mwm_interfaces/msg/<Name>`` of the message (a subclass: of its message)."""
        return f"{INTERFACES}/msg/{message_class(cls).__name__}"


# ---- the messages, in the order of src/mwm_interfaces/msg (EnergyBalance first: nested) ------


@dataclass(frozen=True)
class EnergyBalance(Message):
    """mwm_interfaces/EnergyBalance: energy bookkeeping of the plant since reset [J]."""

    fuel_energy: float = si("J")
    engine_work: float = si("J")
    engine_friction_loss: float = si("J")
    pump_loss: float = si("J")
    motor_loss: float = si("J")
    line_loss: float = si("J")
    gearbox_loss: float = si("J")
    differential_loss: float = si("J")
    tyre_slip_loss: float = si("J")
    rolling_loss: float = si("J")
    drag_loss: float = si("J")
    brake_loss: float = si("J")
    loading_work: float = si("J")
    kinetic_energy: float = si("J")
    potential_energy: float = si("J")
    hydraulic_energy: float = si("J")
    balance_error: float = si("J")


@dataclass(frozen=True)
class ActuatorCommand(Message):
    """mwm_interfaces/ActuatorCommand: controller (or ECU) -> plant."""

    stamp_ns: Stamp = 0
    pump_current_a: float = si("A")
    pump_current_b: float = si("A")
    motor_current: float = si("A")
    engine_speed_request: float = si("rad/s")
    gear_request: UInt8 = 0  # 1 or 2; 0 = keep the engaged gear
    brake_torque_front: float = si("N m")
    brake_torque_rear: float = si("N m")
    diff_lock: bool = False
    park_brake_release: bool = False  # false = the spring-applied park brake holds (safe)


@dataclass(frozen=True)
class ControllerStatus(Message):
    """mwm_interfaces/ControllerStatus: the HST controller's internals and PWM output stage."""

    stamp_ns: Stamp = 0
    drive_mode: UInt8 = 0
    direction: Int8 = 0
    engine_speed_demand: float = si("rad/s")
    pump_displacement_demand: float = si("1")
    motor_displacement_demand: float = si("1")
    gear_demand: UInt8 = 0
    hst_brake_fraction: float = si("1")
    pwm_frequency_pump: float = si("Hz")
    pwm_frequency_motor: float = si("Hz")
    duty_pump_a: float = si("1")
    duty_pump_b: float = si("1")
    duty_motor: float = si("1")
    supply_limited: bool = False
    plant_state_stale: bool = False
    rejected_inputs: UInt32 = 0


@dataclass(frozen=True)
class MachineState(Message):
    """mwm_interfaces/MachineState: the measured state of the plant (SI)."""

    stamp_ns: Stamp = 0
    sim_time: float = si("s")
    # diesel engine
    engine_speed: float = si("rad/s")
    engine_speed_demand: float = si("rad/s")
    engine_torque: float = si("N m")
    engine_load_torque: float = si("N m")
    engine_power: float = si("W")
    fuel_rack: float = si("1")
    fuel_rate: float = si("m^3/s")
    fuel_used: float = si("m^3")
    specific_fuel_consumption: float = si("kg/J")
    engine_stalled: bool = False
    # hydrostatic transmission
    pump_displacement_ratio: float = si("1")
    motor_displacement_ratio: float = si("1")
    pump_displacement: float = si("m^3/rad")
    motor_displacement: float = si("m^3/rad")
    pressure_a: float = si("Pa")
    pressure_b: float = si("Pa")
    pump_flow: float = si("m^3/s")
    motor_speed: float = si("rad/s")
    motor_torque: float = si("N m")
    pump_torque: float = si("N m")
    relief_valve_open: bool = False
    pressure_override_active: bool = False
    # gearbox and central differential
    gear: UInt8 = 0
    gear_target: UInt8 = 0
    diff_locked: bool = False
    gearbox_output_speed: float = si("rad/s")
    gearbox_output_torque: float = si("N m")
    # axles / wheels
    front_axle_speed: float = si("rad/s")
    rear_axle_speed: float = si("rad/s")
    front_axle_torque: float = si("N m")
    rear_axle_torque: float = si("N m")
    front_slip: float = si("1")
    rear_slip: float = si("1")
    front_tractive_force: float = si("N")
    rear_tractive_force: float = si("N")
    front_normal_force: float = si("N")
    rear_normal_force: float = si("N")
    front_brake_torque: float = si("N m")
    rear_brake_torque: float = si("N m")
    park_brake_applied: bool = False
    park_brake_torque: float = si("N m")
    # vehicle body
    position: float = si("m")
    distance: float = si("m")
    velocity: float = si("m/s")
    acceleration: float = si("m/s^2")
    slope: float = si("rad")
    total_mass: float = si("kg")
    payload_mass: float = si("kg")
    loading_force: float = si("N")
    drag_force: float = si("N")
    # energy bookkeeping
    energy: EnergyBalance = field(default_factory=EnergyBalance)
    # faults active in the plant (mwm_common.faults text; '' = none)
    active_faults: str = ""


@dataclass(frozen=True)
class OperatorInput(Message):
    """mwm_interfaces/OperatorInput: the cab controls (ratios in [1])."""

    DRIVE_MODE_NORMAL: ClassVar[UInt8] = 0
    DRIVE_MODE_OPTIMAL: ClassVar[UInt8] = 1
    DIRECTION_REVERSE: ClassVar[Int8] = -1
    DIRECTION_NEUTRAL: ClassVar[Int8] = 0
    DIRECTION_FORWARD: ClassVar[Int8] = 1

    stamp_ns: Stamp = 0
    drive_mode: UInt8 = 0  # DRIVE_MODE_*
    work_mode: bool = False  # blocks the automatic gear shift in optimal mode
    direction: Int8 = 0  # DIRECTION_*
    accelerator_pedal: float = si("1")  # 0..1
    joystick: float = si("1")  # -1..1, forward positive
    brake_pedal: float = si("1")  # 0..1
    gear_up: bool = False  # rising edge counts
    gear_down: bool = False  # rising edge counts
    diff_lock: bool = False


@dataclass(frozen=True)
class WorkEnvironment(Message):
    """mwm_interfaces/WorkEnvironment: the machine's working environment (SI)."""

    stamp_ns: Stamp = 0
    slope: float = si("rad")
    surface: str = ""  # a terrain of the plant's surface table
    rolling_resistance: float = si("1")  # < 0 = the surface's value
    loading_force: float = si("N")
    payload_mass: float = si("kg")
    faults: str = ""  # the scenario's active faults (mwm_common.faults text)


MESSAGES: tuple[type[Message], ...] = (
    EnergyBalance,
    MachineState,
    ActuatorCommand,
    OperatorInput,
    WorkEnvironment,
    ControllerStatus,
)
_BY_ROS_TYPE = {f"{INTERFACES}/msg/{c.__name__}": c for c in MESSAGES}


def message_class(of: type | str) -> type[Message]:
    """The message dataclass of a ROS type name (``mwm_interfaces/msg/MachineState`` or
    ``mwm_interfaces/MachineState``) or of a class (a message class or a subclass of one)."""
    if isinstance(of, str):
        pkg, _, name = of.rpartition("/")
        pkg = pkg.removesuffix("/msg")
        cls = _BY_ROS_TYPE.get(f"{pkg}/msg/{name}")
        if cls is None:
            raise KeyError(f"not an {INTERFACES} message: {of!r}")
        return cls
    for base in of.__mro__:
        if base in MESSAGES:
            return base
    raise KeyError(f"not an {INTERFACES} message class: {of.__name__}")
