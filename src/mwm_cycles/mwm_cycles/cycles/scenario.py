"""Scenario files: the working cycle as YAML, loaded and validated with line-numbered errors.

A scenario is a sequence of *segments* driven one after the other. Each segment carries its piece
of the route (slope, surface) and the operator's demands (direction, engine speed or lever
position, gear, a stop mark at its end); *events* put a loading force or a payload on the machine
over a stretch of the path or a time window. The format is documented key by key in the package
README ("Scenario format"); every key, its unit and its default is also in ``SEGMENT_KEYS``,
``EVENT_KEYS`` and ``TOP_KEYS`` below, which the validator enforces.

Positions along the route are *path* positions: the length of path driven since the start, in
either direction (a forward leg of 15 m followed by a reverse leg of 15 m ends at path 30 m),
like ``MachineState.distance``. Slopes are given in the machine's forward direction, the plant's
convention (positive = uphill when driving forward), so a reverse leg over the same ground keeps
the sign.

Errors: :class:`ScenarioError` whose message starts with ``FILE:LINE:`` and names the key.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from mwm_common.faults import ScheduledFault
from mwm_plant.machine import default_facts
from mwm_plant.physics import TERRAINS

from .expect import Expectation, parse_expect
from .replay import ReplaySource, parse_replay
from .scenario_faults import parse_faults_list
from .thesis import ThesisRef, lookup

DRIVE_MODES = ("normal", "optimal")
DIRECTIONS = {"forward": 1, "reverse": -1, "neutral": 0}
SCENARIO_SUFFIXES = (".yaml", ".yml")
MAX_SLOPE_PCT = 60.0  # |slope| < 0.6 rad (WorkEnvironment); 60 % = 0.54 rad

# ---------------------------------------------------------------------------------------------
# located YAML: dicts and lists that remember the line of each entry
# ---------------------------------------------------------------------------------------------


class ScenarioError(ValueError):
    """An invalid scenario file; the message is ``FILE:LINE: problem``."""


class LDict(dict[str, Any]):
    """A YAML mapping with the 1-based line of itself (``line``) and of each value (``lines``)."""

    line: int = 0
    lines: dict[str, int]
    source: str = "<string>"
    key_sources: dict[str, str]

    def line_of(self, key: str) -> int:
        return self.lines.get(key, self.line)

    def where(self, key: str | None = None) -> tuple[str, int]:
        """(file, line) of the value under ``key`` (of the mapping itself for None)."""
        if key is None or key not in self.lines:
            return self.source, self.line
        return getattr(self, "key_sources", {}).get(key, self.source), self.lines[key]


class LList(list[Any]):
    """A YAML sequence with the line of itself and of each item."""

    line: int = 0
    lines: list[int]
    source: str = "<string>"


class _LineLoader(yaml.SafeLoader):
    """SafeLoader building LDict / LList with node marks (``start_mark.line + 1``)."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> LDict:
    loader.flatten_mapping(node)
    out = LDict()
    out.line = node.start_mark.line + 1
    out.lines = {}
    out.source = str(loader.name)
    out.key_sources = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            raise ScenarioError(
                f"{loader.name}:{key_node.start_mark.line + 1}: keys must be names, got {key!r}"
            )
        if key in out:
            raise ScenarioError(
                f"{loader.name}:{key_node.start_mark.line + 1}: duplicate key '{key}' "
                f"(first on line {out.lines[key]})"
            )
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = value_node.start_mark.line + 1
    return out


