"""Our figures against the thesis', explained from a run's own summary.

``python -m mwm_cycles.cycles.explain SUMMARY.json...`` (the end of ``ros2_ws/run_cycle.sh``)
prints one row per run (fuel, cycle time, distance, the thesis' numbers beside them), the
optimal-vs-normal comparison when both modes of a scenario are given, and a few lines that say
where the fuel and the time go, every number from the summaries (``mwm-sim run --json``, the
driver's ``summary_file``, mwm-analyze's ``summary.json``) and from the plant's parameters
(:class:`mwm_plant.machine.NoLoadModel`):

* fuel: the split of ``fuel_split`` (the engine's own no-load fuel, the HST's drag, the work),
  the no-load fuel rates at the demanded engine speed, the work-only figure
  ``fuel_at_min_bsfc_l`` against the thesis' fuel;
* time: the split of ``time_split`` (driving, the final approach to the marks at the creep
  speed, dwell, standing) and where the optimal mode gains its time.

:func:`explain` returns the lines (the README's explanation is checked against them,
``test/test_explain.py``). Exit codes: 0, 2 a file that cannot be read (one line naming it).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from mwm_plant.machine import RPM_TO_RAD_S, NoLoadModel, default_facts, no_load_model

from .thesis import relative

DEMAND_RPM = 2000.0
"""The no-load rates are quoted at the run's highest engine speed (to 100 rpm), else here."""


def _pct(part: float, whole: float) -> float:
    return 100.0 * part / whole if whole else math.nan


def table_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """One row per run, the thesis' numbers beside ours; the optimal-vs-normal comparison of
    a scenario run in both modes."""
    out = [f"{'mode':8s} {'fuel [l]':>10s} {'time [s]':>9s} {'dist [m]':>9s}  thesis fuel / time"]
    for r in rows:
        th = r.get("thesis") or {}
        ref = f"{th['fuel_l']:.4f} l / {th['cycle_time_s']:.1f} s" if th else "-"
        out.append(
            f"{r['drive_mode']:8s} {r['fuel_l']:10.4f} {r['cycle_time_s']:9.2f} "
            f"{r['distance_m']:9.2f}  {ref}"
        )
    for n, o in _pairs(rows):
        line = (
            f"optimal vs normal: fuel {relative(o['fuel_l'], n['fuel_l']):+.1f} %, "
            f"time {relative(o['cycle_time_s'], n['cycle_time_s']):+.1f} %"
        )
        tn, to = n.get("thesis"), o.get("thesis")
        if tn and to:
            line += (
                f" (thesis: fuel {relative(to['fuel_l'], tn['fuel_l']):+.1f} %, "
                f"time {relative(to['cycle_time_s'], tn['cycle_time_s']):+.1f} %)"
            )
        out.append(line)
    return out


def _pairs(rows: Sequence[Mapping[str, Any]]) -> list[tuple[Mapping[str, Any], Mapping[str, Any]]]:
    """(normal, optimal) summaries of the same scenario."""
    pairs = []
    for n in rows:
        if n.get("drive_mode") != "normal":
            continue
        for o in rows:
            if o.get("drive_mode") == "optimal" and o.get("scenario") == n.get("scenario"):
                pairs.append((n, o))
    return pairs


def no_load_lines(model: NoLoadModel, rpm: float = DEMAND_RPM) -> list[str]:
    """The no-load fuel rates at ``rpm``: the engine alone, and with the HST's drag."""
    w = rpm * RPM_TO_RAD_S
    charge, spin, drag_nm = model.charge_pump_nm(), model.pump_spin_nm(w), model.hst_drag_nm(w)
    drag_kw = drag_nm * w / 1e3
    alone = model.fuel_rate_l_h(w, 0.0)
    coupled = model.fuel_rate_l_h(w, drag_nm)
    return [
        f"  no load at {rpm:.0f} rpm: the engine alone {alone:.2f} l/h (friction "
        f"{model.engine_own_nm(w, w):.1f} N m); with the HST",
        f"    {coupled:.2f} l/h: charge pump {charge:.2f} + pump spin {spin:.2f} N m = "
        f"{drag_kw:.2f} kW of drag, {coupled - alone:.2f} l/h",
    ]


WORK_ABOUT = (0.8, 1.25)  # the work-only fuel is "about" the thesis' fuel within these ratios


def fuel_lines(s: Mapping[str, Any], model: NoLoadModel) -> list[str]:
    """Where the fuel of one run went, against the thesis' figure."""
    fs = s.get("fuel_split")
    if not fs:
        return []
    fuel = float(s["fuel_l"])
    th = s.get("thesis") or {}
    head = f"fuel, {s['drive_mode']} mode: {fuel:.4f} l"
    if th:
        head += f" = {fuel / th['fuel_l']:.2f} x the thesis' {th['fuel_l']:.4f} l"
    rows = (
        ("engine no-load (its own friction at the speeds it ran)", fs["engine_no_load_l"]),
        ("HST drag (charge pump, pump spin loss)", fs["hst_drag_l"]),
        ("work (pump pressure work: traction, losses after it)", fs["work_l"]),
    )
    lines = [head + ":"]
    lines += [f"  {label:55s} {v:.4f} l {_pct(v, fuel):3.0f} %" for label, v in rows]
    rpm = s.get("max_engine_speed_rpm")  # quoted at it, to 100 rpm
    lines += no_load_lines(model, round(float(rpm), -2) if rpm else DEMAND_RPM)
    if th and "fuel_at_min_bsfc_l" in s:
        work_l, th_l = float(s["fuel_at_min_bsfc_l"]), float(th["fuel_l"])
        lines.append(
            f"  the shaft work alone ({s['energy_kj']['engine_work']:.0f} kJ) at the map's best "
            f"{default_facts().bsfc_min_g_kwh:.0f} g/kWh: {work_l:.4f} l,"
        )
        ratio = work_l / th_l
        if ratio > WORK_ABOUT[1]:
            lines.append(
                f"    {ratio:.2f} x the thesis' {th_l:.4f} l: our cycle asks more work than the "
                "thesis' fuel can pay for"
            )
        elif ratio < WORK_ABOUT[0]:
            lines.append(
                f"    {ratio:.2f} x the thesis' {th_l:.4f} l: the thesis' fuel has room for "
                "no-load fuel"
            )
        else:
            lines.append(
                f"    about the thesis' {th_l:.4f} l ({ratio:.2f} x): its figures leave little "
                "room for no-load fuel"
            )
    return lines


