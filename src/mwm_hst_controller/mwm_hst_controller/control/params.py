"""Parameter set of the HST controller (plain Python, no ROS).

Every control characteristic of the thesis (chapter 5, Tables 5.1-5.3, eq. 4.6) is one field of
a frozen dataclass, grouped like the YAML file ``config/controller.yaml``::

    controller_node:
      ros__parameters:
        rate_hz: 100.0            # node keys (NodeParams)
        engine:
          n_idl_rpm: 850.0        # control keys (ControllerParams), dotted name engine.n_idl_rpm
        ...

Field names carry their unit when it is not SI (``_rpm``, ``_c`` for degrees Celsius); the law
itself works in SI (rad/s) through :class:`LawConstants`.  Every field has a documented range;
:func:`params_from_flat` raises ``ValueError`` naming the dotted key for an unknown key, a missing
key, a wrong type or a value out of range, and for violated cross-field orderings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

RPM = 2.0 * math.pi / 60.0
"""[rad/s] per [1/min]."""


def _f(default: float, lo: float, hi: float, doc: str) -> Any:
    """A float field with its range and documentation in the metadata."""
    return field(default=default, metadata={"range": (lo, hi), "doc": doc})


# ---------------------------------------------------------------------------------------------
# groups
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EngineParams:
    """Engine speed demand n_DE = n_idl + (n_max - n_idl) * lever (thesis eq. 4.6)."""

    n_idl_rpm: float = _f(850.0, 300.0, 3000.0, "[1/min] idle speed n_idl (Table A.1: 850)")
    n_max_rpm: float = _f(2400.0, 500.0, 4000.0, "[1/min] maximum speed n_max (Table A.1: 2400)")


@dataclass(frozen=True)
class RegulationParams:
    """Pump/motor displacement vs. measured engine speed of one drive mode (Figures 5.3, 5.5).

    Primary regulation: pump ratio 0 -> 1 linearly from n_pump_start to n_ps (motor at maximum).
    Secondary regulation: motor ratio 1 -> motor_min_ratio linearly from n_ps to n_motor_end
    (pump at maximum).  Never both at once.
    """

    n_pump_start_rpm: float = _f(
        850.0, 300.0, 3000.0, "[1/min] start of primary regulation (pump ratio 0)"
    )
    n_ps_rpm: float = _f(
        1600.0, 300.0, 4000.0, "[1/min] n_ps: pump at full, start of secondary regulation"
    )
    n_motor_end_rpm: float = _f(
        2400.0, 300.0, 5000.0, "[1/min] end of secondary regulation (motor at motor_min_ratio)"
    )
    motor_min_ratio: float = _f(
        0.4, 0.05, 1.0, "[1] smallest motor displacement ratio used by the secondary regulation"
    )


@dataclass(frozen=True)
class ManualShiftParams:
    """Operator gear shift (normal mode; optimal mode with work mode on: buttons only)."""

    joystick_threshold: float = _f(
        0.8, 0.1, 1.0, "[1] normal mode: joystick beyond +/- this is a gear up/down request"
    )
    joystick_rearm: float = _f(
        0.5, 0.0, 1.0, "[1] the joystick must return inside +/- this before the next request"
    )
    downshift_max_speed: float = _f(
        2.5, 0.0, 50.0, "[m/s] 2->1 refused above this speed (motor overspeed in gear 1)"
    )


@dataclass(frozen=True)
class AutoShiftParams:
    """Automatic gear shift of the optimal drive mode (blocked by work mode)."""

    upshift_motor_ratio: float = _f(
        0.75, 0.05, 1.0, "[1] 1->2 when the motor ratio is at or below this (secondary regulation)"
    )
    upshift_engine_speed_rpm: float = _f(
        1500.0, 300.0, 5000.0, "[1/min] ... and the engine speed at or above this"
    )
    downshift_pump_ratio: float = _f(
        0.6, 0.0, 1.0, "[1] 2->1 when the motor is at maximum and the pump demand at or below this"
    )
    downshift_max_speed: float = _f(
        2.5, 0.0, 50.0, "[m/s] ... and the vehicle speed at or below this (motor overspeed)"
    )
    dwell_s: float = _f(1.0, 0.0, 60.0, "[s] a shift condition must hold this long")
    min_interval_s: float = _f(3.0, 0.0, 600.0, "[s] minimum time between two shift requests")


@dataclass(frozen=True)
class DirectionParams:
    """Forward / neutral / reverse selection."""

    change_max_speed: float = _f(
        0.5,
        0.0,
        20.0,
        "[m/s] a change against the travel direction is refused above this speed (destroke first)",
    )


@dataclass(frozen=True)
class BrakeParams:
    """Brake pedal map (inching + service brakes) and standstill hold."""

    inching_end: float = _f(
        0.3, 0.01, 0.99, "[1] pedal 0..inching_end takes the pump back (HST braking)"
    )
    front_max_torque: float = _f(8000.0, 0.0, 1.0e5, "[N m] front service brake torque at pedal 1")
    rear_max_torque: float = _f(8000.0, 0.0, 1.0e5, "[N m] rear service brake torque at pedal 1")
    hold_torque: float = _f(
        3000.0, 0.0, 1.0e5, "[N m] standstill hold torque per axle (15 % slope: >= 2550)"
    )
    hold_speed: float = _f(0.05, 0.0, 5.0, "[m/s] hold brake only below this speed")
    hold_release_pump_ratio: float = _f(
        0.05, 0.0, 1.0, "[1] hold brake stays on while |pump demand| is below this"
    )
    demand_zero: float = _f(
        0.01, 0.0, 0.5, "[1] a speed lever (pedal/joystick) at or below this is zero demand"
    )


@dataclass(frozen=True)
class EdcParams:
    """H1 A3 EDC pump control, 24 V (Table 5.1); one solenoid per direction."""

    threshold_current: float = _f(0.350, 0.0, 3.0, "[A] threshold current (zero displacement)")
    end_current: float = _f(0.820, 0.0, 3.0, "[A] end current (full displacement)")
    max_current: float = _f(0.920, 0.0, 3.0, "[A] maximum current, never exceeded")
    pwm_frequency_hz: float = _f(100.0, 70.0, 200.0, "[Hz] PWM frequency (range 70..200)")
    resistance_20c: float = _f(14.20, 0.1, 1000.0, "[Ohm] coil resistance at 20 degC")
    resistance_80c: float = _f(17.52, 0.1, 1000.0, "[Ohm] coil resistance at 80 degC")


@dataclass(frozen=True)
class D8Params:
    """S51 D8 motor control, 24 V (Table 5.2); no current = maximum displacement (safe)."""

    start_current: float = _f(0.320, 0.0, 3.0, "[A] start current (maximum displacement)")
    end_current: float = _f(0.594, 0.0, 3.0, "[A] end current (minimum displacement)")
    max_current: float = _f(0.750, 0.0, 3.0, "[A] maximum current, never exceeded")
    min_displacement_ratio: float = _f(
        0.4, 0.05, 1.0, "[1] motor ratio at the end current; must equal the plant's minimum"
    )
    pwm_frequency_hz: float = _f(100.0, 100.0, 200.0, "[Hz] PWM frequency (range 100..200)")
    resistance_20c: float = _f(21.2, 0.1, 1000.0, "[Ohm] coil resistance at 20 degC")
    temp_coefficient: float = _f(
        0.00393, 0.0, 0.01, "[1/K] resistance temperature coefficient (copper; datasheet: NA)"
    )


@dataclass(frozen=True)
class DriverParams:
    """PWM output stage (current driver) supplying the solenoids."""

    supply_voltage: float = _f(24.0, 1.0, 60.0, "[V] driver supply voltage")
    coil_temperature_c: float = _f(20.0, -40.0, 150.0, "[degC] coil temperature")


def _normal_regulation() -> RegulationParams:
    return RegulationParams(n_ps_rpm=1600.0)


def _optimal_regulation() -> RegulationParams:
    return RegulationParams(n_ps_rpm=1100.0)


@dataclass(frozen=True)
class ControllerParams:
    """The complete parameter set of the control law and the output stage."""

    engine: EngineParams = field(default_factory=EngineParams)
    normal: RegulationParams = field(default_factory=_normal_regulation)
    optimal: RegulationParams = field(default_factory=_optimal_regulation)
    manual_shift: ManualShiftParams = field(default_factory=ManualShiftParams)
    auto_shift: AutoShiftParams = field(default_factory=AutoShiftParams)
    direction: DirectionParams = field(default_factory=DirectionParams)
    brake: BrakeParams = field(default_factory=BrakeParams)
    edc: EdcParams = field(default_factory=EdcParams)
    d8: D8Params = field(default_factory=D8Params)
    pwm_driver: DriverParams = field(default_factory=DriverParams)

    def __post_init__(self) -> None:
        validate_params(self)


@dataclass(frozen=True)
class NodeParams:
    """Parameters of the ROS node shell (not of the control law)."""

    rate_hz: float = _f(100.0, 1.0, 1000.0, "[Hz] control / ActuatorCommand rate")
    state_timeout_s: float = _f(
        0.2, 0.001, 60.0, "[s] no MachineState for this long -> safe output, diagnostics ERROR"
    )
    status_rate_hz: float = _f(
        10.0, 1.0, 10.0, "[Hz] rate of controller_status and diagnostics (1..10)"
    )
    operator_timeout_s: float = _f(
        1.0,
        0.0,
        60.0,
        "[s] no OperatorInput for this long -> neutral, hold brake, park brake (0 = never)",
    )

    def __post_init__(self) -> None:
        _check_fields(self, "")


NODE_PASSTHROUGH_KEYS = frozenset({"params_file", "use_sim_time"})
"""Keys the YAML may hold that are handled by rclpy / the node itself, not by this module."""


# ---------------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------------


def _check_value(key: str, value: Any, lo: float, hi: float) -> float:
    """Type and range check of one float parameter; ints are accepted and converted."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(_not_a_number(key, value, (lo, hi)))
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"parameter '{key}': not finite ({v})")
    if not lo <= v <= hi:
        raise ValueError(f"parameter '{key}' = {v} out of range [{lo}, {hi}]")
    return v


