"""Summary of a run: fuel, cycle time, distance, energy flows, gears, pressures, phases.

``summarize`` returns a plain JSON-able dict (``mwm-sim run --json`` prints it):

* ``fuel_l`` [l], ``cycle_time_s`` [s] (scenario start to the end of its last segment: the
  state on which the driver said the scenario is done; the driver's final hold after it is not
  part of the cycle), ``fuel_at_min_bsfc_l`` (the engine's shaft work at the plant's best
  specific consumption, 210 g/kWh: a work-only fuel figure),
  ``distance_m`` [m] (path driven), ``mean_speed_m_s``, ``max_speed_m_s``;
* ``energy_kj``: each EnergyBalance flow over the run [kJ] (fuel energy, engine work, the
  losses, brake and loading work, the change of kinetic/potential/hydraulic energy;
  ``balance_error``: its change over the run);
* ``energy_table``: the fuel's chemical energy split into where it went, rows that add up to
  it (:func:`energy_table`); ``energy_balance``: the residual against its reference
  (:func:`energy_balance`);
* ``fuel_split``: the fuel split into the engine's own no-load share, the HST's drag and the
  work (:func:`fuel_split`); ``time_split``: the cycle time by what the operator did
  (:func:`time_split`);
* ``time_in_gear_s`` {"1", "2", "shifting"}, ``gear_shifts``;
* ``max_pressure_bar`` (the higher line), ``max_pressure_difference_bar``; ``pressure_peak``:
  the state of the highest pressure and the relief valve's flow then (:func:`pressure_peak`);
* ``stops``: each stop at a mark with its error [m]; ``max_stop_error_m``;
* ``phases``: one row per segment (time, path, fuel, mean speed);
* ``thesis``: the thesis' numbers for this scenario and mode, and our difference in %.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from mwm_plant.machine import (
    RAD_S_TO_RPM,
    MachineFacts,
    NoLoadModel,
    default_facts,
    no_load_model,
)

from .operator import StopRecord
from .scenario import Scenario
from .thesis import lookup, relative

BAR = 1.0e5

ENERGY_ROWS: tuple[tuple[str, str], ...] = (
    ("engine_heat", "engine: combustion heat (exhaust, coolant)"),
    ("engine_friction_loss", "engine: friction, engine brake"),
    ("pump_loss", "HST pump: torque and leakage losses"),
    ("motor_loss", "HST motor: torque and leakage losses"),
    ("line_loss", "HST loop: charge pump, relief, check valves"),
    ("gearbox_loss", "gearbox (teeth, synchroniser)"),
    ("differential_loss", "central differential"),
    ("tyre_slip_loss", "tyres: slip"),
    ("rolling_loss", "tyres: rolling resistance"),
    ("drag_loss", "body: air drag"),
    ("loading_work", "body: loading force, payload pick-up"),
    ("brake_loss", "brakes (service, park)"),
    ("kinetic_energy", "stored: kinetic energy (change)"),
    ("potential_energy", "stored: potential energy (change)"),
    ("hydraulic_energy", "stored: compressed oil (change)"),
    ("balance_error", "residual of the plant's balance"),
)
"""The rows of :func:`energy_table`: key (an EnergyBalance field, or ``engine_heat``) and label.
Every EnergyBalance field but ``fuel_energy`` and ``engine_work`` is one row (a test checks)."""

STORED_KEYS = ("kinetic_energy", "potential_energy", "hydraulic_energy")

BALANCE_BOUND = 0.005
"""Largest acceptable ``energy_balance.relative``: 0.5 % of the energy through the drivetrain
(the plant's own tests hold its kernel to this, ``mwm_plant/test/test_energy_and_stability``)."""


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
    plant_values: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The summary of a run; ``facts``: the machine's (fuel density, best specific consumption
    for ``fuel_at_min_bsfc_l``), ``plant_values``: its plant parameters (for ``fuel_split``);
    default: the packaged plant's. ``last``: the state on which the driver was done."""
    m = facts or default_facts()
    fuel_l = (float(last["fuel_used"]) - float(first["fuel_used"])) * 1000.0
    t_cycle = float(last["sim_time"]) - float(first["sim_time"])
    dist = float(last["distance"]) - float(first["distance"])
    e0, e1 = first["energy"], last["energy"]
    energy = {k: _r((float(e1[k]) - float(e0[k])) / 1000.0, 3) for k in e1}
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
        "energy_table": energy_table(e0, e1),
        "energy_balance": energy_balance(e0, e1),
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
        out["pressure_peak"] = pressure_peak(columns, m)
        split = fuel_split(columns, fuel_l, no_load_model(plant_values))
        if split is not None:
            out["fuel_split"] = split
        if "phase" in columns:
            out["time_split"] = time_split(scenario, columns)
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