def saving_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Where the optimal mode saves its fuel: optimal vs normal for each part of the split."""
    lines: list[str] = []
    keys = (("engine no-load", "engine_no_load_l"), ("HST drag", "hst_drag_l"), ("work", "work_l"))
    for n, o in _pairs(rows):
        fn, fo = n.get("fuel_split"), o.get("fuel_split")
        if not fn or not fo:
            continue
        parts = ", ".join(f"{label} {relative(fo[k], fn[k]):+.1f} %" for label, k in keys)
        lines.append(f"  optimal vs normal by part: {parts}")
    return lines


def _fixed_s(ts: Mapping[str, Any]) -> float:
    return float(ts["final_approach_s"]) + float(ts["dwell_s"]) + float(ts["standstill_s"])


def time_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Where the cycle time goes, and where the optimal mode gains its time."""
    lines: list[str] = []
    for s in rows:
        ts = s.get("time_split")
        if not ts:
            continue
        th = s.get("thesis") or {}
        head = f"time, {s['drive_mode']} mode: {s['cycle_time_s']:.2f} s"
        if th:
            head += (
                f" ({relative(s['cycle_time_s'], th['cycle_time_s']):+.1f} % against the "
                f"thesis' {th['cycle_time_s']:.1f} s)"
            )
        lines += [
            head + ":",
            f"  driving {ts['driving_s']:.1f} s, final approach to the "
            f"{ts['marks']} mark{'' if int(ts['marks']) == 1 else 's'} "
            f"{ts['final_approach_s']:.1f} s (the last {ts['approach_distance_m']:g} m at "
            f"{ts['approach_speed_m_s']:g} m/s,",
            f"  then the stop), dwell {ts['dwell_s']:.1f} s, standing {ts['standstill_s']:.1f} s",
        ]
    for n, o in _pairs(rows):
        tn, to = n.get("time_split"), o.get("time_split")
        if not tn or not to:
            continue
        saved = float(n["cycle_time_s"]) - float(o["cycle_time_s"])
        lines += [
            f"approach, dwell and standing: {_fixed_s(tn):.1f} s (normal), {_fixed_s(to):.1f} s "
            f"(optimal); the optimal mode gains",
            f"  its {saved:.1f} s while driving "
            f"({relative(float(to['driving_s']), float(tn['driving_s'])):+.1f} % of the driving "
            f"time), {relative(o['cycle_time_s'], n['cycle_time_s']):+.1f} % of the cycle",
        ]
    return lines


def explain(rows: Sequence[Mapping[str, Any]], model: NoLoadModel | None = None) -> list[str]:
    """The table, then the fuel and time explanation lines of the runs ``rows``."""
    m = model or no_load_model()
    lines = table_lines(rows)
    normal = [r for r in rows if r.get("drive_mode") == "normal"]
    for s in normal[:1] or list(rows[:1]):
        lines += fuel_lines(s, m)
    lines += saving_lines(rows)
    lines += time_lines(rows)
    return lines


@lru_cache(maxsize=4)
def shipped_text(scenario: str = "mode_b") -> str:
    """The explanation of a shipped scenario run offline in both modes, as a README block
    (``ros2_ws/gen_docs.py``): what the main job ends with (its lockstep runs equal the
    offline ones)."""
    from .runner import run_scenario
    from .scenario import load_scenario

    sc = load_scenario(scenario)
    rows = [run_scenario(sc, drive_mode=m).summary for m in ("normal", "optimal")]
    return "```\n" + "\n".join(explain(rows)) + "\n```"


def load(path: str) -> dict[str, Any]:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:  # a recording or a figure given as the summary
        raise ValueError(
            f"{path}: not a run summary: a summary is a JSON text file (summary.json of "
            "mwm-sim run or mwm-analyze), this file is binary"
        ) from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not a summary (JSON: {exc.msg}, line {exc.lineno})") from None
    if not isinstance(doc, dict) or not {"drive_mode", "fuel_l", "cycle_time_s"} <= set(doc):
        raise ValueError(f"{path}: not a run summary (needs drive_mode, fuel_l, cycle_time_s)")
    return doc


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] in ("-h", "--help"):
        print((__doc__ or "").split("\n\n")[0])
        print("usage: python -m mwm_cycles.cycles.explain SUMMARY.json [SUMMARY.json ...]")
        return 0 if args else 2
    try:
        rows = [load(a) for a in args]
    except ValueError as exc:
        print(f"explain: {exc}", file=sys.stderr)
        return 2
    print("\n".join(explain(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