def _not_a_number(key: str, value: Any, rng: tuple[float, float] | None) -> str:
    allowed = f" in [{rng[0]}, {rng[1]}]" if rng is not None else ""
    return f"parameter '{key}': expected a number{allowed}, got {value!r}"


def param_ranges() -> dict[str, tuple[float, float]]:
    """Dotted key -> (lo, hi) of every parameter (node shell and control law)."""
    out = {f.name: f.metadata["range"] for f in fields(NodeParams)}
    for group in fields(ControllerParams):
        for f in fields(getattr(ControllerParams(), group.name)):
            out[f"{group.name}.{f.name}"] = f.metadata["range"]
    return out


def _check_fields(obj: Any, prefix: str) -> None:
    for f in fields(obj):
        lo, hi = f.metadata["range"]
        value = _check_value(prefix + f.name, getattr(obj, f.name), lo, hi)
        object.__setattr__(obj, f.name, value)


def _check_order(key_a: str, a: float, key_b: str, b: float, strict: bool = True) -> None:
    ok = a < b if strict else a <= b
    if not ok:
        rel = "<" if strict else "<="
        raise ValueError(f"parameter '{key_b}' = {b}: needs {key_a} ({a}) {rel} {key_b}")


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
# flat (dotted) dictionaries and YAML
# ---------------------------------------------------------------------------------------------


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts -> dotted keys, as ROS 2 turns a params YAML into parameter names."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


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
    """Dotted key -> one-line documentation (unit, meaning) for every parameter."""
    docs: dict[str, str] = {}
    for f in fields(NodeParams):
        docs[f.name] = str(f.metadata["doc"])
    for group in fields(ControllerParams):
        sub = getattr(ControllerParams(), group.name)
        assert is_dataclass(sub)
        for f in fields(sub):
            docs[f"{group.name}.{f.name}"] = str(f.metadata["doc"])
    return docs


