"""Summary of a run: fuel, cycle time, distance, energy flows, gears, pressures, phases.

``summarize`` returns a plain JSON-able dict (``mwm-sim run --json`` prints it):

* ``fuel_l`` [l], ``cycle_time_s`` [s] (scenario start to the end of its last segment),
  ``fuel_at_min_bsfc_l`` (the engine's shaft work at the plant's best specific consumption,
  210 g/kWh: a work-only fuel figure),
  ``distance_m`` [m] (path driven), ``mean_speed_m_s``, ``max_speed_m_s``;
* ``energy_kj``: each EnergyBalance flow over the run [kJ] (fuel energy, engine work, the
  losses, brake and loading work, the change of kinetic/potential/hydraulic energy);
* ``time_in_gear_s`` {"1", "2", "shifting"}, ``gear_shifts``;
* ``max_pressure_bar`` (the higher line), ``max_pressure_difference_bar``;
* ``stops``: each stop at a mark with its error [m]; ``max_stop_error_m``;
* ``phases``: one row per segment (time, path, fuel, mean speed);
* ``thesis``: the thesis' numbers for this scenario and mode, and our difference in %.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from mwm_plant.machine import RAD_S_TO_RPM, MachineFacts, default_facts

from .operator import StopRecord
from .scenario import Scenario
from .thesis import lookup, relative

BAR = 1.0e5


def _max(xs: Sequence[float]) -> float:
    return float(max(xs)) if len(xs) else 0.0


def _r(x: float, n: int = 6) -> float:
    return float(round(x, n)) if math.isfinite(x) else x


def summarize(
    scenario: Scenario,
    status: str,
    first: Mapping[str, Any],
    last: Mapping[str, Any],
    columns: Mapping[str, Sequence[Any]],
    stops: Sequence[StopRecord],
    facts: MachineFacts | None = None,
) -> dict[str, Any]:
    """The summary of a run; ``facts``: the machine's (fuel density, best specific consumption
    for ``fuel_at_min_bsfc_l``; default: the packaged plant's)."""
    m = facts or default_facts()
    fuel_l = (float(last["fuel_used"]) - float(first["fuel_used"])) * 1000.0
    t_cycle = float(last["sim_time"]) - float(first["sim_time"])
    dist = float(last["distance"]) - float(first["distance"])
    e0, e1 = first["energy"], last["energy"]
    energy = {k: _r((float(e1[k]) - float(e0[k])) / 1000.0, 3) for k in e1 if k != "balance_error"}
    energy["balance_error"] = _r(float(e1["balance_error"]) / 1000.0, 3)
    out: dict[str, Any] = {
        "scenario": scenario.name,
        "title": scenario.title,
        "drive_mode": scenario.drive_mode,
        "status": status,
        "completed": status == "completed",
        "fuel_l": _r(fuel_l),
        "cycle_time_s": _r(t_cycle, 3),
        "distance_m": _r(dist, 3),
        "mean_speed_m_s": _r(dist / t_cycle if t_cycle > 0 else 0.0, 4),
        "fuel_l_per_100m": _r(100.0 * fuel_l / dist if dist > 0 else math.nan, 5),
        # what the run would burn if each kWh of engine shaft work cost the map's best
        # 210 g/kWh and idling / friction cost nothing (README: why our fuel is above the thesis')
        "fuel_at_min_bsfc_l": _r(
            max(energy["engine_work"], 0.0) / 3600.0 * m.bsfc_min_g_kwh / m.fuel_density_kg_l / 1e3
        ),
        "energy_kj": energy,
        "stops": [
            {
                "segment": s.segment + 1,
                "mark_m": _r(s.mark_m, 3),
                "stopped_at_m": _r(s.stopped_at_m, 3),
                "error_m": _r(s.error_m, 3),
                "t_s": _r(s.t, 2),
            }
            for s in stops
        ],
        "max_stop_error_m": _r(max((abs(s.error_m) for s in stops), default=0.0), 3),
    }
    if columns and "gear" in columns and len(columns["gear"]):
        out.update(_series_metrics(scenario, columns))
    ref = lookup(scenario.thesis)
    if ref is not None:
        th = ref.normal if scenario.drive_mode == "normal" else ref.optimal
        out["thesis"] = {
            "table": ref.table,
            "row": ref.row,
            "fuel_l": th.fuel_l,
            "cycle_time_s": th.time_s,
            "fuel_difference_pct": _r(relative(fuel_l, th.fuel_l), 2),
            "time_difference_pct": _r(relative(t_cycle, th.time_s), 2),
        }
    return out


