"""Parameter set of the HST controller (plain Python, no ROS): one schema, everything derived.

Every control characteristic of the thesis (chapter 5, Tables 5.1-5.3, eq. 4.6) is one
:class:`mwm_common.schema.Param` of :data:`SCHEMA` (key, default, range, unit, description,
source, read-only). From it are derived: the typed config of the law (the frozen dataclasses
:class:`ControllerParams`, :class:`NodeParams`), the node's ROS declarations
(``mwm_common.ros_params.declare``), the shipped ``config/controller.yaml``
(:func:`render_params_yaml`), the README table and ``controller_node --help``.

Machine facts are not written here: the engine's idle and maximum speed and the motor's minimum
displacement ratio are the plant's (:mod:`mwm_plant.machine`); :func:`control_schema` builds the
schema with the defaults of a given machine, :func:`machine_mismatches` names a controller value
that contradicts the plant (both keys in one line).

Field names carry their unit when it is not SI (``_rpm``, ``_c`` for degrees Celsius); the law
itself works in SI (rad/s) through :class:`RegulationLine`. :func:`params_from_flat` raises
``ValueError`` (a ``ParameterError``) naming the dotted key for an unknown key, a missing key, a
wrong type or a value out of range, and for violated cross-field orderings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Any, get_type_hints

from mwm_common.schema import (
    Param,
    ParameterError,
    Schema,
    find_section,
    flatten,
    parse_yaml,
)
from mwm_plant.machine import (
    RPM_TO_RAD_S,
    MachineFacts,
    MachineMismatch,
    default_facts,
    mismatch,
    plant_key,
)

RPM = RPM_TO_RAD_S
"""[rad/s] per [1/min]."""

NODE_NAME = "controller_node"


class CtrlParam(Param):
    """A float parameter of the controller; its messages keep the controller's wording:
    ``parameter 'rate_hz' = 0.0 out of range [1.0, 1000.0]``."""

    def check(self, value: Any, source: str = "") -> Any:
        where = f"{source}: " if source else ""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(
                f"{where}parameter '{self.key}': expected a number in [{self.lo}, {self.hi}], "
                f"got {value!r}"
            )
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"{where}parameter '{self.key}': not finite ({v})")
        assert self.lo is not None and self.hi is not None
        if not self.lo <= v <= self.hi:
            raise ParameterError(
                f"{where}parameter '{self.key}' = {v} out of range [{self.lo}, {self.hi}]"
            )
        return v


def _rows(group: str, rows: tuple[tuple[Any, ...], ...], source: str = "") -> tuple[Param, ...]:
    """(name, default, lo, hi, unit, doc) rows of one group -> its parameters."""
    prefix = f"{group}." if group else ""
    return tuple(
        CtrlParam(prefix + n, float(d), doc, unit, float(lo), float(hi), source=source)
        for n, d, lo, hi, unit, doc in rows
    )


# ---------------------------------------------------------------------------------------------
# the schema
# ---------------------------------------------------------------------------------------------

_NODE = (
    ("rate_hz", 100.0, 1.0, 1000.0, "Hz", "control / ActuatorCommand rate"),
    ("state_timeout_s", 0.2, 0.001, 60.0, "s", "no MachineState this long: safe output, ERROR"),
    ("status_rate_hz", 10.0, 1.0, 10.0, "Hz", "rate of controller_status and diagnostics"),
    ("operator_timeout_s", 1.0, 0.0, 60.0, "s", "no OperatorInput this long: neutral, park brake"),
)


def _launch_params() -> tuple[Param, ...]:
    return (
        Param(
            "params_file",
            "",
            "YAML (ros__parameters layout) giving the defaults of all parameters; '' = the "
            "packaged config/controller.yaml",
            read_only=True,
        ),
        Param(
            "lockstep",
            False,
            "deterministic lockstep with plant_node (sim time): compute once per "
            "machine_state, stamp the command like it",
            read_only=True,
        ),
        Param(
            "lockstep_wait_operator",
            True,
            "lockstep: also wait for operator_input stamped like the state (a scenario "
            "driver runs)",
            read_only=True,
        ),
    )


FOLLOWED_FACTS: dict[str, str] = {
    "engine.n_idl_rpm": "idle_speed_rpm",
    "engine.n_max_rpm": "max_speed_rpm",
    "d8.min_displacement_ratio": "motor_min_ratio",
}
"""Controller keys that ARE a machine fact: they must equal the plant's (``mwm-sim`` takes the
plant's value when the key is not set; a different value is refused)."""
BOUNDED_BY_FACTS: dict[str, str] = {
    "normal.motor_min_ratio": "motor_min_ratio",
    "optimal.motor_min_ratio": "motor_min_ratio",
    "stroke.pump_time_constant_s": "edc_time_constant_s",
    "stroke.motor_time_constant_s": "d8_time_constant_s",
}
"""Control choices the machine bounds from below (the motor cannot go under its stop; the
stroke monitor's servo model lags at least as much as the real servo)."""
CAPPED_BY_FACTS: dict[str, str] = {
    "stroke.pump_rate_limit_per_s": "edc_rate_limit_per_s",
    "stroke.motor_rate_limit_per_s": "d8_rate_limit_per_s",
}
"""Control choices the machine bounds from above (the stroke monitor's servo model is never
faster than the real servo)."""