def pressure_peak(c: Mapping[str, Sequence[Any]], facts: MachineFacts) -> dict[str, Any]:
    """The highest line pressure of a run and what the relief valves did then.

    The relief valves are cross-port and differential (``physics/hst.py``): one opens when
    the difference high - low exceeds ``hst.relief_pressure_bar`` and passes
    ``hst.relief_conductance_lpm_bar`` per bar above it. The low line is held at about the
    charge pressure by the check valves, so the high line reads the setting plus the charge
    pressure when it cracks, and more with the flow: ``relief_flow_l_min`` is that flow at the
    peak (from the difference and the characteristic)."""
    pa, pb = c["pressure_a"], c["pressure_b"]
    i = max(range(len(pa)), key=lambda k: max(pa[k], pb[k]))
    hi, lo = max(pa[i], pb[i]), min(pa[i], pb[i])
    dp_bar = (hi - lo) / BAR
    return {
        "t_s": _r(float(c["t"][i]), 2),
        "high_line_bar": _r(hi / BAR, 2),
        "low_line_bar": _r(lo / BAR, 2),
        "difference_bar": _r(dp_bar, 2),
        "relief_setting_bar": facts.relief_pressure_bar,
        "relief_flow_l_min": _r(
            max(dp_bar - facts.relief_pressure_bar, 0.0) * facts.relief_conductance_lpm_bar, 1
        ),
        "gear": int(c["gear"][i]),
        "engine_speed_rpm": _r(float(c["engine_speed"][i]) * RAD_S_TO_RPM, 1),
        "velocity_m_s": _r(float(c["velocity"][i]), 3),
    }


def _delta(e0: Mapping[str, Any], e1: Mapping[str, Any], key: str) -> float:
    return float(e1[key]) - float(e0[key])


def energy_table(e0: Mapping[str, Any], e1: Mapping[str, Any]) -> dict[str, Any]:
    """Where the fuel's chemical energy went between two EnergyBalance readings [kJ].

    ``rows`` (the keys of :data:`ENERGY_ROWS`) add up to ``fuel_energy_kj``:

    * engine heat = fuel energy - indicated work (engine work + engine friction), the
      combustion's heat to exhaust and coolant (the plant integrates the fuel energy, the
      shaft work and the friction work; the heat is their difference);
    * the engine's friction, the HST's losses by unit (pump, motor, loop), the driveline's,
      the tyres', the body's, the brakes';
    * the change of the stored energies (kinetic, potential, oil compression);
    * the residual: the change of the plant's ``balance_error`` (shaft work - losses - stored).

    ``sum_kj`` is the sum of the rounded rows (it closes to ``fuel_energy_kj`` within their
    rounding, 0.001 kJ a row).
    """
    d = {k: _delta(e0, e1, k) for k in e1}
    rows = {
        "engine_heat": d["fuel_energy"] - d["engine_work"] - d["engine_friction_loss"],
        **{k: d[k] for k, _ in ENERGY_ROWS if k != "engine_heat"},
    }
    rows_kj = {k: _r(v / 1000.0, 3) for k, v in rows.items()}
    return {
        "fuel_energy_kj": _r(d["fuel_energy"] / 1000.0, 3),
        "rows": rows_kj,
        "sum_kj": _r(sum(rows_kj.values()), 3),
    }


