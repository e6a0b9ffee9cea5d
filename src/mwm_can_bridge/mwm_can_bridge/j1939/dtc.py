"""DTC monitor: the diagnostic trouble codes of the emulated CAs, from the plant's state.

Plain Python, no ROS. :data:`DTC_TABLE` is the one place where every DTC is written: CA, SPN,
FMI, lamp, debounce times and the condition; the README table (:func:`markdown_table`) and the
DBC's proprietary SPN range are checked against it by tests.

The conditions are those the real controllers would see: the plant state in ``MachineState``
(speeds, pressures, the relief valve flag) read through the sensor faults of
``MachineState.active_faults`` (:class:`mwm_common.faults.SensorFaults`: a sensor that reads
"not available" or drops readings), and the coil faults of the same text (an output driver
sees an open or shorted coil). Offsets, gains, noise and a stuck sensor give plausible readings:
no DTC (a real monitor would not see them either), except where a reading then crosses a limit
(e.g. overspeed).

Debounce: a condition must hold ``on`` seconds (of the state's machine time) before its DTC
becomes active, and be absent ``off`` seconds before it becomes inactive (then it is
*previously active*, DM2). Each inactive -> active transition counts one occurrence (OC, 7 bit,
stops at 126). :meth:`DtcMonitor.clear` (DM11) forgets active and previously active DTCs and
their counts; a condition that still holds becomes active again after ``on`` with OC 1.

The offline form (:func:`dtc_series`) runs the same monitor over a sequence of states, so a
recording's or the offline runner's time series can carry the same DTC column
(:meth:`DtcMonitor.text`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from mwm_common.faults import SENSOR_FIELDS, FaultError, SensorFaults, parse_faults, tick_of
from mwm_common.messages import MachineState

ENGINE, TRANSMISSION, ECU = "engine", "transmission", "ecu"
PROPRIETARY_SPNS = range(520192, 524288)  # J1939-73: manufacturer-assigned SPNs
OC_MAX = 126  # 127 = not available
LAMPS = ("MIL", "RSL", "AWL", "PL")


@dataclass(frozen=True)
class DtcFacts:
    """Machine facts the conditions use (from the plant parameters, never written again)."""

    overspeed_rpm: float  # engine.overspeed_rpm
    idle_speed_rpm: float  # engine.idle_speed_rpm
    charge_pressure_pa: float  # hst.charge_pressure_bar

    @property
    def charge_low_pa(self) -> float:
        return CHARGE_LOW_SHARE * self.charge_pressure_pa


CHARGE_LOW_SHARE = 0.6  # low charge pressure: the low loop side below 60 % of the setting
ERRATIC_WINDOW = 0.2  # s: a lost reading keeps the "erratic" condition this long
ENGINE_RUNNING_SHARE = 0.5  # the engine counts as running above half its idle speed
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)


def facts_from_plant(values: Mapping[str, Any]) -> DtcFacts:
    return DtcFacts(
        overspeed_rpm=float(values["engine.overspeed_rpm"]),
        idle_speed_rpm=float(values["engine.idle_speed_rpm"]),
        charge_pressure_pa=float(values["hst.charge_pressure_bar"]) * 1e5,
    )


@lru_cache(maxsize=1)
def default_facts() -> DtcFacts:
    """The facts of the packaged plant parameters."""
    from mwm_plant.physics.params import load_params

    return facts_from_plant(load_params())


@dataclass
class Inputs:
    """What the monitors see at one state."""

    state: MachineState
    readings: dict[str, float]  # MachineState field -> what its sensor reads (NaN: no value)
    status: dict[str, str]  # field -> "error" / "not_available" for readings without a value
    faults: frozenset[str]  # keys of the active faults ("edc_a.open", ...)
    recent_errors: frozenset[str]  # fields with a lost reading within ERRATIC_WINDOW
    facts: DtcFacts


Condition = Callable[[Inputs], bool]


@dataclass(frozen=True)
class DtcDef:
    """One DTC: who reports it, its code, its lamp, its debounce and its condition."""

    key: str
    ca: str  # the emulated CA that reports it (ECU mode)
    spn: int
    fmi: int
    lamp: str  # MIL / RSL / AWL / PL
    on: float  # s the condition must hold before the DTC is active
    off: float  # s the condition must be absent before it is inactive
    what: str  # README: the SPN's meaning
    condition_doc: str  # README: when it is active
    condition: Condition = field(repr=False, compare=False)
    mirror: str = "also"  # mirror mode: "also" reported by the HST controller CA, "moves" only
    # by it (it drives the coils), "no" not by it


def _no_data(fld: str) -> Condition:
    return lambda i: i.status.get(fld) == "not_available"


def _erratic(fld: str) -> Condition:
    return lambda i: fld in i.recent_errors


def _coil(key: str) -> Condition:
    return lambda i: key in i.faults


def _overspeed(i: Inputs) -> bool:
    w = i.readings["engine_speed"]
    return math.isfinite(w) and abs(w) * RAD_S_TO_RPM > i.facts.overspeed_rpm


def _charge_low(i: Inputs) -> bool:
    w = i.readings["engine_speed"]
    if not math.isfinite(w) or w * RAD_S_TO_RPM < ENGINE_RUNNING_SHARE * i.facts.idle_speed_rpm:
        return False  # no charge pump without the engine
    low = [p for p in (i.readings["pressure_a"], i.readings["pressure_b"]) if math.isfinite(p)]
    return bool(low) and min(low) < i.facts.charge_low_pa


def _relief_open(i: Inputs) -> bool:
    return bool(i.state.relief_valve_open)


_SENSOR_DTCS: tuple[tuple[str, str, int, str], ...] = (
    # catalogue sensor, CA, SPN, meaning
    ("engine_speed", ENGINE, 190, "Engine Speed (J1939 SPN 190)"),
    ("wheel_speed", ENGINE, 84, "Wheel-Based Vehicle Speed (J1939 SPN 84)"),
    ("pressure_a", TRANSMISSION, 520195, "proprietary: HST loop pressure A sensor"),
    ("pressure_b", TRANSMISSION, 520196, "proprietary: HST loop pressure B sensor"),
    ("pump_displacement", TRANSMISSION, 520197, "proprietary: pump swashplate angle sensor"),
    ("motor_displacement", TRANSMISSION, 520198, "proprietary: motor displacement sensor"),
)
_COILS: tuple[tuple[str, int, str, str], ...] = (
    ("edc_a", 520192, "RSL", "proprietary: H1 EDC coil A (pump forward)"),
    ("edc_b", 520193, "RSL", "proprietary: H1 EDC coil B (pump reverse)"),
    ("d8", 520194, "AWL", "proprietary: S51 D8 coil (motor displacement)"),
)


def _table() -> tuple[DtcDef, ...]:
    out = [
        DtcDef(
            "engine_overspeed",
            ENGINE,
            190,
            0,
            "RSL",
            0.1,
            1.0,
            "Engine Speed (J1939 SPN 190)",
            "engine speed reading above `engine.overspeed_rpm` of the plant ({overspeed:g} 1/min)",
            _overspeed,
            mirror="no",
        )
    ]
    for sensor, ca, spn, what in _SENSOR_DTCS:
        fld = SENSOR_FIELDS[sensor]
        out.append(
            DtcDef(
                f"{sensor}_erratic",
                ca,
                spn,
                2,
                "AWL",
                0.5,
                1.0,
                what,
                f"a reading lost (fault `{sensor}.dropout`) within the last "
                f"{ERRATIC_WINDOW:g} s (FMI 2 erratic, intermittent)",
                _erratic(fld),
            )
        )
        out.append(
            DtcDef(
                f"{sensor}_no_data",
                ca,
                spn,
                12,
                "AWL",
                0.5,
                1.0,
                what,
                f"the sensor reads not available: fault `{sensor}.not_available` "
                "(FMI 12 bad intelligent device)",
                _no_data(fld),
            )
        )
    for coil, spn, lamp, what in _COILS:
        for mode, fmi, text in (
            ("open", 5, "open circuit: fault `{c}.open` (FMI 5 current below normal or open)"),
            ("short", 6, "short circuit: fault `{c}.short` (FMI 6 current above normal)"),
        ):
            out.append(
                DtcDef(
                    f"{coil}_{mode}",
                    TRANSMISSION,
                    spn,
                    fmi,
                    lamp,
                    0.2,
                    1.0,
                    what,
                    text.format(c=coil),
                    _coil(f"{coil}.{mode}"),
                    mirror="moves",
                )
            )
    out.append(
        DtcDef(
            "charge_pressure_low",
            TRANSMISSION,
            520199,
            1,
            "RSL",
            1.0,
            1.0,
            "proprietary: HST charge pressure",
            "engine running (engine speed reading above half the idle speed) and the lower loop "
            "pressure reading below {share:g} % of `hst.charge_pressure_bar` ({charge:g} bar: "
            "{low:g} bar) "
            "(FMI 1 below normal, most severe)",
            _charge_low,
        )
    )
    out.append(
        DtcDef(
            "relief_open_too_long",
            TRANSMISSION,
            520200,
            16,
            "AWL",
            2.0,
            0.5,
            "proprietary: HST high-pressure relief valve",
            "a relief valve open (MachineState `relief_valve_open`) longer than the on debounce "
            "(FMI 16 above normal, moderately severe)",
            _relief_open,
        )
    )
    return tuple(out)


DTC_TABLE: tuple[DtcDef, ...] = _table()


def reporters(d: DtcDef, mirror: bool) -> tuple[str, ...]:
    """The CAs that report ``d`` (mirror mode adds the HST controller CA ``ecu``)."""
    if not mirror or d.mirror == "no":
        return (d.ca,)
    if d.mirror == "moves":
        return (ECU,)
    return (d.ca, ECU)


@dataclass(frozen=True)
class Dtc:
    """A DTC as DM1/DM2 carry it: SPN (19 bit), FMI (5 bit), occurrence count (7 bit)."""

    spn: int
    fmi: int
    oc: int = 0

    def key(self) -> tuple[int, int]:
        return (self.spn, self.fmi)


@dataclass
class _Entry:
    d: DtcDef
    active: bool = False
    previously_active: bool = False
    oc: int = 0
    since_true: float | None = None
    since_false: float | None = None


@dataclass(frozen=True)
class Lamps:
    """Lamp status of DM1/DM2: True on, False off (never flashing)."""

    mil: bool = False
    rsl: bool = False
    awl: bool = False
    pl: bool = False


class DtcMonitor:
    """DTC state of every emulated CA; :meth:`update` with each plant state (machine time)."""

    def __init__(
        self, mirror: bool = False, facts: DtcFacts | None = None, table: Iterable[DtcDef] = ()
    ) -> None:
        self.mirror = mirror
        self.facts = facts or default_facts()
        self.entries: dict[str, list[_Entry]] = {}
        for d in tuple(table) or DTC_TABLE:
            for ca in reporters(d, mirror):
                self.entries.setdefault(ca, []).append(_Entry(d))
        self._sensors = SensorFaults()
        self._last_error: dict[str, float] = {}
        self.changes = 0  # DTC state changes since start
        self.time: float | None = None  # machine time of the last update
        self.stamp_ns = 0  # stamp of the last state

    @property
    def cas(self) -> tuple[str, ...]:
        return tuple(self.entries)

    def update(self, state: MachineState, t: float | None = None) -> bool:
        """Run every condition on ``state`` at machine time ``t`` (default ``state.sim_time``);
        True if a DTC became active or inactive."""
        t = float(state.sim_time) if t is None else t
        self.time, self.stamp_ns = t, int(state.stamp_ns)
        values = {f: float(getattr(state, f)) for f in SENSOR_FIELDS.values()}
        text = state.active_faults
        readings, status = self._sensors.apply(text, values, tick_of(t))
        try:
            keys = frozenset(f.key for f in parse_faults(text)) if text else frozenset()
        except FaultError:  # not the plant's text (counted by the sensor reader): no fault
            keys = frozenset()
        for fld, why in status.items():
            if why == "error":
                self._last_error[fld] = t
        recent = frozenset(
            f for f, te in self._last_error.items() if 0.0 <= t - te <= ERRATIC_WINDOW + 1e-9
        )
        inp = Inputs(state, readings, status, keys, recent, self.facts)
        changed = False
        cache: dict[str, bool] = {}
        for entries in self.entries.values():
            for e in entries:
                holds = cache.get(e.d.key)
                if holds is None:
                    holds = cache[e.d.key] = bool(e.d.condition(inp))
                changed |= self._step(e, holds, t)
        if changed:
            self.changes += 1
        return changed

    @staticmethod
    def _step(e: _Entry, holds: bool, t: float) -> bool:
        eps = 1e-9
        if holds:
            e.since_false = None
            if e.active:
                return False
            if e.since_true is None:
                e.since_true = t
            if t - e.since_true >= e.d.on - eps:
                e.active = True
                e.oc = min(e.oc + 1, OC_MAX)
                return True
            return False
        e.since_true = None
        if not e.active:
            return False
        if e.since_false is None:
            e.since_false = t
        if t - e.since_false >= e.d.off - eps:
            e.active = False
            e.previously_active = True
            return True
        return False

    # -- queries ---------------------------------------------------------------------------
    def active(self, ca: str) -> list[Dtc]:
        return [Dtc(e.d.spn, e.d.fmi, e.oc) for e in self.entries.get(ca, ()) if e.active]

    def previously_active(self, ca: str) -> list[Dtc]:
        return [
            Dtc(e.d.spn, e.d.fmi, e.oc)
            for e in self.entries.get(ca, ())
            if e.previously_active and not e.active
        ]

    def lamps(self, ca: str) -> Lamps:
        on = {e.d.lamp for e in self.entries.get(ca, ()) if e.active}
        return Lamps(mil="MIL" in on, rsl="RSL" in on, awl="AWL" in on, pl="PL" in on)

    def clear(self, ca: str) -> bool:
        """DM11: forget the active and previously active DTCs of ``ca`` and their counts."""
        had = False
        for e in self.entries.get(ca, ()):
            had |= e.active or e.previously_active or e.oc > 0
            e.active = e.previously_active = False
            e.oc = 0
            e.since_true = e.since_false = None
        if had:
            self.changes += 1
        return had

    def text(self) -> str:
        """The active DTCs as one string: ``engine:190.0;transmission:520192.5`` ('' none)."""
        return ";".join(
            f"{ca}:{e.d.spn}.{e.d.fmi}" for ca, es in self.entries.items() for e in es if e.active
        )


def dtc_series(
    states: Iterable[MachineState], mirror: bool = False, facts: DtcFacts | None = None
) -> list[str]:
    """Offline: :meth:`DtcMonitor.text` after each state of a time series."""
    mon = DtcMonitor(mirror, facts)
    out = []
    for st in states:
        mon.update(st)
        out.append(mon.text())
    return out


def markdown_table() -> str:
    """The DTC table of the README (generated from :data:`DTC_TABLE`)."""
    rows = [
        "| CA (ECU mode) | mirror mode | SPN | FMI | lamp | on / off debounce | meaning "
        "| active when |",
        "|---|---|---|---|---|---|---|---|",
    ]
    mirror_doc = {"also": "also HST controller 0x27", "moves": "HST controller 0x27", "no": "same"}
    f = default_facts()
    facts = {
        "overspeed": f.overspeed_rpm,
        "charge": f.charge_pressure_pa / 1e5,
        "low": f.charge_low_pa / 1e5,
        "share": 100 * CHARGE_LOW_SHARE,
    }
    for d in DTC_TABLE:
        rows.append(
            f"| {d.ca} | {mirror_doc[d.mirror]} | {d.spn} | {d.fmi} | {d.lamp} | "
            f"{d.on:g} s / {d.off:g} s | {d.what} | {d.condition_doc.format(**facts)} |"
        )
    return "\n".join(rows)