_CONTROL: tuple[tuple[Any, ...], ...] = (
    ("engine.n_idl_rpm", "idle_speed_rpm", 300.0, 3000.0, "1/min", "idle speed n_idl"),
    ("engine.n_max_rpm", "max_speed_rpm", 500.0, 4000.0, "1/min", "maximum speed n_max"),
    ("normal.n_pump_start_rpm", "idle_speed_rpm", 300.0, 3000.0, "1/min", "pump ratio 0"),
    ("normal.n_ps_rpm", 1600.0, 300.0, 4000.0, "1/min", "n_ps: pump full, motor destrokes"),
    ("normal.n_motor_end_rpm", "max_speed_rpm", 300.0, 5000.0, "1/min", "motor at min ratio"),
    ("normal.motor_min_ratio", "motor_min_ratio", 0.05, 1.0, "1", "smallest motor ratio used"),
    ("optimal.n_pump_start_rpm", "idle_speed_rpm", 300.0, 3000.0, "1/min", "pump ratio 0"),
    ("optimal.n_ps_rpm", 1100.0, 300.0, 4000.0, "1/min", "n_ps: pump full, motor destrokes"),
    ("optimal.n_motor_end_rpm", "max_speed_rpm", 300.0, 5000.0, "1/min", "motor at min ratio"),
    ("optimal.motor_min_ratio", "motor_min_ratio", 0.05, 1.0, "1", "smallest motor ratio used"),
    ("manual_shift.joystick_threshold", 0.8, 0.1, 1.0, "1", "beyond +/- this: gear request"),
    ("manual_shift.joystick_rearm", 0.5, 0.0, 1.0, "1", "inside +/- this before the next"),
    ("manual_shift.downshift_max_speed", 2.5, 0.0, 50.0, "m/s", "2->1 refused above this"),
    ("auto_shift.upshift_motor_ratio", 0.75, 0.05, 1.0, "1", "1->2 when motor ratio <= this"),
    ("auto_shift.upshift_engine_speed_rpm", 1500.0, 300.0, 5000.0, "1/min", "... and n >= this"),
    ("auto_shift.downshift_pump_ratio", 0.6, 0.0, 1.0, "1", "2->1 when pump demand <= this"),
    ("auto_shift.downshift_max_speed", 2.5, 0.0, 50.0, "m/s", "... and speed <= this"),
    ("auto_shift.dwell_s", 1.0, 0.0, 60.0, "s", "a shift condition must hold this long"),
    ("auto_shift.min_interval_s", 3.0, 0.0, 600.0, "s", "minimum time between two shifts"),
    ("direction.change_max_speed", 0.5, 0.0, 20.0, "m/s", "reversing refused above this"),
    ("brake.inching_end", 0.3, 0.01, 0.99, "1", "pedal 0..this takes the pump back"),
    ("brake.front_max_torque", 8000.0, 0.0, 1.0e5, "N m", "front service brake at pedal 1"),
    ("brake.rear_max_torque", 8000.0, 0.0, 1.0e5, "N m", "rear service brake at pedal 1"),
    ("brake.hold_torque", 3000.0, 0.0, 1.0e5, "N m", "standstill hold torque per axle"),
    ("brake.hold_speed", 0.05, 0.0, 5.0, "m/s", "hold brake only below this speed"),
    ("brake.hold_release_pump_ratio", 0.05, 0.0, 1.0, "1", "hold while |pump demand| < this"),
    ("brake.demand_zero", 0.01, 0.0, 0.5, "1", "a lever at or below this is zero demand"),
    ("edc.threshold_current", 0.350, 0.0, 3.0, "A", "threshold current (zero displacement)"),
    ("edc.end_current", 0.820, 0.0, 3.0, "A", "end current (full displacement)"),
    ("edc.max_current", 0.920, 0.0, 3.0, "A", "maximum current, never exceeded"),
    ("edc.pwm_frequency_hz", 100.0, 70.0, 200.0, "Hz", "PWM frequency"),
    ("edc.resistance_20c", 14.20, 0.1, 1000.0, "Ohm", "coil resistance at 20 degC"),
    ("edc.resistance_80c", 17.52, 0.1, 1000.0, "Ohm", "coil resistance at 80 degC"),
    ("d8.start_current", 0.320, 0.0, 3.0, "A", "start current (maximum displacement)"),
    ("d8.end_current", 0.594, 0.0, 3.0, "A", "end current (minimum displacement)"),
    ("d8.max_current", 0.750, 0.0, 3.0, "A", "maximum current, never exceeded"),
    ("d8.min_displacement_ratio", "motor_min_ratio", 0.05, 1.0, "1", "motor ratio at end current"),
    ("d8.pwm_frequency_hz", 100.0, 100.0, 200.0, "Hz", "PWM frequency"),
    ("d8.resistance_20c", 21.2, 0.1, 1000.0, "Ohm", "coil resistance at 20 degC"),
    ("d8.temp_coefficient", 0.00393, 0.0, 0.01, "1/K", "resistance coefficient (copper)"),
    ("stroke.pump_time_constant_s", "edc_time_constant_s", 0.001, 5.0, "s", "model: servo lag"),
    ("stroke.pump_rate_limit_per_s", "edc_rate_limit_per_s", 0.05, 100.0, "1/s", "model: rate"),
    ("stroke.motor_time_constant_s", "d8_time_constant_s", 0.001, 5.0, "s", "model: servo lag"),
    ("stroke.motor_rate_limit_per_s", "d8_rate_limit_per_s", 0.05, 100.0, "1/s", "model: rate"),
    ("stroke.band", 0.1, 0.01, 2.0, "1", "|measured - model| above this: not following"),
    ("stroke.debounce_s", 0.2, 0.01, 10.0, "s", "not following this long -> safe state"),
    ("pwm_driver.supply_voltage", 24.0, 1.0, 60.0, "V", "driver supply voltage"),
    ("pwm_driver.coil_temperature_c", 20.0, -40.0, 150.0, "degC", "coil temperature"),
)
"""(key, default, lo, hi, unit, doc) of the law's parameters; a default that is a string names
the machine fact (:class:`mwm_plant.machine.MachineFacts`) it takes."""