def control_keys() -> list[str]:
    """All dotted control parameter keys."""
    return list(params_to_flat(ControllerParams()))


def params_from_flat(
    flat: Mapping[str, Any], *, allow_missing: bool = False, base: ControllerParams | None = None
) -> ControllerParams:
    """Build and validate a :class:`ControllerParams` from dotted keys.

    Unknown keys raise ``ValueError``.  Missing keys raise ``ValueError`` unless ``allow_missing``,
    in which case they keep the value of ``base`` (default: the thesis defaults).
    """
    base = base if base is not None else ControllerParams()
    known = params_to_flat(base)
    for key in flat:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}'")
    if not allow_missing:
        for key in known:
            if key not in flat:
                raise ValueError(f"missing parameter '{key}'")
    groups: dict[str, dict[str, Any]] = {}
    for key, default in known.items():
        group, name = key.split(".", 1)
        raw = flat.get(key, default)
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise ValueError(_not_a_number(key, raw, param_ranges().get(key)))
        groups.setdefault(group, {})[name] = raw
    kwargs: dict[str, Any] = {}
    for group_field in fields(ControllerParams):
        cls = type(getattr(base, group_field.name))
        kwargs[group_field.name] = cls(**groups[group_field.name])
    return ControllerParams(**kwargs)


