"""`mwm-analyze BAG`: analyse a recording of the graph (rosbag2 folder, MCAP or SQLite).

Prints the summary of the working cycle recorded in BAG: fuel used [l], cycle time [s],
distance [m], energy flows [kJ], time in each gear [s], maximum loop pressures [bar], and the
completeness of the recording (state messages, gaps in machine time). Writes summary.json,
the time series (timeseries.csv, which pandas reads) and the thesis-style plots (plots/time.png,
plots/path.png: pedal/joystick, gear, engine speed, displacements, pressures, speed, slips) to
--out (default: BAG/analysis). ``--json`` prints the summary as one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import Any

from .bagio import read_messages

BAR = 1e5


def _flat(msg: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(msg):
        if f.name in ("header", "__msgtype__"):
            continue
        v = getattr(msg, f.name)
        if dataclasses.is_dataclass(v):
            out.update(_flat(v, f"{prefix}{f.name}_"))
        elif isinstance(v, (bool, int, float, str)):
            out[f"{prefix}{f.name}"] = v
    return out


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def load_columns(bag: str | Path) -> tuple[dict[str, list[Any]], dict[str, int]]:
    """Time series of a recording: one row per machine_state, with the last operator input,
    actuator command, environment and controller status received before it (op_*, cmd_*,
    env_*, ctl_* columns, as in mwm-sim's time series). Also the message counts per topic
    (machine_state_repeats: states the lockstep re-sent, left out of the series)."""
    rows: list[dict[str, Any]] = []
    latest: dict[str, dict[str, Any]] = {"op_": {}, "cmd_": {}, "env_": {}, "ctl_": {}}
    prefix = {
        "operator_input": "op_",
        "actuator_command": "cmd_",
        "work_environment": "env_",
        "controller_status": "ctl_",
    }
    counts: dict[str, int] = {}
    seen: set[int] = set()
    for topic, _t, msg in read_messages(bag):
        base = topic.rsplit("/", 1)[-1]
        counts[base] = counts.get(base, 0) + 1
        if base == "machine_state":
            stamp = _stamp(msg)
            if stamp in seen:  # a lockstep retry repeats a state: keep the first
                counts["machine_state_repeats"] = counts.get("machine_state_repeats", 0) + 1
                continue
            seen.add(stamp)
            row = {"t": float(msg.sim_time), "stamp_ns": stamp}
            row.update(_flat(msg))
            for d in latest.values():
                row.update(d)
            rows.append(row)
        elif base in prefix:
            latest[prefix[base]] = _flat(msg, prefix[base])
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    # inputs not received yet (the first states of a run) count as zero / false
    cols = {k: [r.get(k, 0.0) for r in rows] for k in keys}
    if cols:
        cols["route_s"] = cols["distance"]
    return cols, counts


def summarize(cols: dict[str, list[Any]], counts: dict[str, int]) -> dict[str, Any]:
    if not cols or not cols.get("t"):
        raise ValueError("the recording has no machine_state messages")
    t = cols["t"]
    n = len(t)
    dts = [b - a for a, b in zip(t, t[1:], strict=False)]
    tick = sorted(dts)[len(dts) // 2] if dts else 0.0
    gaps = [(a, b) for a, b in zip(t, t[1:], strict=False) if tick and b - a > 1.5 * tick]
    gears = cols["gear"]
    tig = {"1": 0.0, "2": 0.0, "shifting": 0.0}
    for g, d in zip(gears, dts, strict=False):
        tig["shifting" if g == 0 else str(int(g))] += d
    energy = {
        k[len("energy_") :]: (cols[k][-1] - cols[k][0]) / 1e3
        for k in cols
        if k.startswith("energy_")
    }
    return {
        "fuel_l": (cols["fuel_used"][-1] - cols["fuel_used"][0]) * 1e3,
        "cycle_time_s": t[-1] - t[0],
        "distance_m": cols["distance"][-1] - cols["distance"][0],
        "energy_kj": {k: round(v, 3) for k, v in energy.items()},
        "time_in_gear_s": {k: round(v, 3) for k, v in tig.items()},
        "max_pressure_a_bar": max(cols["pressure_a"]) / BAR,
        "max_pressure_b_bar": max(cols["pressure_b"]) / BAR,
        "max_speed_m_s": max(abs(v) for v in cols["velocity"]),
        "max_engine_speed_rpm": max(cols["engine_speed"]) * 30 / math.pi,
        "engine_stalled": bool(any(cols["engine_stalled"])),
        "state_messages": n,
        "state_tick_s": tick,
        "state_gaps": len(gaps),
        "first_gap": list(gaps[0]) if gaps else None,
        "message_counts": counts,
    }


def format_summary(s: dict[str, Any]) -> str:
    lines = [
        f"fuel used        {s['fuel_l']:.4f} l",
        f"cycle time       {s['cycle_time_s']:.2f} s",
        f"distance         {s['distance_m']:.2f} m",
        f"max speed        {s['max_speed_m_s']:.2f} m/s, "
        f"engine {s['max_engine_speed_rpm']:.0f} rpm",
        f"max pressures    A {s['max_pressure_a_bar']:.0f} bar, "
        f"B {s['max_pressure_b_bar']:.0f} bar",
        "time in gear     " + ", ".join(f"{k}: {v:.1f} s" for k, v in s["time_in_gear_s"].items()),
        f"recording        {s['state_messages']} states every {s['state_tick_s'] * 1e3:.1f} ms, "
        f"{s['state_gaps']} gaps",
        "energy flows [kJ]",
    ]
    lines += [f"  {k:22s} {v:12.2f}" for k, v in s["energy_kj"].items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="mwm-analyze", description=__doc__.split("\n")[0])
    ap.add_argument("bag", help="rosbag2 folder")
    ap.add_argument("--out", default="", help="output folder (default BAG/analysis)")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args(argv)
    bag = Path(a.bag)
    if not (bag / "metadata.yaml").exists():
        print(f"mwm-analyze: {bag} is not a rosbag2 folder (no metadata.yaml)", file=sys.stderr)
        return 2
    try:
        cols, counts = load_columns(bag)
        summary = summarize(cols, counts)
    except (ValueError, KeyError) as exc:
        print(f"mwm-analyze: {exc}", file=sys.stderr)
        return 2
    out = Path(a.out) if a.out else bag / "analysis"
    out.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    pd.DataFrame(cols).to_csv(out / "timeseries.csv", index=False)
    plots: list[str] = []
    if not a.no_plots:
        try:
            from mwm_cycles.cycles.plots import plot_run

            plots = [str(p) for p in plot_run(cols, f"recording {bag.name}", out / "plots")]
        except ImportError:  # pragma: no cover - mwm_cycles is part of the workspace
            pass
    summary["outputs"] = {"timeseries": str(out / "timeseries.csv"), "plots": plots}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if a.json:
        print(json.dumps(summary))
    else:
        print(format_summary(summary))
        print(f"time series: {out / 'timeseries.csv'}")
        for p in plots:
            print(f"plot: {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