_SOURCES = {"engine": "[A.1]", "normal": "[Fig. 5.3]", "optimal": "[Fig. 5.5]", "edc": "[T5.1]"}
_SOURCES["d8"] = "[T5.2]"


def _control_params(m: MachineFacts) -> tuple[Param, ...]:
    out = []
    for key, d, lo, hi, unit, doc in _CONTROL:
        source = _SOURCES.get(key.split(".")[0], "")
        if isinstance(d, str):  # a machine fact
            rule = "at least" if key in BOUNDED_BY_FACTS else "default"
            rule = "at most" if key in CAPPED_BY_FACTS else rule
            rule = "equal to" if key in FOLLOWED_FACTS else rule
            source = f"{source} ({rule} plant {plant_key(d)})".strip()
        default = float(getattr(m, d) if isinstance(d, str) else d)
        out.append(CtrlParam(key, default, doc, unit, float(lo), float(hi), source=source))
    return tuple(out)


TITLE = "HST controller: the control law of the thesis (chapter 5) and its output stage"


@lru_cache(maxsize=8)
def control_schema(facts: MachineFacts | None = None) -> Schema:
    """The law's parameters with the defaults of the machine ``facts`` (default: the packaged
    plant's)."""
    return Schema(NODE_NAME, _control_params(facts or default_facts()), TITLE)