def node_params_from_flat(flat: Mapping[str, Any], *, allow_missing: bool = True) -> NodeParams:
    """Build and validate :class:`NodeParams`; missing keys keep their defaults by default."""
    names = {f.name for f in fields(NodeParams)}
    for key in flat:
        if key not in names:
            raise ValueError(f"unknown parameter '{key}'")
    if not allow_missing:
        for key in names:
            if key not in flat:
                raise ValueError(f"missing parameter '{key}'")
    for key, raw in flat.items():
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise ValueError(_not_a_number(key, raw, param_ranges().get(key)))
    return NodeParams(**dict(flat))


def _find_node_section(doc: Mapping[str, Any], node_name: str) -> Mapping[str, Any]:
    candidates = [node_name, "/" + node_name, "/**"]
    for key in candidates:
        if key in doc:
            section = doc[key]
            break
    else:
        matches = [k for k in doc if isinstance(k, str) and k.endswith("/" + node_name)]
        if not matches:
            raise ValueError(f"no '{node_name}' section in the parameter file")
        section = doc[matches[0]]
    if not isinstance(section, Mapping) or "ros__parameters" not in section:
        raise ValueError(f"'{node_name}' section has no 'ros__parameters'")
    params = section["ros__parameters"]
    if not isinstance(params, Mapping):
        raise ValueError(f"'{node_name}.ros__parameters' is not a mapping")
    return params


def split_flat(flat: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split dotted keys into (control keys, node keys); passthrough keys are dropped."""
    node_names = {f.name for f in fields(NodeParams)}
    control: dict[str, Any] = {}
    node: dict[str, Any] = {}
    for key, value in flat.items():
        if key in NODE_PASSTHROUGH_KEYS:
            continue
        if key in node_names:
            node[key] = value
        else:
            control[key] = value
    return control, node


def load_params_yaml(
    text: str, node_name: str = "controller_node", *, allow_missing: bool = False
) -> tuple[ControllerParams, NodeParams]:
    """Parse a ROS 2 params YAML text (``node: {ros__parameters: {...}}``)."""
    import yaml  # local import: only the loader needs PyYAML

    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        context, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
        if context and cmark is not None:  # e.g. "while parsing a flow sequence" from line 3
            problem += f" ({context} from line {cmark.line + 1})"
        raise ValueError(f"not valid YAML{where}: {problem}") from None
    if not isinstance(doc, Mapping):
        raise ValueError("parameter file is not a YAML mapping")
    flat = flatten(_find_node_section(doc, node_name))
    control, node = split_flat(flat)
    return (
        params_from_flat(control, allow_missing=allow_missing),
        node_params_from_flat(node),
    )


def load_params_file(
    path: str | Path, node_name: str = "controller_node", *, allow_missing: bool = False
) -> tuple[ControllerParams, NodeParams]:
    """Read and validate ``config/controller.yaml`` (or any file in that layout); a file that
    cannot be read or parsed is a ``ValueError`` too (one line for the user)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ValueError(f"cannot read the parameter file: {reason}") from None
    return load_params_yaml(text, node_name, allow_missing=allow_missing)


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
# writing a params file
# ---------------------------------------------------------------------------------------------

_GROUP_TITLES = {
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
    "pwm_driver": "PWM current driver of the solenoids: duty = I * R(T) / U_supply",
}


def render_params_yaml(
    params: ControllerParams | None = None,
    node: NodeParams | None = None,
    node_name: str = "controller_node",
) -> str:
    """A commented ROS 2 params file holding ``params`` (default: the thesis defaults)."""
    params = params if params is not None else ControllerParams()
    node = node if node is not None else NodeParams()
    docs = param_docs()
    lines = [
        "# Parameters of the HST controller node (mwm_hst_controller); defaults from the thesis,",
        "# chapter 5. A ROS 2 params file: `--ros-args --params-file controller.yaml`. Nested",
        "# groups become dotted parameter names (normal.n_ps_rpm). Write every number as a float.",
        "# Units: SI unless the key says otherwise (_rpm = 1/min, _c = degC).",
        "# Generated by mwm_hst_controller.control.params.render_params_yaml().",
        f"{node_name}:",
        "  ros__parameters:",
        "    # --- node shell ---",
    ]
    for f in fields(node):
        lines.append(f"    {f.name}: {float(getattr(node, f.name))!r}  # {docs[f.name]}")
    for group in fields(params):
        sub = getattr(params, group.name)
        lines.append(f"    # --- {_GROUP_TITLES.get(group.name, group.name)} ---")
        lines.append(f"    {group.name}:")
        for f in fields(sub):
            key = f"{group.name}.{f.name}"
            lines.append(f"      {f.name}: {float(getattr(sub, f.name))!r}  # {docs[key]}")
    return "\n".join(lines) + "\n"