def energy_balance(e0: Mapping[str, Any], e1: Mapping[str, Any]) -> dict[str, Any]:
    """The residual of the plant's energy balance over the run, against its reference.

    The plant books every torque's and force's work downstream of the crankshaft; the residual
    (``balance_error``: engine shaft work - losses - stored energy change) is its integration
    error. Its reference is the energy that went through the drivetrain: the sum of the losses
    and of the magnitudes of the stored-energy changes (about the engine's shaft work in a
    working cycle). ``relative`` = |residual| / reference; ``ok`` when within
    :data:`BALANCE_BOUND`.
    """
    d = {k: _delta(e0, e1, k) for k in e1}
    losses = [k for k, _ in ENERGY_ROWS if k not in ("engine_heat", "balance_error")]
    losses = [k for k in losses if k not in STORED_KEYS and k != "engine_friction_loss"]
    ref = sum(d[k] for k in losses) + sum(abs(d[k]) for k in STORED_KEYS)
    res = d["balance_error"]
    rel = abs(res) / ref if ref > 0.0 else 0.0
    return {
        "residual_kj": _r(res / 1000.0, 4),
        "reference": "energy through the drivetrain: losses + |stored energy changes|",
        "reference_kj": _r(ref / 1000.0, 3),
        "relative": _r(rel, 6),
        "bound": BALANCE_BOUND,
        "ok": rel <= BALANCE_BOUND,
    }


def fuel_split(
    c: Mapping[str, Sequence[Any]], fuel_l: float, model: NoLoadModel
) -> dict[str, Any] | None:
    """The fuel of a run split by what the engine turned against [l], from the recorded
    states (``engine_speed``, ``engine_speed_demand``, ``engine_torque``, ``fuel_rate``).

    At a given speed the fuel rate is proportional to the combustion torque T_CO = engine
    torque + the engine's own friction and brake (``physics/engine.py``). Each state's fuel is
    shared out in this order, each part at most what is left:

    * ``engine_no_load_l``: the engine's own friction (what it burns at that speed with
      nothing on its shaft);
    * ``hst_drag_l``: the HST's drag: ``charge_pump_l`` (charge pump torque) and
      ``pump_spin_l`` (pump torque loss at zero pressure difference) (:class:`NoLoadModel`);
    * ``work_l``: the rest: the pump's pressure work (traction and every loss after it) and the
      engine's acceleration.

    The shares are integrated over the states (each state's rate over the tick before it) and
    scaled to ``fuel_l`` (the exact total); ``sampled_fuel_l`` is the plain integral of the
    sampled rate, its difference from ``fuel_l`` the sampling error. None without the columns.
    """
    need = ("t", "engine_speed", "engine_speed_demand", "engine_torque", "fuel_rate")
    if any(k not in c for k in need) or len(c["t"]) < 2:
        return None
    t, w, wde, tid, rate = (c[k] for k in need)
    own_f = charge_f = spin_f = work_f = 0.0
    t_charge = model.charge_pump_nm()
    for k in range(1, len(t)):
        dt = float(t[k]) - float(t[k - 1])
        q = float(rate[k]) * dt
        if q <= 0.0:
            continue
        wk = float(w[k])
        own = model.engine_own_nm(wk, float(wde[k]))
        t_co = float(tid[k]) + own
        if t_co <= 0.0:
            continue
        a = min(own, t_co)
        b = min(t_charge, t_co - a)
        s = min(model.pump_spin_nm(wk), t_co - a - b)
        own_f += q * a / t_co
        charge_f += q * b / t_co
        spin_f += q * s / t_co
        work_f += q * (t_co - a - b - s) / t_co
    sampled = (own_f + charge_f + spin_f + work_f) * 1000.0
    if sampled <= 0.0:
        return None
    k_l = fuel_l / sampled * 1000.0
    parts = {
        "engine_no_load_l": own_f * k_l,
        "charge_pump_l": charge_f * k_l,
        "pump_spin_l": spin_f * k_l,
        "work_l": work_f * k_l,
    }
    return {
        "engine_no_load_l": _r(parts["engine_no_load_l"]),
        "hst_drag_l": _r(parts["charge_pump_l"] + parts["pump_spin_l"]),
        "charge_pump_l": _r(parts["charge_pump_l"]),
        "pump_spin_l": _r(parts["pump_spin_l"]),
        "work_l": _r(parts["work_l"]),
        "sampled_fuel_l": _r(sampled),
    }