NODE_SCHEMA = Schema(NODE_NAME, _rows("", _NODE), TITLE)
"""The node shell's own parameters (not of the control law)."""
LAUNCH_SCHEMA = Schema(NODE_NAME, _launch_params(), TITLE)
"""Fixed when the node starts: the parameter file and the lockstep switches."""
FILE_SCHEMA = NODE_SCHEMA + control_schema()
"""What ``config/controller.yaml`` holds."""
SCHEMA = LAUNCH_SCHEMA + FILE_SCHEMA
"""Every parameter of controller_node."""

# ---------------------------------------------------------------------------------------------
# the typed config (defaults from the schema)
# ---------------------------------------------------------------------------------------------


def _d(key: str) -> Any:
    return field(default=FILE_SCHEMA[key].default)


@dataclass(frozen=True)
class EngineParams:
    """Engine speed demand n_DE = n_idl + (n_max - n_idl) * lever (thesis eq. 4.6)."""

    n_idl_rpm: float = _d("engine.n_idl_rpm")
    n_max_rpm: float = _d("engine.n_max_rpm")


@dataclass(frozen=True)
class RegulationParams:
    """Pump/motor displacement vs. measured engine speed of one drive mode (Figures 5.3, 5.5).

    Primary regulation: pump ratio 0 -> 1 linearly from n_pump_start to n_ps (motor at maximum).
    Secondary regulation: motor ratio 1 -> motor_min_ratio linearly from n_ps to n_motor_end
    (pump at maximum).  Never both at once.  The defaults are those of the normal mode.
    """

    n_pump_start_rpm: float = _d("normal.n_pump_start_rpm")
    n_ps_rpm: float = _d("normal.n_ps_rpm")
    n_motor_end_rpm: float = _d("normal.n_motor_end_rpm")
    motor_min_ratio: float = _d("normal.motor_min_ratio")


@dataclass(frozen=True)
class ManualShiftParams:
    """Operator gear shift (normal mode; optimal mode with work mode on: buttons only)."""

    joystick_threshold: float = _d("manual_shift.joystick_threshold")
    joystick_rearm: float = _d("manual_shift.joystick_rearm")
    downshift_max_speed: float = _d("manual_shift.downshift_max_speed")


@dataclass(frozen=True)
class AutoShiftParams:
    """Automatic gear shift of the optimal drive mode (blocked by work mode)."""

    upshift_motor_ratio: float = _d("auto_shift.upshift_motor_ratio")
    upshift_engine_speed_rpm: float = _d("auto_shift.upshift_engine_speed_rpm")
    downshift_pump_ratio: float = _d("auto_shift.downshift_pump_ratio")
    downshift_max_speed: float = _d("auto_shift.downshift_max_speed")
    dwell_s: float = _d("auto_shift.dwell_s")
    min_interval_s: float = _d("auto_shift.min_interval_s")


@dataclass(frozen=True)
class DirectionParams:
    """Forward / neutral / reverse selection."""

    change_max_speed: float = _d("direction.change_max_speed")


@dataclass(frozen=True)
class BrakeParams:
    """Brake pedal map (inching + service brakes) and standstill hold."""

    inching_end: float = _d("brake.inching_end")
    front_max_torque: float = _d("brake.front_max_torque")
    rear_max_torque: float = _d("brake.rear_max_torque")
    hold_torque: float = _d("brake.hold_torque")
    hold_speed: float = _d("brake.hold_speed")
    hold_release_pump_ratio: float = _d("brake.hold_release_pump_ratio")
    demand_zero: float = _d("brake.demand_zero")


@dataclass(frozen=True)
class EdcParams:
    """H1 A3 EDC pump control, 24 V (Table 5.1); one solenoid per direction."""

    threshold_current: float = _d("edc.threshold_current")
    end_current: float = _d("edc.end_current")
    max_current: float = _d("edc.max_current")
    pwm_frequency_hz: float = _d("edc.pwm_frequency_hz")
    resistance_20c: float = _d("edc.resistance_20c")
    resistance_80c: float = _d("edc.resistance_80c")