def _series_metrics(scenario: Scenario, c: Mapping[str, Sequence[Any]]) -> dict[str, Any]:
    t = c["t"]
    n = len(t)
    dt = (t[-1] - t[0]) / (n - 1) if n > 1 else 0.0
    gears = c["gear"]
    tig = {"1": 0.0, "2": 0.0, "shifting": 0.0}
    shifts = 0
    prev = gears[0]
    for g in gears:
        tig["shifting" if g == 0 else str(g)] += dt
        if g != 0 and prev != 0 and g != prev:
            shifts += 1
        if g != 0:
            prev = g
    pa, pb = c["pressure_a"], c["pressure_b"]
    pmax = _max([max(a, b) for a, b in zip(pa, pb, strict=True)])
    dpmax = _max([abs(a - b) for a, b in zip(pa, pb, strict=True)])
    speeds = [abs(v) for v in c["velocity"]]
    engine = c["engine_speed"]
    brake_time = sum(dt for b in c["op_brake_pedal"] if b > 0.3)
    return {
        "max_speed_m_s": _r(_max(speeds), 4),
        "max_engine_speed_rpm": _r(_max(engine) * RAD_S_TO_RPM, 1),
        "min_engine_speed_rpm": _r(min(engine) * RAD_S_TO_RPM if n else 0.0, 1),
        "time_in_gear_s": {k: _r(v, 2) for k, v in tig.items()},
        "gear_shifts": shifts,
        "max_pressure_bar": _r(pmax / BAR, 2),
        "max_pressure_difference_bar": _r(dpmax / BAR, 2),
        "service_brake_time_s": _r(brake_time, 2),
        "relief_valve_time_s": _r(sum(dt for r in c["relief_valve_open"] if r), 2),
        "phases": _phases(scenario, c),
    }


def _phases(scenario: Scenario, c: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    seg = c["segment"]
    n = len(seg)
    i = 0
    while i < n:
        j = i
        while j + 1 < n and seg[j + 1] == seg[i]:
            j += 1
        k = int(seg[i])
        if k < len(scenario.segments):
            s = scenario.segments[k]
            t0, t1 = c["t"][i], c["t"][min(j + 1, n - 1)]
            d = c["distance"][min(j + 1, n - 1)] - c["distance"][i]
            fuel = (c["fuel_used"][min(j + 1, n - 1)] - c["fuel_used"][i]) * 1000.0
            rows.append(
                {
                    "segment": k + 1,
                    "name": s.name,
                    "direction": {1: "forward", -1: "reverse", 0: "neutral"}[s.direction],
                    "slope_pct": s.slope_pct,
                    "t_start_s": _r(t0, 2),
                    "duration_s": _r(t1 - t0, 2),
                    "distance_m": _r(d, 3),
                    "fuel_l": _r(fuel),
                    "mean_speed_m_s": _r(d / (t1 - t0) if t1 > t0 else 0.0, 3),
                    "max_speed_m_s": _r(_max([abs(v) for v in c["velocity"][i : j + 1]]), 3),
                }
            )
        i = j + 1
    return rows


def format_summary(s: Mapping[str, Any]) -> str:
    """Human-readable summary (mwm-sim run without --json)."""
    lines = [
        f"{s['scenario']} ({s['drive_mode']} mode): {s['status']}",
        f"  fuel {s['fuel_l']:.4f} l   time {s['cycle_time_s']:.1f} s   "
        f"distance {s['distance_m']:.1f} m   mean speed {s['mean_speed_m_s']:.2f} m/s",
    ]
    if "time_in_gear_s" in s:
        g = s["time_in_gear_s"]
        lines.append(
            f"  gear 1 {g['1']:.1f} s, gear 2 {g['2']:.1f} s, shifting {g['shifting']:.1f} s "
            f"({s['gear_shifts']} shifts); max pressure {s['max_pressure_bar']:.0f} bar; "
            f"engine {s['min_engine_speed_rpm']:.0f}-{s['max_engine_speed_rpm']:.0f} rpm"
        )
    e = s["energy_kj"]
    lines.append(
        f"  energy [kJ]: fuel {e['fuel_energy']:.0f}, engine work {e['engine_work']:.0f}, "
        f"HST {e['pump_loss'] + e['motor_loss'] + e['line_loss']:.0f}, "
        f"gears {e['gearbox_loss'] + e['differential_loss']:.0f}, "
        f"rolling {e['rolling_loss']:.0f}, slip {e['tyre_slip_loss']:.0f}, "
        f"brakes {e['brake_loss']:.0f}, loading {e['loading_work']:.0f}, "
        f"potential {e['potential_energy']:.0f}"
    )
    for st in s.get("stops", []):
        lines.append(
            f"  stop (segment {st['segment']}) at {st['stopped_at_m']:.2f} m, mark "
            f"{st['mark_m']:.2f} m, error {st['error_m']:+.3f} m"
        )
    if "thesis" in s:
        th = s["thesis"]
        lines.append(
            f"  thesis Table {th['table']}: fuel {th['fuel_l']:.4f} l "
            f"({th['fuel_difference_pct']:+.1f} %), time {th['cycle_time_s']:.1f} s "
            f"({th['time_difference_pct']:+.1f} %)"
        )
    if s.get("phases"):
        lines.append("  segment                          time s   path m   fuel l   mean m/s")
        for p in s["phases"]:
            lines.append(
                f"  {p['segment']:>2} {p['name'][:28]:<28} {p['duration_s']:>8.1f} "
                f"{p['distance_m']:>8.2f} {p['fuel_l']:>8.4f} {p['mean_speed_m_s']:>9.2f}"
            )
    return "\n".join(lines)


def json_safe(obj: Any) -> Any:
    """``obj`` with NaN / inf floats as None, in nested dicts, lists and tuples (JSON has no
    NaN): the summaries of ``mwm-sim`` and driver_node."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj
