"""Faults that a HIL bench injects: the catalogue, their text form, schedules and sensor faults.

Plain Python, no ROS import. One fault is ``TARGET.MODE`` with an optional ``=VALUE`` (SI units)::

    engine_speed.offset=20.94     the engine speed sensor reads 20.94 rad/s (200 rpm) high
    wheel_speed.not_available     wheel-based speed reads "not available"
    edc_a.open                    EDC coil A open circuit: no current reaches the servo
    leakage.factor=5              internal leakage of pump and motor x 5
    can.EEC1.lost=1               every EEC1 frame is lost (a PGN name of the DBC or a number)
    can.bus_off                   the bridge goes bus-off

A set of active faults travels as one string, the faults joined by ``;`` in a fixed order
(:func:`format_faults`), in ``WorkEnvironment.faults`` (the scenario's faults at t_k, from the
driver) and ``MachineState.active_faults`` (every fault active in the plant at t_k: the
scenario's and those injected at run time). Every consumer parses that string
(:func:`parse_faults`, cached) and applies the faults that are its own: the plant the physical
ones, the controller and the CAN bridge the sensor faults (:class:`SensorFaults`) and the
bridge the CAN faults. A string is a scalar field: it is recorded, plotted and analysed like
any other column.

The catalogue (:data:`CATALOGUE`) is the one place where targets, modes, value meaning, unit,
default and range are written; the README table is generated from it (:func:`markdown_table`).
"""

from __future__ import annotations

import math
import re
import zlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

from .errors import UserError
from .lockstep import TICK_S  # the state period: noise and dropout are drawn per state

# ---------------------------------------------------------------------------------------------
# the catalogue
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mode:
    """One fault mode: what VALUE means, its unit, default and allowed range."""

    name: str
    doc: str
    value_doc: str = ""  # "" = the mode takes no value
    unit: str = ""
    default: float = 0.0
    lo: float = -math.inf
    hi: float = math.inf

    @property
    def takes_value(self) -> bool:
        return bool(self.value_doc)


@dataclass(frozen=True)
class Target:
    """One fault target (a sensor, a coil, a servo, a hydraulic or engine property, the bus)."""

    name: str
    group: str  # sensor | solenoid | servo | hydraulic | engine | can
    doc: str
    modes: tuple[Mode, ...]
    field: str = ""  # for sensors: the MachineState field the sensor measures
    unit: str = ""  # for sensors: the SI unit of that field

    def mode(self, name: str) -> Mode | None:
        return next((m for m in self.modes if m.name == name), None)


def _sensor_modes(unit: str) -> tuple[Mode, ...]:
    return (
        Mode("stuck", "reads the value it had when the fault started"),
        Mode("offset", "reads the true value plus VALUE", "offset", unit, 0.0),
        Mode("gain", "reads the true value times VALUE", "factor", "1", 1.0, -10.0, 10.0),
        Mode(
            "noise", "reads the true value plus white noise", "standard deviation", unit, 0.0, 0.0
        ),
        Mode(
            "dropout",
            "a share VALUE of the readings is lost (J1939 error indicator; NaN to the controller)",
            "share of readings lost",
            "1",
            0.5,
            0.0,
            1.0,
        ),
        Mode("not_available", "reads 'not available' (J1939 0xFF..; NaN to the controller)"),
    )


SENSORS: tuple[tuple[str, str, str, str], ...] = (
    # name, MachineState field, SI unit, what it measures
    ("engine_speed", "engine_speed", "rad/s", "engine speed sensor (EEC1 EngineSpeed)"),
    ("wheel_speed", "velocity", "m/s", "wheel-based vehicle speed (CCVS1, HSTS2)"),
    ("pressure_a", "pressure_a", "Pa", "loop pressure A sensor (HSTS1)"),
    ("pressure_b", "pressure_b", "Pa", "loop pressure B sensor (HSTS1)"),
    ("pump_displacement", "pump_displacement_ratio", "1", "pump swashplate angle sensor (HSTS1)"),
    ("motor_displacement", "motor_displacement_ratio", "1", "motor displacement sensor (HSTS1)"),
)

_COIL = (
    Mode("open", "open circuit: no current reaches the servo"),
    Mode("short", "short circuit to supply: the coil's maximum current, whatever is commanded"),
)
_CAN_PGN = (
    Mode(
        "lost", "a share VALUE of the frames of this PGN is lost", "share lost", "1", 1.0, 0.0, 1.0
    ),
    Mode("delayed", "every frame of this PGN arrives VALUE late", "delay", "s", 0.1, 0.0, 10.0),
    Mode(
        "corrupted",
        "a share VALUE of the frames has its data bytes inverted",
        "share corrupted",
        "1",
        1.0,
        0.0,
        1.0,
    ),
    Mode("frozen", "the frames keep the data they had when the fault started"),
)

CATALOGUE: tuple[Target, ...] = (
    *(Target(n, "sensor", doc, _sensor_modes(u), f, u) for n, f, u, doc in SENSORS),
    Target("edc_a", "solenoid", "EDC coil A (pump forward)", _COIL),
    Target("edc_b", "solenoid", "EDC coil B (pump reverse)", _COIL),
    Target("d8", "solenoid", "D8 coil (motor displacement)", _COIL),
    Target(
        "pump_servo", "servo", "pump swashplate servo", (Mode("stuck", "servo frozen where it is"),)
    ),
    Target("motor_servo", "servo", "motor servo", (Mode("stuck", "servo frozen where it is"),)),
    Target(
        "leakage",
        "hydraulic",
        "internal (cross-port) leakage of pump and motor",
        (Mode("factor", "leakage times VALUE", "factor", "1", 5.0, 0.0, 1000.0),),
    ),
    Target(
        "relief",
        "hydraulic",
        "high-pressure relief valves",
        (
            Mode(
                "drift",
                "relief setting moved by VALUE",
                "change of setting",
                "Pa",
                -1.0e7,
                -4.0e7,
                1.0e7,
            ),
        ),
    ),
    Target(
        "charge",
        "hydraulic",
        "charge pressure",
        (
            Mode(
                "lost",
                "charge pressure falls to VALUE of its setting",
                "share kept",
                "1",
                0.0,
                0.0,
                1.0,
            ),
        ),
    ),
    Target(
        "engine",
        "engine",
        "diesel engine",
        (
            Mode(
                "derate",
                "torque limited to VALUE % of the full-load curve",
                "torque",
                "%",
                50.0,
                0.0,
                100.0,
            ),
            Mode("stall", "the engine stalls (stops) when the fault starts"),
        ),
    ),
    Target(
        "can",
        "can",
        "the bridge's CAN controller",
        (Mode("bus_off", "the bridge is bus-off: it neither sends nor receives"),),
    ),
)
_BY_NAME: dict[str, Target] = {t.name: t for t in CATALOGUE}
CAN_PREFIX = "can."


class FaultError(UserError, ValueError):
    """A fault that is not in the catalogue or has a bad value; the message says what is allowed."""


@dataclass(frozen=True)
class Fault:
    """One active fault. ``value`` is the mode's default when none was given."""

    target: str  # catalogue target, or "can.<PGN>" for a per-PGN CAN fault
    mode: str
    value: float = 0.0

    @property
    def key(self) -> str:
        """Its identity in an active set: at most one fault per (target, mode)."""
        return f"{self.target}.{self.mode}"

    @property
    def group(self) -> str:
        return "can" if self.target.startswith(CAN_PREFIX) else _BY_NAME[self.target].group

    @property
    def pgn(self) -> str:
        """The PGN name or number of a per-PGN CAN fault ("" for other faults)."""
        return self.target[len(CAN_PREFIX) :] if self.target.startswith(CAN_PREFIX) else ""

    def text(self) -> str:
        m = mode_of(self.target, self.mode)
        return f"{self.key}={self.value:.9g}" if m.takes_value else self.key


def mode_of(target: str, mode: str) -> Mode:
    """The catalogue's mode for (target, mode); FaultError naming what is allowed."""
    if target.startswith(CAN_PREFIX):
        pgn = target[len(CAN_PREFIX) :]
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*|\d+|0x[0-9A-Fa-f]+", pgn):
            raise FaultError(
                f"fault target '{target}': 'can.' must be followed by a PGN name or number"
            )
        modes: tuple[Mode, ...] = _CAN_PGN
    elif target in _BY_NAME:
        modes = _BY_NAME[target].modes
    else:
        raise FaultError(
            f"unknown fault target '{target}' (known: {', '.join(_BY_NAME)}, can.<PGN>)"
        )
    found = next((m for m in modes if m.name == mode), None)
    if found is None:
        allowed = ", ".join(m.name for m in modes)
        raise FaultError(f"fault '{target}.{mode}': unknown mode '{mode}' (allowed: {allowed})")
    return found


def make_fault(target: str, mode: str, value: float | None = None) -> Fault:
    """A checked fault; ``value`` None takes the mode's default."""
    m = mode_of(target, mode)
    if not m.takes_value:
        if value is not None and value != m.default:
            raise FaultError(f"fault '{target}.{mode}' takes no value, got {value:g}")
        return Fault(target, mode, m.default)
    v = m.default if value is None else float(value)
    if not math.isfinite(v) or not m.lo <= v <= m.hi:
        unit = "" if m.unit in ("", "1") else f" {m.unit}"  # '1': dimensionless, no unit
        rng = f"[{m.lo:g}, {m.hi:g}]{unit}"
        raise FaultError(f"fault '{target}.{mode}': value {v:g} out of range {rng}")
    return Fault(target, mode, v)


def parse_fault(text: str) -> Fault:
    """``TARGET.MODE[=VALUE]`` -> Fault (FaultError on anything else)."""
    s = text.strip()
    if "," in s:
        raise FaultError(f"fault '{s}': separate several faults with ';', not ','")
    name, eq, val = s.partition("=")
    name = name.strip()
    if "." not in name:
        raise FaultError(f"fault '{s}': expected TARGET.MODE[=VALUE], e.g. engine_speed.offset=20")
    target, _, mode = name.rpartition(".")
    value: float | None = None
    if eq:
        try:
            value = float(val)
        except ValueError:
            raise FaultError(f"fault '{s}': value '{val.strip()}' is not a number") from None
    return make_fault(target, mode, value)


def _order(f: Fault) -> tuple[int, str]:
    names = list(_BY_NAME)
    return (names.index(f.target) if f.target in _BY_NAME else len(names), f.key)


def format_faults(faults: Iterable[Fault]) -> str:
    """The canonical text of a set: one fault per key (the last wins), catalogue order, ';'."""
    by_key: dict[str, Fault] = {}
    for f in faults:
        by_key[f.key] = f
    return ";".join(f.text() for f in sorted(by_key.values(), key=_order))


@lru_cache(maxsize=256)
def parse_faults(text: str) -> tuple[Fault, ...]:
    """The faults of a canonical (or hand-written) set text; '' is no fault."""
    return tuple(parse_fault(p) for p in text.split(";") if p.strip())


def merge(*sets: str) -> str:
    """The union of fault-set texts (a later set wins for the same key)."""
    out: list[Fault] = []
    for s in sets:
        out.extend(parse_faults(s))
    return format_faults(out)


def of_group(text: str, *groups: str) -> tuple[Fault, ...]:
    return tuple(f for f in parse_faults(text) if f.group in groups)


# ---------------------------------------------------------------------------------------------
# schedules: a scenario's faults over time, path position or a trigger
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trigger:
    """Starts a fault the first time ``signal`` (a MachineState field) is above / below a value."""

    signal: str
    above: float | None = None
    below: float | None = None

    def holds(self, state: Mapping[str, float]) -> bool:
        x = float(state[self.signal])
        if self.above is not None and not x > self.above:
            return False
        return not (self.below is not None and not x < self.below)


@dataclass(frozen=True)
class ScheduledFault:
    """A scenario fault: active from its start (time, path position or trigger) for its span."""

    name: str
    fault: Fault
    basis: str  # "time" | "path" | "trigger"
    start: float = 0.0  # [s] or [m]; unused for "trigger"
    end: float = math.inf  # [s] or [m] on the same basis; "trigger": see duration
    duration_s: float = math.inf  # [s] after the start (any basis); inf = to the end / to `end`
    trigger: Trigger | None = None
    line: int = 0


@dataclass
class Schedule:
    """Evaluates a scenario's faults tick by tick (the driver live, the runner offline)."""

    faults: tuple[ScheduledFault, ...] = ()
    _started: dict[int, float] = field(default_factory=dict)  # index -> machine time of start

    def reset(self) -> None:
        self._started.clear()

    def active(self, t: float, state: Mapping[str, float]) -> str:
        """The canonical text of the faults active at machine time t in ``state``."""
        if not self.faults:
            return ""
        path = float(state.get("distance", 0.0))
        out: list[Fault] = []
        for i, sf in enumerate(self.faults):
            if i not in self._started:
                if sf.basis == "time":
                    starts = t >= sf.start
                elif sf.basis == "path":
                    starts = path >= sf.start
                else:
                    starts = sf.trigger is not None and sf.trigger.holds(state)
                if not starts:
                    continue
                self._started[i] = t
            t0 = self._started[i]
            if t - t0 >= sf.duration_s:
                continue
            if sf.basis == "time" and t >= sf.end:
                continue
            if sf.basis == "path" and path >= sf.end:
                continue
            out.append(sf.fault)
        return format_faults(out)