@dataclass(frozen=True)
class D8Params:
    """S51 D8 motor control, 24 V (Table 5.2); no current = maximum displacement (safe)."""

    start_current: float = _d("d8.start_current")
    end_current: float = _d("d8.end_current")
    max_current: float = _d("d8.max_current")
    min_displacement_ratio: float = _d("d8.min_displacement_ratio")
    pwm_frequency_hz: float = _d("d8.pwm_frequency_hz")
    resistance_20c: float = _d("d8.resistance_20c")
    temp_coefficient: float = _d("d8.temp_coefficient")


@dataclass(frozen=True)
class StrokeParams:
    """Stroke monitor (``control/stroke.py``): the measured displacements against a model of
    the servos driven by the commanded currents. The model's lag and rate limit default to the
    plant's servo (``actuators.*``); it may be slower, never faster."""

    pump_time_constant_s: float = _d("stroke.pump_time_constant_s")
    pump_rate_limit_per_s: float = _d("stroke.pump_rate_limit_per_s")
    motor_time_constant_s: float = _d("stroke.motor_time_constant_s")
    motor_rate_limit_per_s: float = _d("stroke.motor_rate_limit_per_s")
    band: float = _d("stroke.band")
    debounce_s: float = _d("stroke.debounce_s")


@dataclass(frozen=True)
class DriverParams:
    """PWM output stage (current driver) supplying the solenoids."""

    supply_voltage: float = _d("pwm_driver.supply_voltage")
    coil_temperature_c: float = _d("pwm_driver.coil_temperature_c")


def _optimal_regulation() -> RegulationParams:
    return _group(RegulationParams, "optimal", FILE_SCHEMA.defaults())


@dataclass(frozen=True)
class ControllerParams:
    """The complete parameter set of the control law and the output stage."""

    engine: EngineParams = field(default_factory=EngineParams)
    normal: RegulationParams = field(default_factory=RegulationParams)
    optimal: RegulationParams = field(default_factory=_optimal_regulation)
    manual_shift: ManualShiftParams = field(default_factory=ManualShiftParams)
    auto_shift: AutoShiftParams = field(default_factory=AutoShiftParams)
    direction: DirectionParams = field(default_factory=DirectionParams)
    brake: BrakeParams = field(default_factory=BrakeParams)
    edc: EdcParams = field(default_factory=EdcParams)
    d8: D8Params = field(default_factory=D8Params)
    stroke: StrokeParams = field(default_factory=StrokeParams)
    pwm_driver: DriverParams = field(default_factory=DriverParams)

    def __post_init__(self) -> None:
        validate_params(self)


@dataclass(frozen=True)
class NodeParams:
    """Parameters of the ROS node shell (not of the control law)."""

    rate_hz: float = _d("rate_hz")
    state_timeout_s: float = _d("state_timeout_s")
    status_rate_hz: float = _d("status_rate_hz")
    operator_timeout_s: float = _d("operator_timeout_s")

    def __post_init__(self) -> None:
        _check_fields(self, "")


def _group(cls: Any, group: str, flat: Mapping[str, Any]) -> Any:
    return cls(**{f.name: flat[f"{group}.{f.name}"] for f in fields(cls)})


NODE_PASSTHROUGH_KEYS = frozenset({"params_file", "use_sim_time"})
"""Keys the YAML may hold that are handled by rclpy / the node itself, not by this module."""


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------


def param_ranges() -> dict[str, tuple[float, float]]:
    """Dotted key -> (lo, hi) of every parameter (node shell and control law)."""
    return {p.key: (float(p.lo or 0.0), float(p.hi or 0.0)) for p in FILE_SCHEMA}


def _check_fields(obj: Any, prefix: str) -> None:
    for f in fields(obj):
        value = FILE_SCHEMA[prefix + f.name].check(getattr(obj, f.name))
        object.__setattr__(obj, f.name, value)


def _check_order(key_a: str, a: float, key_b: str, b: float, strict: bool = True) -> None:
    ok = a < b if strict else a <= b
    if not ok:
        rel = "<" if strict else "<="
        raise ParameterError(f"parameter '{key_b}' = {b}: needs {key_a} ({a}) {rel} {key_b}")