def _construct_sequence(loader: _LineLoader, node: yaml.SequenceNode) -> LList:
    out = LList(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.lines = [child.start_mark.line + 1 for child in node.value]
    out.source = str(loader.name)
    return out


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def load_yaml(text: str, source: str) -> Any:
    """Parse YAML into LDict/LList; syntax errors become ScenarioError with the line."""

    class _Named(_LineLoader):
        pass

    loader = _Named(text)
    loader.name = source
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 0
        problem = exc.problem or exc.context or "invalid YAML"
        raise ScenarioError(f"{source}:{line}: YAML syntax error: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}:0: YAML error: {exc}") from None
    finally:
        loader.dispose()


# ---------------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OperatorSettings:
    """How the operator drives (see operator.py); every field can be set in ``operator:``."""

    # the lever scale (what the tachometer shows at lever 0 and 1): the packaged plant's idle
    # and maximum engine speed (mwm_plant.machine)
    idle_rpm: float = field(default_factory=lambda: default_facts().idle_speed_rpm)
    max_rpm: float = field(default_factory=lambda: default_facts().max_speed_rpm)
    ramp_s: float = 0.5  # time to move the lever over its full travel
    comfort_decel_m_s2: float = 0.6  # planned deceleration towards a stop mark
    approach_speed_m_s: float = 0.35  # final-approach (creep) speed
    approach_distance_m: float = 1.2  # the final approach starts this far before the mark
    stop_tolerance_m: float = 0.08  # full brake when this close to the mark
    standstill_speed_m_s: float = 0.03  # below this the machine counts as standing
    brake_gain: float = 1.0  # [1/(m/s)] brake pedal per m/s above target + threshold
    brake_threshold_m_s: float = 0.15  # the brake is used only this much above the target
    brake_time_constant_s: float = 0.3  # the foot: brake pedal lag
    lever_gain: float = 2.0  # [1/(m/s) /s] lever rate per m/s of speed error
    tachometer_trim: bool = False  # trim the lever until the tachometer reads the demand
    trim_rate_per_s: float = 0.05  # [1/s] largest lever trim rate of the tachometer trim
    shift_pulse_s: float = 0.2  # how long a gear button is held
    reverse_pause_s: float = 0.5  # standstill before engaging the other direction


@dataclass(frozen=True)
class Segment:
    """One piece of the cycle: its ground and the operator's demands while on it."""

    index: int
    name: str
    length_m: float | None  # path length; the segment ends at its mark
    duration_s: float | None  # or: the segment ends after this time
    slope_pct: float  # grade in %, forward direction
    surface: str
    rolling_resistance: float  # < 0: the surface's own
    direction: int  # +1 forward, -1 reverse, 0 neutral
    lever: float | None  # accelerator pedal (normal) / joystick (optimal) position 0..1
    engine_speed_rpm: float | None  # or: the demanded engine speed, via the operator's scale
    ramp_s: float | None  # lever travel time for this segment (None: the operator's)
    gear: str  # "1", "2" or "auto"
    shift_at_s: float  # time after the segment start at which the operator shifts
    stop: bool  # stop at the end (at the mark for length segments)
    dwell_s: float  # standstill after the stop (loading, unloading)
    brake: float  # brake pedal held throughout the segment (0..1)
    line: int

    @property
    def slope_rad(self) -> float:
        return math.atan(self.slope_pct / 100.0)


@dataclass(frozen=True)
class Event:
    """A work event: loading force and/or payload over a path stretch or a time window."""

    index: int
    name: str
    loading_force_n: float
    payload_kg: float
    basis: str  # "path" (from_m/to_m) or "time" (from_s/to_s)
    start: float
    end: float  # math.inf: until the end of the cycle
    line: int

    def active(self, route_s: float, t: float) -> bool:
        x = route_s if self.basis == "path" else t
        return self.start <= x < self.end


@dataclass(frozen=True)
class Scenario:
    name: str
    title: str
    description: str
    drive_mode: str
    time_limit_s: float
    operator: OperatorSettings
    segments: tuple[Segment, ...]
    events: tuple[Event, ...]
    thesis: ThesisRef | None = None
    parameters: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<string>"
    faults: tuple[ScheduledFault, ...] = ()  # scenario_faults.py
    expect: tuple[Expectation, ...] = ()  # the verdicts (expect.py)
    replay: ReplaySource | None = None  # a recorded drive played back (replay.py)

    def with_drive_mode(self, mode: str | None) -> Scenario:
        if mode is None or mode == self.drive_mode:
            return self
        if mode not in DRIVE_MODES:
            raise ValueError(f"drive mode must be one of {DRIVE_MODES}, got {mode!r}")
        return replace(self, drive_mode=mode)

    @property
    def route_length_m(self) -> float:
        """Sum of the segment lengths (time-based segments count 0)."""
        return sum(s.length_m or 0.0 for s in self.segments)


# ---------------------------------------------------------------------------------------------
# the schema: key -> (kind, default, doc); kind: number/int/bool/str/choice
# ---------------------------------------------------------------------------------------------

TOP_KEYS: dict[str, str] = {
    "name": "scenario name (default: the file name without .yaml)",
    "title": "one-line title",
    "description": "free text",
    "extends": "base scenario (name or path) whose keys this file overrides",
    "parameters": "mapping of names to numbers/strings; '$name' in a value is replaced",
    "drive_mode": "normal | optimal (default normal; mwm-sim --drive-mode overrides)",
    "surface": "default surface of the segments (default field_path_dry)",
    "rolling_resistance": "default f_r override of the segments, < 0 = the surface's (default -1)",
    "time_limit_s": "[s] the run is aborted after this machine time (default 900)",
    "thesis": "{table: '6.1', row: '1500'}: the thesis' numbers to compare with",
    "operator": "operator model settings (see OperatorSettings)",
    "segments": "list of segments (at least one)",
    "events": "list of work events (optional)",
    "faults": "list of faults by time, path position or trigger (optional; 'Fault injection')",
    "expect": "list of expectations: the test's verdict on the run (expect.py)",
    "replay": "{recording: PATH} or {can_log: PATH}: play a recorded drive back (replay.py)",
}

SEGMENT_KEYS: dict[str, str] = {
    "name": "label of the segment (default 'segment N')",
    "length_m": "[m] path length; the segment ends at its mark (> 0)",
    "duration_s": "[s] or: the segment ends after this time (> 0)",
    "slope_pct": "[%] grade in the machine's forward direction, |.| <= 60 (default 0)",
    "surface": "terrain name (default: the scenario's surface)",
    "rolling_resistance": "f_r override, < 0 = the surface's (default: the scenario's)",
    "direction": "forward | reverse | neutral (default forward)",
    "pedal": "[1] speed lever 0..1: accelerator pedal (normal) / joystick (optimal)",
    "engine_speed_rpm": "[1/min] or: demanded engine speed, set with the operator's lever scale",
    "ramp_s": "[s] lever travel time 0..1 for this segment (default: operator.ramp_s)",
    "gear": "1 | 2 | auto (default auto)",
    "shift_at_s": "[s] after the segment start, the operator shifts (default 0; auto: 4)",
    "stop": "stop at the end: at the mark (length_m) or anywhere (duration_s) (default false)",
    "dwell_s": "[s] standstill after the stop, e.g. loading (default 0; needs stop)",
    "brake": "[1] brake pedal held over the segment 0..1 (default 0)",
}

EVENT_KEYS: dict[str, str] = {
    "name": "label of the event",
    "loading_force_n": "[N] loading (digging) force against travel while active, >= 0",
    "payload_kg": "[kg] payload carried while active, >= 0",
    "from_m": "[m] path position where the event starts",
    "to_m": "[m] path position where it ends (default: end of the cycle)",
    "from_s": "[s] or: machine time where it starts",
    "to_s": "[s] time where it ends (default: end of the cycle)",
}

OPERATOR_KEYS: dict[str, str] = {
    "idle_rpm": "[1/min] engine speed at lever 0 on the operator's scale (plant's idle speed)",
    "max_rpm": "[1/min] engine speed at lever 1 (plant's engine.max_speed_rpm)",
    "ramp_s": "[s] lever travel time over 0..1 (0.5)",
    "comfort_decel_m_s2": "[m/s^2] planned deceleration towards a stop mark (0.6)",
    "approach_speed_m_s": "[m/s] final approach (creep) speed (0.35)",
    "approach_distance_m": "[m] final approach starts this far before the mark (1.2)",
    "stop_tolerance_m": "[m] full brake when this close to the mark (0.08)",
    "standstill_speed_m_s": "[m/s] below this the machine counts as standing (0.03)",
    "brake_gain": "[1/(m/s)] brake pedal per m/s above the target + threshold (1.0)",
    "brake_threshold_m_s": "[m/s] the brake is used only this much above the target (0.15)",
    "brake_time_constant_s": "[s] lag of the foot on the brake pedal (0.3)",
    "lever_gain": "[1/(m/s)/s] lever rate per m/s of speed error (2.0)",
    "tachometer_trim": "trim the lever until the tachometer reads the demand (false)",
    "trim_rate_per_s": "[1/s] largest lever rate of the tachometer trim (0.05)",
    "shift_pulse_s": "[s] how long a gear button is held (0.2)",
    "reverse_pause_s": "[s] standstill before engaging the other direction (0.5)",
}

_PARAM_RE = re.compile(r"^\$\{?([A-Za-z_][A-Za-z0-9_]*)\}?$")
_PARAM_IN_TEXT = re.compile(r"\$\{?([A-Za-z_][A-Za-z0-9_]*)\}?")


def _fmt_param(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


class _Ctx:
    """Validation context: the file name and the parameters for '$name' substitution."""

    def __init__(self, source: str, params: Mapping[str, Any]) -> None:
        self.source = source
        self.params = params

    def fail(self, d: Any, key: str | None, msg: str) -> ScenarioError:
        """The error for the value ``d[key]`` (for ``d`` itself when key is None)."""
        if isinstance(d, LDict):
            source, line = d.where(key)
        else:
            source, line = getattr(d, "source", self.source), getattr(d, "line", 0)
        return ScenarioError(f"{source}:{line}: {msg}")

    def value(self, d: LDict, key: str) -> Any:
        v = d[key]
        if isinstance(v, str):
            m = _PARAM_RE.match(v.strip())
            if m:
                name = m.group(1)
                if name not in self.params:
                    raise self.fail(d, key, f"'{key}': unknown parameter '${name}'")
                return self.params[name]
        return v

    def number(
        self,
        d: LDict,
        key: str,
        default: float | None,
        lo: float = -math.inf,
        hi: float = math.inf,
        *,
        lo_open: bool = False,
    ) -> float:
        if key not in d:
            if default is None:
                raise self.fail(d, None, f"missing key '{key}'")
            return default
        v = self.value(d, key)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(d, key, f"'{key}' must be a number, got {v!r}")
        x = float(v)
        if not math.isfinite(x):
            raise self.fail(d, key, f"'{key}' must be finite, got {v!r}")
        if x < lo or x > hi or (lo_open and x <= lo):
            if lo_open:
                bound = f"> {lo:g}" if hi == math.inf else f"in ({lo:g}, {hi:g}]"
            else:
                bound = f"in [{lo:g}, {hi:g}]"
            raise self.fail(d, key, f"'{key}' = {x:g} out of range (must be {bound})")
        return x

    def text(self, d: LDict, key: str, default: str) -> str:
        if key not in d:
            return default
        v = self.value(d, key)
        if not isinstance(v, str | int | float) or isinstance(v, bool):
            raise self.fail(d, key, f"'{key}' must be text, got {v!r}")

        def sub(m: re.Match[str]) -> str:
            name = m.group(1)
            if name not in self.params:
                raise self.fail(d, key, f"'{key}': unknown parameter '${name}'")
            return _fmt_param(self.params[name])

        return _PARAM_IN_TEXT.sub(sub, str(v))

    def boolean(self, d: LDict, key: str, default: bool) -> bool:
        if key not in d:
            return default
        v = self.value(d, key)
        if not isinstance(v, bool):
            raise self.fail(d, key, f"'{key}' must be true or false, got {v!r}")
        return v

    def choice(self, d: LDict, key: str, default: str, choices: Sequence[str]) -> str:
        if key not in d:
            return default
        v = str(self.value(d, key))
        if v not in choices:
            raise self.fail(d, key, f"'{key}' = {v!r} is not one of: {', '.join(choices)}")
        return v

    def mapping(self, v: Any, where: tuple[str, int], what: str) -> LDict:
        if not isinstance(v, LDict):
            raise ScenarioError(f"{where[0]}:{where[1]}: {what} must be a mapping (key: value)")
        return v

    def known(self, d: LDict, keys: Mapping[str, str], what: str) -> None:
        for key in d:
            if key not in keys:
                raise self.fail(d, key, f"unknown key '{key}' in {what} (known: {', '.join(keys)})")


def _operator(ctx: _Ctx, d: LDict) -> OperatorSettings:
    ctx.known(d, OPERATOR_KEYS, "operator")
    o = OperatorSettings()
    vals: dict[str, Any] = {}
    for key in OPERATOR_KEYS:
        if key not in d:
            continue
        if key == "tachometer_trim":
            vals[key] = ctx.boolean(d, key, o.tachometer_trim)
        else:
            vals[key] = ctx.number(d, key, None, 0.0, 1.0e4, lo_open=True)
    out = replace(o, **vals)
    if out.max_rpm <= out.idle_rpm:
        raise ctx.fail(d, "max_rpm", "'max_rpm' must be above 'idle_rpm'")
    return out


def _segment(ctx: _Ctx, d: LDict, i: int, top: Mapping[str, Any]) -> Segment:
    ctx.known(d, SEGMENT_KEYS, f"segment {i + 1}")
    has_len, has_dur = "length_m" in d, "duration_s" in d
    if has_len == has_dur:
        raise ctx.fail(d, None, f"segment {i + 1}: give exactly one of 'length_m' or 'duration_s'")
    length = ctx.number(d, "length_m", None, 0.0, 1.0e5, lo_open=True) if has_len else None
    duration = ctx.number(d, "duration_s", None, 0.0, 1.0e5, lo_open=True) if has_dur else None
    direction = DIRECTIONS[ctx.choice(d, "direction", "forward", tuple(DIRECTIONS))]
    if "pedal" in d and "engine_speed_rpm" in d:
        raise ctx.fail(
            d,
            "engine_speed_rpm",
            f"segment {i + 1}: give 'pedal' or 'engine_speed_rpm', not both",
        )
    lever = ctx.number(d, "pedal", None, 0.0, 1.0) if "pedal" in d else None
    rpm = (
        ctx.number(d, "engine_speed_rpm", None, 300.0, 5000.0) if "engine_speed_rpm" in d else None
    )
    if direction == 0 and (lever or rpm) and has_len:
        raise ctx.fail(d, None, f"segment {i + 1}: a neutral segment cannot cover a length")
    if direction != 0 and lever is None and rpm is None:
        raise ctx.fail(
            d, None, f"segment {i + 1}: a driving segment needs 'pedal' or 'engine_speed_rpm'"
        )
    if has_len and direction == 0:
        raise ctx.fail(d, "length_m", f"segment {i + 1}: neutral segments need duration_s")
    gear = ctx.choice(d, "gear", "auto", ("1", "2", "auto"))
    stop = ctx.boolean(d, "stop", False)
    dwell = ctx.number(d, "dwell_s", 0.0, 0.0, 1.0e4)
    if dwell > 0.0 and not stop:
        raise ctx.fail(d, "dwell_s", f"segment {i + 1}: 'dwell_s' needs 'stop: true'")
    surface = ctx.text(d, "surface", str(top["surface"]))
    if surface not in TERRAINS:
        raise ctx.fail(
            d,
            "surface",
            f"unknown surface '{surface}' (known: {', '.join(sorted(TERRAINS))})",
        )
    return Segment(
        index=i,
        name=ctx.text(d, "name", f"segment {i + 1}"),
        length_m=length,
        duration_s=duration,
        slope_pct=ctx.number(d, "slope_pct", 0.0, -MAX_SLOPE_PCT, MAX_SLOPE_PCT),
        surface=surface,
        rolling_resistance=ctx.number(
            d, "rolling_resistance", float(top["rolling_resistance"]), -1.0, 0.6
        ),
        direction=direction,
        lever=lever,
        engine_speed_rpm=rpm,
        ramp_s=ctx.number(d, "ramp_s", None, 0.0, 60.0) if "ramp_s" in d else None,
        gear=gear,
        shift_at_s=ctx.number(d, "shift_at_s", 4.0 if gear == "auto" else 0.0, 0.0, 1.0e4),
        stop=stop,
        dwell_s=dwell,
        brake=ctx.number(d, "brake", 0.0, 0.0, 1.0),
        line=d.line,
    )


def _event(ctx: _Ctx, d: LDict, i: int) -> Event:
    ctx.known(d, EVENT_KEYS, f"event {i + 1}")
    force = ctx.number(d, "loading_force_n", 0.0, 0.0, 2.0e5)
    payload = ctx.number(d, "payload_kg", 0.0, 0.0, 3.0e4)
    if "loading_force_n" not in d and "payload_kg" not in d:
        raise ctx.fail(d, None, f"event {i + 1}: needs 'loading_force_n' and/or 'payload_kg'")
    path = "from_m" in d or "to_m" in d
    time = "from_s" in d or "to_s" in d
    if path == time:
        raise ctx.fail(
            d,
            None,
            f"event {i + 1}: give a path window (from_m/to_m) or a time window (from_s/to_s)",
        )
    a, b = ("from_m", "to_m") if path else ("from_s", "to_s")
    start = ctx.number(d, a, 0.0, 0.0, 1.0e6)
    end = ctx.number(d, b, math.inf, 0.0, math.inf) if b in d else math.inf
    if end <= start:
        raise ctx.fail(d, b, f"event {i + 1}: '{b}' ({end:g}) must be after '{a}' ({start:g})")
    return Event(
        index=i,
        name=ctx.text(d, "name", f"event {i + 1}"),
        loading_force_n=force,
        payload_kg=payload,
        basis="path" if path else "time",
        start=start,
        end=end,
        line=d.line,
    )


def parse_scenario(
    doc: Any,
    source: str,
    *,
    default_name: str = "scenario",
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Validate a loaded document (LDict from :func:`load_yaml`) into a :class:`Scenario`.

    ``overrides`` replace entries of ``parameters`` (e.g. ``mwm-sim run --set rpm=1800``).
    """
    ctx = _Ctx(source, {})
    top = ctx.mapping(doc, (source, getattr(doc, "line", 1)), "the scenario file")
    ctx.known(top, TOP_KEYS, "the scenario")
    params: dict[str, Any] = {}
    if "parameters" in top:
        pd = ctx.mapping(top["parameters"], top.where("parameters"), "'parameters'")
        for k, v in pd.items():
            if isinstance(v, bool) or not isinstance(v, int | float | str):
                raise ctx.fail(pd, k, f"parameter '{k}' must be a number or text")
            params[k] = v
    for k, v in (overrides or {}).items():
        if k not in params:
            raise ScenarioError(
                f"{top.source}:{top.line}: --set {k}: the scenario has no parameter '{k}' "
                f"(it has: {', '.join(params) or 'none'})"
            )
        params[k] = v
    ctx.params = params
    surface = ctx.text(top, "surface", "field_path_dry")
    if surface not in TERRAINS:
        raise ctx.fail(
            top,
            "surface",
            f"unknown surface '{surface}' (known: {', '.join(sorted(TERRAINS))})",
        )
    defaults = {
        "surface": surface,
        "rolling_resistance": ctx.number(top, "rolling_resistance", -1.0, -1.0, 0.6),
    }
    operator = (
        _operator(ctx, ctx.mapping(top["operator"], top.where("operator"), "'operator'"))
        if "operator" in top
        else OperatorSettings()
    )
    replay = parse_replay(ctx, top)
    if "segments" not in top and replay is not None:
        top["segments"] = replay.segments(top)  # the placeholder that the replay stands in for
    if "segments" not in top:
        raise ctx.fail(top, None, "missing key 'segments' (the list of segments)")
    segs = top["segments"]
    if not isinstance(segs, LList) or not segs:
        raise ctx.fail(top, "segments", "'segments' must be a non-empty list")
    segments = tuple(
        _segment(ctx, ctx.mapping(s, (segs.source, segs.lines[i]), f"segment {i + 1}"), i, defaults)
        for i, s in enumerate(segs)
    )
    events: tuple[Event, ...] = ()
    if "events" in top and top["events"] is not None:
        evs = top["events"]
        if not isinstance(evs, LList):
            raise ctx.fail(top, "events", "'events' must be a list")
        events = tuple(
            _event(ctx, ctx.mapping(e, (evs.source, evs.lines[i]), f"event {i + 1}"), i)
            for i, e in enumerate(evs)
        )
    thesis = None
    if "thesis" in top:
        td = ctx.mapping(top["thesis"], top.where("thesis"), "'thesis'")
        ctx.known(td, {"table": "", "row": ""}, "thesis")
        thesis = ThesisRef(ctx.text(td, "table", ""), ctx.text(td, "row", ""))
        if lookup(thesis) is None:
            raise ctx.fail(
                top, "thesis", f"no thesis numbers for table {thesis.table} row {thesis.row}"
            )
    return Scenario(
        name=ctx.text(top, "name", default_name),
        title=ctx.text(top, "title", ""),
        description=ctx.text(top, "description", "").strip(),
        drive_mode=ctx.choice(top, "drive_mode", "normal", DRIVE_MODES),
        time_limit_s=ctx.number(top, "time_limit_s", 900.0, 0.0, 1.0e6, lo_open=True),
        operator=operator,
        segments=segments,
        events=events,
        thesis=thesis,
        parameters=params,
        source=source,
        faults=parse_faults_list(ctx, top),
        expect=parse_expect(ctx, top),
        replay=replay,
    )


# ---------------------------------------------------------------------------------------------
# files: shipped scenarios, names, `extends`
# ---------------------------------------------------------------------------------------------


def shipped_dir() -> Path:
    """Folder of the shipped scenarios: share/mwm_cycles/scenarios, else the source tree."""
    env = os.environ.get("MWM_SCENARIO_DIR")
    if env:
        return Path(env)
    try:
        from ament_index_python.packages import get_package_share_directory

        p = Path(get_package_share_directory("mwm_cycles")) / "scenarios"
        if p.is_dir():
            return p
    except Exception:  # noqa: BLE001 - ament_index missing / package not installed
        pass
    return Path(__file__).resolve().parents[2] / "scenarios"


def shipped_names() -> list[str]:
    """Names of the shipped scenarios (file names without .yaml), sorted."""
    d = shipped_dir()
    if not d.is_dir():
        return []
    return sorted(p.stem for p in d.iterdir() if p.suffix in SCENARIO_SUFFIXES)


def resolve(name_or_path: str | os.PathLike[str], base_dir: Path | None = None) -> Path:
    """A scenario file from a path, or a shipped scenario's name."""
    p = Path(name_or_path)
    candidates = [p] if p.is_absolute() else []
    if not p.is_absolute():
        if base_dir is not None:
            candidates += [base_dir / p, base_dir / (str(p) + ".yaml")]
        candidates += [p]
        if p.suffix not in SCENARIO_SUFFIXES:
            candidates.append(shipped_dir() / (str(p) + ".yaml"))
        candidates.append(shipped_dir() / p)
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(
        f"no scenario '{name_or_path}' (a path, or one of: {', '.join(shipped_names())})"
    )


def _merge(base: LDict, child: LDict) -> LDict:
    out = LDict(base)
    out.line = child.line
    out.lines = dict(base.lines)
    out.source = child.source
    out.key_sources = {k: base.where(k)[0] for k in base}
    for k, v in child.items():
        if k == "parameters" and isinstance(v, LDict) and isinstance(base.get(k), LDict):
            out[k] = _merge(base[k], v)
        else:
            out[k] = v
        out.lines[k] = child.line_of(k)
        out.key_sources[k] = child.source
    out.pop("extends", None)
    return out


def _read_doc(path: Path, depth: int = 0) -> tuple[Any, str]:
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{source}:0: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:  # a recording, a plot, ... given as the scenario
        raise ScenarioError(
            f"{source}:0: not a scenario: a scenario is a YAML text file (mwm-sim list), this "
            "file is binary"
        ) from None
    doc = load_yaml(text, source)
    if isinstance(doc, LDict) and "extends" in doc:
        if depth > 4:
            raise ScenarioError(f"{source}:{doc.line_of('extends')}: 'extends' nested too deep")
        try:
            base_path = resolve(str(doc["extends"]), path.parent)
        except FileNotFoundError as exc:
            raise ScenarioError(f"{source}:{doc.line_of('extends')}: {exc}") from None
        base_doc, _ = _read_doc(base_path, depth + 1)
        if not isinstance(base_doc, LDict):
            raise ScenarioError(f"{base_path}:1: the scenario file must be a mapping")
        # errors in inherited keys name the base file (LDict.key_sources)
        doc = _merge(base_doc, doc)
    return doc, source


def load_scenario(
    name_or_path: str | os.PathLike[str], overrides: Mapping[str, Any] | None = None
) -> Scenario:
    """Load and validate a scenario file (a path, or the name of a shipped scenario)."""
    path = resolve(name_or_path)
    doc, source = _read_doc(path)
    return parse_scenario(doc, source, default_name=path.stem, overrides=overrides)


def loads_scenario(text: str, source: str = "<string>", name: str = "scenario") -> Scenario:
    """Load a scenario from YAML text."""
    return parse_scenario(load_yaml(text, source), source, default_name=name)


def parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``["rpm=1800", "label=x"]`` -> ``{"rpm": 1800.0, "label": "x"}``."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set needs NAME=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            out[k.strip()] = v.strip()
    return out