# ---------------------------------------------------------------------------------------------
# sensor faults: what the controller and the bus see
# ---------------------------------------------------------------------------------------------

OK, ERROR, NOT_AVAILABLE = "ok", "error", "not_available"


def tick_of(sim_time: float) -> int:
    """The tick index of a state's machine time: the ``tick`` of :meth:`SensorFaults.apply`
    for every consumer (controller, bridge, DTC monitor), so that they read the same."""
    return round(float(sim_time) / TICK_S)


SENSOR_FIELDS: dict[str, str] = {n: f for n, f, _, _ in SENSORS}


def _unit_random(*key: int) -> float:
    """A deterministic number in [0, 1) of integers (splitmix64): equal live and offline."""
    z = 0x9E3779B97F4A7C15
    for k in key:
        z = (z + (k & 0xFFFFFFFFFFFFFFFF) + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
        z ^= z >> 31
    return (z >> 11) / float(1 << 53)


def _gauss(*key: int) -> float:
    u1 = max(_unit_random(*key, 1), 1e-300)
    u2 = _unit_random(*key, 2)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


class SensorFaults:
    """Applies the sensor faults of a fault-set text to the readings of one state.

    One instance per consumer (controller, bridge): it remembers what a stuck sensor read when
    its fault started. Noise and dropout are drawn from the tick index, so that two consumers
    and the offline runner see the same readings.
    """

    def __init__(self) -> None:
        self._stuck: dict[str, float] = {}
        self._last = ""
        self.rejected = 0  # fault-set texts that did not parse (a state from elsewhere)
        self.problem = ""  # the last one's error

    def apply(
        self, text: str, state: Mapping[str, float], tick: int
    ) -> tuple[dict[str, float], dict[str, str]]:
        """(readings, status) of the sensor fields of ``state`` under the faults in ``text``.

        ``readings`` maps each MachineState field of :data:`SENSOR_FIELDS` to what its sensor
        reads (NaN when it reads no valid value); ``status`` maps only the fields without a
        valid value to ERROR (dropout) or NOT_AVAILABLE.
        """
        readings = {f: float(state[f]) for f in SENSOR_FIELDS.values()}
        status: dict[str, str] = {}
        if not text:
            self._stuck.clear()
            return readings, status
        try:
            parsed = parse_faults(text)
        except FaultError as exc:  # not the plant's text: read the true values, count it
            if text != self._last:
                self.rejected += 1
                self.problem = str(exc)
            self._last = text
            return readings, status
        self._last = text
        faults = [f for f in parsed if f.target in SENSOR_FIELDS]
        live = {f.key for f in faults}
        for k in [k for k in self._stuck if k not in live]:
            del self._stuck[k]
        for f in faults:
            fld = SENSOR_FIELDS[f.target]
            x = readings[fld]
            if f.mode == "stuck":
                x = self._stuck.setdefault(f.key, x)
            elif f.mode == "offset":
                x += f.value
            elif f.mode == "gain":
                x *= f.value
            elif f.mode == "noise":
                x += f.value * _gauss(tick, zlib.crc32(f.key.encode()))
            elif f.mode == "dropout":
                if _unit_random(tick, zlib.crc32(f.key.encode())) < f.value:
                    x = math.nan
                    status[fld] = ERROR
            elif f.mode == "not_available":
                x = math.nan
                status[fld] = NOT_AVAILABLE
            readings[fld] = x
        return readings, status


# ---------------------------------------------------------------------------------------------
# documentation
# ---------------------------------------------------------------------------------------------


def markdown_table() -> str:
    """The catalogue as a Markdown table (README)."""
    rows = ["| fault | group | what it does | VALUE (default, range) |", "|---|---|---|---|"]
    for t in CATALOGUE:
        for m in t.modes:
            if m.takes_value:
                rng = f"{m.value_doc} [{m.unit}] (default {m.default:g}, {m.lo:g} .. {m.hi:g})"
            else:
                rng = "none"
            rows.append(f"| `{t.name}.{m.name}` | {t.group} | {t.doc}: {m.doc} | {rng} |")
    for m in _CAN_PGN:
        rng = (
            f"{m.value_doc} [{m.unit}] (default {m.default:g}, {m.lo:g} .. {m.hi:g})"
            if m.takes_value
            else "none"
        )
        rows.append(
            f"| `can.<PGN>.{m.name}` | can | frames of one PGN (name or number): {m.doc} | {rng} |"
        )
    return "\n".join(rows)