def validate_params(p: ControllerParams) -> None:
    """Range and type of every field, then the cross-field orderings; ValueError names the key."""
    for group in fields(p):
        _check_fields(getattr(p, group.name), group.name + ".")
    e = p.engine
    _check_order("engine.n_idl_rpm", e.n_idl_rpm, "engine.n_max_rpm", e.n_max_rpm)
    for mode in ("normal", "optimal"):
        r: RegulationParams = getattr(p, mode)
        _check_order(
            "engine.n_idl_rpm", e.n_idl_rpm, f"{mode}.n_pump_start_rpm", r.n_pump_start_rpm, False
        )
        _check_order(f"{mode}.n_pump_start_rpm", r.n_pump_start_rpm, f"{mode}.n_ps_rpm", r.n_ps_rpm)
        _check_order(f"{mode}.n_ps_rpm", r.n_ps_rpm, f"{mode}.n_motor_end_rpm", r.n_motor_end_rpm)
        _check_order(
            "d8.min_displacement_ratio",
            p.d8.min_displacement_ratio,
            f"{mode}.motor_min_ratio",
            r.motor_min_ratio,
            False,
        )
    _check_order(
        "manual_shift.joystick_rearm",
        p.manual_shift.joystick_rearm,
        "manual_shift.joystick_threshold",
        p.manual_shift.joystick_threshold,
    )
    _check_order(
        "edc.threshold_current", p.edc.threshold_current, "edc.end_current", p.edc.end_current
    )
    _check_order("edc.end_current", p.edc.end_current, "edc.max_current", p.edc.max_current, False)
    _check_order("d8.start_current", p.d8.start_current, "d8.end_current", p.d8.end_current)
    _check_order("d8.end_current", p.d8.end_current, "d8.max_current", p.d8.max_current, False)


# ---------------------------------------------------------------------------------------------
# the machine: facts of the plant the controller must agree with
# ---------------------------------------------------------------------------------------------


def machine_mismatches(flat: Mapping[str, Any], facts: MachineFacts) -> list[str]:
    """Every controller value of ``flat`` (dotted keys; missing ones are not checked) that
    contradicts the plant's ``facts``, one line each naming both keys."""
    out: list[str] = []
    for key, fact in FOLLOWED_FACTS.items():
        plant = float(getattr(facts, fact))
        if key in flat and not math.isclose(float(flat[key]), plant, rel_tol=1e-12):
            out.append(mismatch("controller", key, float(flat[key]), "differs from", fact, plant))
    for key, fact in BOUNDED_BY_FACTS.items():
        plant = float(getattr(facts, fact))
        if key in flat and float(flat[key]) < plant - 1e-12:
            out.append(mismatch("controller", key, float(flat[key]), "is below", fact, plant))
    for key, fact in CAPPED_BY_FACTS.items():
        plant = float(getattr(facts, fact))
        if key in flat and float(flat[key]) > plant + 1e-12:
            out.append(mismatch("controller", key, float(flat[key]), "is above", fact, plant))
    return out


def params_for_machine(
    flat: Mapping[str, Any], facts: MachineFacts, *, allow_missing: bool = True
) -> ControllerParams:
    """The controller of the machine ``facts``: keys not in ``flat`` take that machine's defaults
    (they follow the plant); a given value that contradicts the plant is refused, naming both
    keys (:class:`MachineMismatch`)."""
    bad = machine_mismatches(flat, facts)
    if bad:
        raise MachineMismatch(bad[0])
    base = params_from_flat(control_schema(facts).defaults(), base=None)
    return params_from_flat(flat, allow_missing=allow_missing, base=base)


# ---------------------------------------------------------------------------------------------
# flat (dotted) dictionaries and YAML
# ---------------------------------------------------------------------------------------------


def params_to_flat(p: ControllerParams) -> dict[str, float]:
    """``{'normal.n_ps_rpm': 1600.0, ...}`` for every control parameter."""
    out: dict[str, float] = {}
    for group in fields(p):
        sub = getattr(p, group.name)
        for f in fields(sub):
            out[f"{group.name}.{f.name}"] = float(getattr(sub, f.name))
    return out


def node_params_to_flat(p: NodeParams) -> dict[str, float]:
    """``{'rate_hz': 100.0, ...}``."""
    return {f.name: float(getattr(p, f.name)) for f in fields(p)}


def param_docs() -> dict[str, str]:
    """Dotted key -> one-line documentation (unit, meaning, allowed) for every parameter."""
    return {p.key: p.description() for p in SCHEMA}


def control_keys() -> list[str]:
    """All dotted control parameter keys."""
    return control_schema().keys()


def params_from_flat(
    flat: Mapping[str, Any], *, allow_missing: bool = False, base: ControllerParams | None = None
) -> ControllerParams:
    """Build and validate a :class:`ControllerParams` from dotted keys.

    Unknown keys raise ``ValueError``.  Missing keys raise ``ValueError`` unless ``allow_missing``,
    in which case they keep the value of ``base`` (default: the thesis defaults).
    """
    schema = control_schema()
    for key in flat:
        if key not in schema:
            raise ParameterError(f"unknown parameter '{key}'")
    if not allow_missing:
        for key in schema.keys():
            if key not in flat:
                raise ParameterError(f"missing parameter '{key}'")
    values = params_to_flat(base) if base is not None else schema.defaults()
    values.update(flat)
    return ControllerParams(**{g: _group(cls, g, values) for g, cls in _group_classes().items()})


def node_params_from_flat(flat: Mapping[str, Any], *, allow_missing: bool = True) -> NodeParams:
    """Build and validate :class:`NodeParams`; missing keys keep their defaults by default."""
    values = NODE_SCHEMA.validate(flat, require_all=not allow_missing)
    return NodeParams(**values)