TIME_SPLIT_LABELS: dict[str, str] = {
    "driving_s": "driving",
    "final_approach_s": "final approach and stop at the marks",
    "dwell_s": "standing: loading, unloading (dwell)",
    "standstill_s": "standing: starting off, direction changes",
}


def time_split(scenario: Scenario, c: Mapping[str, Sequence[Any]]) -> dict[str, Any]:
    """The cycle time by what the operator was doing [s], from the driver's recorded
    ``phase`` per tick (each tick's phase holds until the next tick; the rows add up to the
    cycle time): ``final_approach_s`` (phase ``stop``: the last ``operator.approach_distance_m``
    before a mark at the creep speed ``operator.approach_speed_m_s``, and the stop),
    ``dwell_s`` (standing with the brake held for ``dwell_s``), ``standstill_s`` (phase
    ``drive`` at standstill: starting off, the pause before a direction change), ``driving_s``
    (the rest)."""
    t, ph, v = c["t"], c["phase"], c["velocity"]
    op = scenario.operator
    out = dict.fromkeys(TIME_SPLIT_LABELS, 0.0)
    for k in range(len(t) - 1):
        dt = float(t[k + 1]) - float(t[k])
        if ph[k] == "stop":
            out["final_approach_s"] += dt
        elif ph[k] == "dwell":
            out["dwell_s"] += dt
        elif abs(float(v[k])) < op.standstill_speed_m_s:
            out["standstill_s"] += dt
        else:
            out["driving_s"] += dt
    res: dict[str, Any] = {k: _r(x, 3) for k, x in out.items()}
    res["marks"] = sum(1 for s in scenario.segments if s.stop and s.length_m is not None)
    res["approach_distance_m"] = op.approach_distance_m
    res["approach_speed_m_s"] = op.approach_speed_m_s
    return res


def format_energy_table(s: Mapping[str, Any]) -> str:
    """The energy table of a summary, closing visibly: each row [kJ] and its share of the fuel
    energy, their sum against the fuel energy, the residual against its reference."""
    tab = s["energy_table"]
    fuel = tab["fuel_energy_kj"]
    lines = [f"  {'fuel chemical energy (LHV)':46s} {fuel:10.1f} kJ  100.0 %"]
    for key, label in ENERGY_ROWS:
        v = tab["rows"][key]
        pct = 100.0 * v / fuel if fuel else 0.0
        lines.append(f"    {label:44s} {v:10.1f} kJ {pct:6.1f} %")
    lines.append(
        f"  {'sum of the rows':46s} {tab['sum_kj']:10.1f} kJ  (fuel energy - sum = "
        f"{fuel - tab['sum_kj']:+.3f} kJ)"
    )
    b = s.get("energy_balance")
    if b:
        lines.append(
            f"  residual {b['residual_kj']:+.3f} kJ = {100 * b['relative']:.3f} % of the "
            f"{b['reference_kj']:.1f} kJ through the drivetrain (bound "
            f"{100 * b['bound']:.1f} %: {'ok' if b['ok'] else 'EXCEEDED'})"
        )
    return "\n".join(lines)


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
    pk = s.get("pressure_peak")
    if pk and pk["relief_flow_l_min"] > 0.0:
        gear = "shifting" if pk["gear"] == 0 else f"gear {pk['gear']}"
        lines.append(
            f"  pressure peak {pk['high_line_bar']:.1f} bar at t = {pk['t_s']:.2f} s ({gear}): "
            f"{pk['difference_bar']:.1f} bar over the low line's {pk['low_line_bar']:.1f} bar, "
            f"the relief (cracks at {pk['relief_setting_bar']:.0f} bar difference) passes "
            f"{pk['relief_flow_l_min']:.0f} l/min"
        )
    fs = s.get("fuel_split")
    if fs:
        lines.append(
            f"  fuel split [l]: engine no-load {fs['engine_no_load_l']:.4f}, HST drag "
            f"{fs['hst_drag_l']:.4f} (charge pump {fs['charge_pump_l']:.4f}, pump spin "
            f"{fs['pump_spin_l']:.4f}), work {fs['work_l']:.4f}"
        )
    lines.append("  energy [kJ]: where the fuel energy went")
    lines.append(format_energy_table(s))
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