def split_flat(flat: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split dotted keys into (control keys, node keys); passthrough keys are dropped."""
    control: dict[str, Any] = {}
    node: dict[str, Any] = {}
    for key, value in flat.items():
        if key in NODE_PASSTHROUGH_KEYS:
            continue
        if key in NODE_SCHEMA:
            node[key] = value
        else:
            control[key] = value
    return control, node


def read_section(text: str, node_names: tuple[str, ...], source: str) -> dict[str, Any]:
    """The dotted keys of the first of ``node_names`` found in the parameter file ``text``
    (ParameterError naming ``source``)."""
    doc = parse_yaml(text, source)
    last: ParameterError | None = None
    for name in dict.fromkeys(node_names):
        try:
            return flatten(find_section(doc, name, source))
        except ParameterError as exc:
            if "section" not in str(exc):
                raise
            last = exc
    assert last is not None
    raise last


def file_control_values(path: str | Path, *, check: bool = True) -> dict[str, Any]:
    """The control keys (dotted) that the ``controller_node`` section of the file ``path`` sets,
    checked unless not ``check`` (ParameterError naming the file)."""
    control, _ = split_flat(read_section(read_params_file(path), (NODE_NAME,), str(path)))
    if not check:
        return control
    try:
        params_from_flat(control, allow_missing=True)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None
    return control


def load_params_yaml(
    text: str,
    node_name: str = NODE_NAME,
    *,
    allow_missing: bool = False,
    source: str = "parameter file",
    alt_names: tuple[str, ...] = (),
) -> tuple[ControllerParams, NodeParams]:
    """Parse a ROS 2 params YAML text (``node: {ros__parameters: {...}}``)."""
    flat = read_section(text, (node_name, *alt_names), source)
    control, node = split_flat(flat)
    return (
        params_from_flat(control, allow_missing=allow_missing),
        node_params_from_flat(node),
    )


def read_params_file(path: str | Path) -> str:
    """The text of a parameter file, or ParameterError naming it (missing, unreadable)."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ParameterError(f"{path}: cannot read the parameter file ({reason})") from None


def load_params_file(
    path: str | Path,
    node_name: str = NODE_NAME,
    *,
    allow_missing: bool = False,
    alt_names: tuple[str, ...] = (),
) -> tuple[ControllerParams, NodeParams]:
    """Read and validate ``config/controller.yaml`` (or any file in that layout); a file that
    cannot be read or parsed is a ``ValueError`` too (one line for the user, naming the file)."""
    text = read_params_file(path)
    return load_params_yaml(
        text, node_name, allow_missing=allow_missing, source=str(path), alt_names=alt_names
    )


def default_params_path() -> Path:
    """The package's ``config/controller.yaml``: installed share dir, else the source tree."""
    try:
        import importlib

        packages = importlib.import_module("ament_index_python.packages")
        share = Path(packages.get_package_share_directory("mwm_hst_controller"))
        candidate = share / "config" / "controller.yaml"
        if candidate.is_file():
            return candidate
    except Exception:  # noqa: BLE001 - ament_index missing or package not installed
        pass
    return Path(__file__).resolve().parents[2] / "config" / "controller.yaml"


# ---------------------------------------------------------------------------------------------
# SI constants used by the law
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RegulationLine:
    """One drive mode's regulation line in SI units."""

    n_pump_start: float  # [rad/s]
    n_ps: float  # [rad/s]
    n_motor_end: float  # [rad/s]
    motor_min_ratio: float  # [1]

    @classmethod
    def from_params(cls, r: RegulationParams) -> RegulationLine:
        return cls(
            n_pump_start=r.n_pump_start_rpm * RPM,
            n_ps=r.n_ps_rpm * RPM,
            n_motor_end=r.n_motor_end_rpm * RPM,
            motor_min_ratio=r.motor_min_ratio,
        )


# ---------------------------------------------------------------------------------------------
# writing a params file, the README table, --help
# ---------------------------------------------------------------------------------------------

GROUP_TITLES = {
    "engine": "Engine speed demand n_DE = n_idl + (n_max - n_idl) * lever (thesis eq. 4.6)",
    "normal": "Normal drive mode (Fig. 5.3): accelerator pedal sets n_DE; displacements follow "
    "the MEASURED engine speed",
    "optimal": "Optimal drive mode (Fig. 5.5): joystick (forward part) sets n_DE; n_ps 1100 "
    "found by simulation",
    "manual_shift": "Operator gear shift (normal mode; optimal mode with work mode: buttons only)",
    "auto_shift": "Automatic gear shift (optimal mode; work mode blocks it: the gear is kept)",
    "direction": "Travel direction forward / neutral / reverse",
    "brake": "Brake pedal: 0..inching_end inching (pump taken back = HST braking), then the "
    "service brakes; standstill hold",
    "edc": "H1 A3 EDC pump control, 24 V (Table 5.1): solenoid A forward, B reverse; 0 A = "
    "neutral (safe)",
    "d8": "S51 D8 motor control, 24 V (Table 5.2): start current = MAXIMUM displacement; 0 A = "
    "maximum (safe)",
    "stroke": "Stroke monitor: measured pump/motor displacement against a model of the servos "
    "driven by the commanded currents; not following -> safe state",
    "pwm_driver": "PWM current driver of the solenoids: duty = I * R(T) / U_supply",
}

YAML_HEADER = (
    "Parameters of the HST controller node (mwm_hst_controller); defaults from the thesis,",
    "chapter 5, and from the plant's machine description (mwm_plant.machine: idle and",
    "maximum engine speed, motor minimum displacement ratio). A ROS 2 params file:",
    "`--ros-args --params-file controller.yaml`. Nested groups become dotted parameter",
    "names (normal.n_ps_rpm). Units: SI unless the key says otherwise (_rpm = 1/min,",
    "_c = degC). GENERATED from mwm_hst_controller.control.params.SCHEMA: do not edit;",
    "regenerate with `python ros2_ws/gen_docs.py --write`.",
)


def render_params_yaml(
    params: ControllerParams | None = None,
    node: NodeParams | None = None,
    node_name: str = NODE_NAME,
) -> str:
    """A commented ROS 2 params file holding ``params`` (default: the thesis defaults)."""
    values = {
        **node_params_to_flat(node if node is not None else NodeParams()),
        **params_to_flat(params if params is not None else ControllerParams()),
    }
    schema = Schema(node_name, FILE_SCHEMA, TITLE)
    return schema.to_yaml(values, YAML_HEADER, GROUP_TITLES)


USAGE = "usage: ros2 run mwm_hst_controller controller_node [--ros-args -p KEY:=VALUE ...]"
"""The first line of ``controller_node --help`` (``SCHEMA.help_text(USAGE)``)."""


@lru_cache(maxsize=1)
def _group_classes() -> dict[str, Any]:
    """Group name -> its dataclass, from the annotations of :class:`ControllerParams`."""
    return dict(get_type_hints(ControllerParams))
