"""`mwm-analyze BAG`: analyse a recording of the graph (rosbag2 folder, MCAP file or SQLite).

Prints the summary of the working cycle recorded in BAG: fuel used [l], cycle time [s],
distance [m], energy flows [kJ], time in each gear [s], maximum loop pressures [bar], and the
completeness of the recording (state messages, gaps in machine time, messages lost before the
recorder). BAG is a rosbag2 folder or an .mcap file (also one without its metadata.yaml).
Writes summary.json, the time series (timeseries.csv, which pandas reads; with ``--parquet``
also timeseries.parquet, which needs pyarrow: without it one line, exit 2) and the
thesis-style plots (plots/time.png, plots/path.png: pedal/joystick, gear, engine speed,
displacements, pressures, speed, slips) to --out (default: BAG/analysis). ``--json`` prints the
summary as one JSON object.

A damaged recording (a chunk whose CRC fails, overwritten bytes, fewer messages than its summary
or metadata.yaml list) is refused with one line saying what was lost (time spans, messages per
topic), exit code 2; ``--partial`` analyses what is whole after a warning. A recording its
recorder did not close (killed) is read up to its last whole chunk, with a warning;
``--repair`` rewrites such a recording (summary, footer, metadata.yaml) so that rosbags, the
mcap library and ``ros2 bag`` read it again, keeping the original as ``<file>.orig``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mwm_common.cli import ArgumentParser, doc_line, output_problem, require_parquet, run_tool
from mwm_common.ros_messages import msg_to_dict
from mwm_cycles.cycles.metrics import (
    energy_balance,
    energy_table,
    format_energy_table,
    fuel_split,
)
from mwm_plant.machine import no_load_model

from .bagcheck import Recording, RecordingError, describe_losses, open_recording, repair
from .bagio import typestore
from .health import Health, exit_code, format_verdict
from .progress import DRIVER_STATUS_SUFFIX

BAR = 1e5


class DamagedRecording(RecordingError):
    """The recording misses data in its middle (and no partial read was asked for)."""


def damage_text(rec: Recording) -> str:
    """What a damaged recording lost, in one line ('' when nothing)."""
    parts = []
    if rec.damage:
        parts.append(describe_losses(rec, rec.damage))
    if rec.state == "repaired" and rec.custom.get("mwm_repair_lost"):
        parts.append("before its repair: " + rec.custom["mwm_repair_lost"])
    return "; ".join(parts)


def end_text(rec: Recording) -> str:
    """The warning for a recording its recorder did not close ('' when closed)."""
    if rec.closed and rec.state != "open":
        if rec.state == "repaired" and rec.custom.get("mwm_repair_lost_at_end"):
            return (
                "repaired after a crash; lost at the end: " + rec.custom["mwm_repair_lost_at_end"]
            )
        return ""
    t_end = (rec.messages[-1][1] - rec.start_ns) * 1e-9 if rec.messages else 0.0
    period = rec.custom.get("mwm_flush_period_s", "")
    pending = f"at most its last {period} s" if period else "its last messages"
    lost = pending + " (the chunk it had not written yet)"
    if rec.tail:
        lost += "; " + describe_losses(rec, rec.tail)
    return (
        f"the recording was not closed (its recorder was killed?): read {len(rec.messages)} "
        f"messages from {rec.chunks} whole chunks, t = 0-{t_end:.2f} s; lost at the end: {lost}"
    )


def load_columns(
    bag: str | Path | Recording, partial: bool = False
) -> tuple[dict[str, list[Any]], dict[str, int]]:
    """Time series of a recording: one row per machine_state, with the last operator input,
    actuator command, environment and controller status received before it (op_*, cmd_*,
    env_*, ctl_* columns, as in mwm-sim's time series). Also the message counts per topic
    (machine_state_repeats: states the lockstep re-sent, left out of the series;
    undecodable: messages that do not deserialise). DamagedRecording when data is missing in
    the middle of the recording, unless ``partial``."""
    rec = bag if isinstance(bag, Recording) else open_recording(bag)
    lost = damage_text(rec)
    if lost and not partial:
        raise DamagedRecording(f"{rec.path} is damaged: lost {lost}")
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
    ts = typestore()
    for topic, _t, raw in rec.messages:
        base = topic.rsplit("/", 1)[-1]
        if base not in prefix and base != "machine_state":
            counts[base] = counts.get(base, 0) + 1
            continue
        try:
            msg = ts.deserialize_cdr(raw, rec.types[topic])
        except Exception:  # noqa: BLE001 - a message that does not decode is damage
            counts["undecodable"] = counts.get("undecodable", 0) + 1
            continue
        counts[base] = counts.get(base, 0) + 1
        if base == "machine_state":
            state = msg_to_dict(msg)
            stamp = state["stamp_ns"]
            if stamp in seen:  # a lockstep retry repeats a state: keep the first
                counts["machine_state_repeats"] = counts.get("machine_state_repeats", 0) + 1
                continue
            seen.add(stamp)
            row = {"t": state["sim_time"], **state}
            for d in latest.values():
                row.update(d)
            rows.append(row)
        else:
            latest[prefix[base]] = msg_to_dict(msg, prefix[base], stamp=False)
    if counts.get("undecodable") and not partial:
        raise DamagedRecording(
            f"{rec.path} is damaged: {counts['undecodable']} messages do not decode"
        )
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


def plot_columns(cols: dict[str, list[Any]]) -> dict[str, list[Any]]:
    """The columns for the plots: operator-input columns a recording does not have (a graph
    without driver, an ECU run) as NaN, which plots as nothing."""
    from dataclasses import fields

    from mwm_common.messages import OperatorInput

    n = len(cols.get("t", []))
    missing = {
        f"op_{f.name}": [math.nan] * n
        for f in fields(OperatorInput)
        if f"op_{f.name}" not in cols and f.name not in ("header", "stamp_ns", "seq")
    }
    return {**missing, **cols} if missing else cols


def recording_info(rec: Recording) -> dict[str, Any]:
    """Completeness of a recording: messages received and lost before the recorder (its own
    counts, from publication sequence numbers), damage, an unclosed end."""
    state = next(
        ((r, n) for t, (r, n) in rec.recorder.items() if t.endswith("machine_state")), None
    )
    return {
        "recorder_received_lost": {t: list(v) for t, v in rec.recorder.items()},
        "states_received": state[0] if state else None,
        "states_lost_before_recorder": state[1] if state else None,
        "closed": rec.closed and rec.state != "open",
        "state": rec.state,
        "damage": damage_text(rec),
        "lost_at_end": end_text(rec),
        "chunks": rec.chunks,
    }


def driver_statuses(rec: Recording) -> Iterator[dict[str, str]]:
    """The values of every status the scenario driver (``driver_node``: its status name ends in
    :data:`~.progress.DRIVER_STATUS_SUFFIX`) recorded in ``diagnostics``, in recording order;
    a message that does not deserialize is skipped (load_columns counts it as damage)."""
    ts = typestore()
    for topic, _t_ns, raw in rec.messages:
        if topic.rsplit("/", 1)[-1] != "diagnostics":
            continue
        try:
            msg = ts.deserialize_cdr(raw, rec.types[topic])
        except Exception:  # noqa: BLE001 - counted as damage by load_columns
            continue
        for st in msg.status:
            if st.name.endswith(DRIVER_STATUS_SUFFIX):
                yield {kv.key: kv.value for kv in st.values}


def recording_run(rec: Recording) -> dict[str, Any]:
    """What ran in a recording: the scenario and drive mode its scenario driver reported in
    its recorded ``diagnostics`` ('' without a driver), and when the recording started
    (``recorded_utc``, ISO 8601: the writer's wall clock, else the file's time)."""
    from datetime import UTC, datetime

    from .bagwriter import STARTED_KEY

    keys = ("scenario", "drive_mode", "title", "scenario_file", "scenario_set")
    found = dict.fromkeys(keys, "")
    for values in driver_statuses(rec):
        if values.get("scenario") and values.get("drive_mode"):
            found = {k: values.get(k, "") for k in keys}
            break
    started = rec.custom.get(STARTED_KEY, "")
    if not started and rec.files:
        mtime = min(f.stat().st_mtime for f in rec.files)
        started = datetime.fromtimestamp(mtime, UTC).isoformat(timespec="seconds")
    return {**found, "recorded_utc": started}


def recording_scenario(run: dict[str, Any]) -> Any:
    """The scenario of a recording (:func:`recording_run`) as its driver ran it (its file, else
    its name, with its ``scenario_set``), or None when it cannot be loaded here."""
    from mwm_cycles.cycles.scenario import ScenarioError, load_scenario, parse_set

    if not run.get("scenario"):
        return None
    sets = parse_set([s for s in run.get("scenario_set", "").split(",") if s.strip()]) or None
    file = run.get("scenario_file", "")
    for source in ([file] if file and Path(file).is_file() else []) + [run["scenario"]]:
        try:
            return load_scenario(source, sets).with_drive_mode(run["drive_mode"])
        except (ScenarioError, OSError, ValueError):  # not found here
            continue
    return None


def run_plots(cols: dict[str, list[Any]], run: dict[str, Any], bag: Path, out: Path) -> list[str]:
    """The figures of a recording (``mwm_cycles.cycles.plots.plot_run``): titled with the
    scenario, drive mode and date of the run; the scenario's segments marked (the driver's
    segments, replayed on the recorded states)."""
    from mwm_cycles.cycles.plots import driver_segments, plot_run

    cols = plot_columns(cols)
    scenario = recording_scenario(run)
    if scenario is not None and scenario.segments and cols.get("t"):
        cols = {**cols, **driver_segments(scenario, cols)}
    files = plot_run(cols, recording_title(run, scenario, bag), out / "plots",
                     f"live graph recording {bag}", scenario)  # fmt: skip
    return [str(p) for p in files]


def recording_title(run: dict[str, Any], scenario: Any, bag: Path) -> str:
    """The figures' title: the scenario's title (else its name), the drive mode and the date
    of the recording; a recording without scenario driver is named by its folder."""
    from datetime import datetime

    from mwm_cycles.cycles.plots import run_title

    when = datetime.fromisoformat(run["recorded_utc"]) if run["recorded_utc"] else None
    if not run["scenario"]:
        return run_title(f"recording {bag.name} (no scenario driver)", "", when)
    name = run.get("title") or (scenario.title if scenario is not None else "") or run["scenario"]
    return run_title(name, run["drive_mode"], when)


def recording_health(
    rec: Recording,
    state_gaps: int | None = None,
    states: int = 0,
    states_missing: int | None = None,
) -> dict[str, Any]:
    """The health verdict (:mod:`mwm_bringup.health`) of a recording: the recorded
    ``diagnostics`` at their receive times, lockstep when /clock was recorded, the end of the
    run at the driver's last operator_input (else the last machine_state)."""
    ts = typestore()
    lockstep = any(t.rsplit("/", 1)[-1] == "clock" for t, _, _ in rec.messages)
    health = Health(
        lockstep=lockstep,
        state_gaps=state_gaps,
        recorded_states=states,
        states_missing=states_missing,
    )
    end = {"operator_input": None, "machine_state": None}
    for topic, t_ns, raw in rec.messages:
        base = topic.rsplit("/", 1)[-1]
        if base in end:
            end[base] = t_ns * 1e-9
        if base != "diagnostics":
            continue
        try:
            msg = ts.deserialize_cdr(raw, rec.types[topic])
        except Exception:  # noqa: BLE001 - counted as damage by load_columns
            continue
        for st in msg.status:
            health.add(t_ns * 1e-9, st.name, {kv.key: kv.value for kv in st.values})
    stop = end["operator_input"] if end["operator_input"] is not None else end["machine_state"]
    return health.verdict(stop)


def driver_cycle(rec: Recording) -> dict[str, Any] | None:
    """The cycle as the scenario driver recorded it in its diagnostics (``driver_node``:
    ``cycle_start_sim_time_s``, ``cycle_end_sim_time_s``, scenario, drive mode): the machine
    times of the first state and of the state the scenario ended on. None when no driver said
    (a graph without driver, an ECU run, a run that did not end)."""
    found: dict[str, Any] | None = None
    for v in driver_statuses(rec):
        if v.get("cycle_end_sim_time_s"):
            found = {
                "scenario": v.get("scenario", ""),
                "drive_mode": v.get("drive_mode", ""),
                "status": v.get("status", ""),
                "start_s": float(v["cycle_start_sim_time_s"]),
                "end_s": float(v["cycle_end_sim_time_s"]),
            }
    return found


def _state_at(cols: dict[str, list[Any]], i: int) -> dict[str, Any]:
    """Row ``i`` of the time series as a state dict with its nested ``energy``."""
    row = {k: v[i] for k, v in cols.items()}
    row["energy"] = {k[len("energy_") :]: v for k, v in row.items() if k.startswith("energy_")}
    return row


def summarize(
    cols: dict[str, list[Any]],
    counts: dict[str, int],
    rec: Recording | None = None,
    cycle: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The summary of a recording. The cycle figures (fuel, time, distance, energy, gears,
    pressures) are those of the driver's cycle (``cycle``, default: :func:`driver_cycle` of
    ``rec``): from its first state to the state it ended on, as in the driver's summary;
    without one, of the whole recording (``cycle.source``)."""
    if not cols or not cols.get("t"):
        raise ValueError("the recording has no machine_state messages")
    if cycle is None and rec is not None:
        cycle = driver_cycle(rec)
    t_all = cols["t"]
    n = len(t_all)
    dts_all = [b - a for a, b in zip(t_all, t_all[1:], strict=False)]
    tick = sorted(dts_all)[len(dts_all) // 2] if dts_all else 0.0
    gaps = [(a, b) for a, b in zip(t_all, t_all[1:], strict=False) if tick and b - a > 1.5 * tick]
    missing = sum(round((b - a) / tick) - 1 for a, b in gaps)  # the states the gaps lack
    i0, i1 = 0, n - 1
    if cycle is not None:
        i0 = next((i for i, x in enumerate(t_all) if x >= cycle["start_s"] - 1e-9), 0)
        i1 = next((i for i, x in enumerate(t_all) if x >= cycle["end_s"] - 1e-9), n - 1)
    c = {k: v[i0 : i1 + 1] for k, v in cols.items()}
    t = c["t"]
    dts = [b - a for a, b in zip(t, t[1:], strict=False)]
    gears = c["gear"]
    tig = {"1": 0.0, "2": 0.0, "shifting": 0.0}
    for g, d in zip(gears, dts, strict=False):
        tig["shifting" if g == 0 else str(int(g))] += d
    first, last = _state_at(c, 0), _state_at(c, len(t) - 1)
    energy = {k: (last["energy"][k] - first["energy"][k]) / 1e3 for k in last["energy"]}
    fuel_l = (c["fuel_used"][-1] - c["fuel_used"][0]) * 1e3
    split = fuel_split(c, fuel_l, no_load_model())
    return {
        "fuel_l": fuel_l,
        "cycle_time_s": t[-1] - t[0],
        "distance_m": c["distance"][-1] - c["distance"][0],
        "cycle": {
            "source": "driver" if cycle is not None else "whole recording",
            **({k: cycle[k] for k in ("scenario", "drive_mode", "status")} if cycle else {}),
            "start_s": t[0],
            "end_s": t[-1],
            "recording_end_s": t_all[-1],
        },
        "energy_kj": {k: round(v, 3) for k, v in energy.items()},
        "energy_table": energy_table(first["energy"], last["energy"]),
        "energy_balance": energy_balance(first["energy"], last["energy"]),
        **({"fuel_split": split} if split is not None else {}),
        "time_in_gear_s": {k: round(v, 3) for k, v in tig.items()},
        "max_pressure_a_bar": max(c["pressure_a"]) / BAR,
        "max_pressure_b_bar": max(c["pressure_b"]) / BAR,
        "max_speed_m_s": max(abs(v) for v in c["velocity"]),
        "max_engine_speed_rpm": max(c["engine_speed"]) * 30 / math.pi,
        "engine_stalled": bool(any(cols["engine_stalled"])),
        "state_messages": n,
        "state_tick_s": tick,
        "state_gaps": len(gaps),
        "states_missing": missing,
        "first_gap": list(gaps[0]) if gaps else None,
        "message_counts": counts,
        **({"recording": recording_info(rec)} if rec is not None else {}),
        **({"health": recording_health(rec, len(gaps), n, missing)} if rec is not None else {}),
    }


def format_summary(s: dict[str, Any]) -> str:
    cyc = s.get("cycle", {})
    span = (
        f"the driver's cycle, t = {cyc['start_s']:.2f}-{cyc['end_s']:.2f} s of a recording to "
        f"{cyc['recording_end_s']:.2f} s"
        if cyc.get("source") == "driver"
        else "the whole recording (no driver's cycle in it)"
    )
    lines = [
        f"cycle            {span}" if cyc else "",
        f"fuel used        {s['fuel_l']:.4f} l",
        f"cycle time       {s['cycle_time_s']:.2f} s",
        f"distance         {s['distance_m']:.2f} m",
        f"max speed        {s['max_speed_m_s']:.2f} m/s, "
        f"engine {s['max_engine_speed_rpm']:.0f} rpm",
        f"max pressures    A {s['max_pressure_a_bar']:.0f} bar, "
        f"B {s['max_pressure_b_bar']:.0f} bar",
        "time in gear     " + ", ".join(f"{k}: {v:.1f} s" for k, v in s["time_in_gear_s"].items()),
        f"recording        {s['state_messages']} states every {s['state_tick_s'] * 1e3:.1f} ms, "
        f"{s['state_gaps']} gaps ({s.get('states_missing', 0)} states missing)",
    ]
    info = s.get("recording")
    if info and info["states_received"] is not None:
        n, k = info["states_received"], info["states_lost_before_recorder"]
        rep = s["message_counts"].get("machine_state_repeats", 0)
        lines.append(
            f"recorder         recorded {n} of {n + k} states; {k} lost before the recorder"
            + (f" (state messages, with {rep} lockstep repeats)" if rep else "")
        )
    if info and info["lost_at_end"]:
        lines.append(f"not closed       {info['lost_at_end']}")
    if info and info["damage"]:
        lines.append(f"damaged          lost {info['damage']}")
    if s.get("health"):
        lines.append(f"health           {format_verdict(s['health'])}")
    fs = s.get("fuel_split")
    if fs:
        lines.append(
            f"fuel split       engine no-load {fs['engine_no_load_l']:.4f} l, HST drag "
            f"{fs['hst_drag_l']:.4f} l, work {fs['work_l']:.4f} l"
        )
    lines.append("energy [kJ]: where the fuel energy went")
    lines.append(format_energy_table(s))
    return "\n".join(x for x in lines if x)


def build_parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(prog="mwm-analyze", description=doc_line(__doc__))
    ap.add_argument(
        "bag",
        metavar="BAG",
        help="the recording: a rosbag2 folder (metadata.yaml + MCAP, or SQLite) or an .mcap file",
    )
    ap.add_argument(
        "--out", default="", metavar="DIR", help="output folder (default: BAG/analysis)"
    )
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ap.add_argument("--no-plots", action="store_true", help="no PNG figures (faster)")
    ap.add_argument(
        "--parquet",
        action="store_true",
        help="the time series also as timeseries.parquet (needs pyarrow; CSV always)",
    )
    ap.add_argument(
        "--partial",
        action="store_true",
        help="analyse what is whole of a damaged recording (after a warning) instead of exit 2",
    )
    ap.add_argument(
        "--repair",
        action="store_true",
        help="rewrite a recording left by a crash or damaged from its whole chunks, so that "
        "every reader opens it (the original is kept as <file>.orig); no analysis",
    )
    return ap


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    if a.parquet:
        require_parquet("--parquet")
    problem = output_problem(a.out, "--out", folder=True) if a.out else ""
    if problem:
        print(f"mwm-analyze: {problem}", file=sys.stderr)
        return 2
    bag = Path(a.bag)
    try:
        if a.repair:
            _rec, line = repair(bag)
            print(line)
            return 0
        rec = open_recording(bag)
        lost = damage_text(rec)
        if lost:
            if not a.partial:
                print(
                    f"mwm-analyze: {rec.path} is damaged: lost {lost}; --partial analyses the rest",
                    file=sys.stderr,
                )
                return 2
            print(f"mwm-analyze: warning: {rec.path} is damaged: lost {lost}", file=sys.stderr)
        ending = end_text(rec)
        if ending:
            print(f"mwm-analyze: warning: {rec.path}: {ending}", file=sys.stderr)
        for note in rec.notes:
            print(f"mwm-analyze: warning: {rec.path}: {note}", file=sys.stderr)
        cols, counts = load_columns(rec, partial=a.partial)
        summary = summarize(cols, counts, rec)
    except (RecordingError, ValueError, KeyError) as exc:
        print(f"mwm-analyze: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    info = summary["recording"]
    if info["states_lost_before_recorder"]:
        print(
            f"mwm-analyze: warning: {info['states_lost_before_recorder']} states were lost "
            "before the recorder",
            file=sys.stderr,
        )
    bag = rec.path
    run = recording_run(rec)  # what ran, when: for the summary and the figures' titles
    summary.update({k: run[k] for k in ("scenario", "drive_mode", "title", "recorded_utc")})
    out = Path(a.out) if a.out else bag / "analysis"
    out.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    frame = pd.DataFrame(cols)
    frame.to_csv(out / "timeseries.csv", index=False)
    if a.parquet:
        frame.to_parquet(out / "timeseries.parquet", index=False)
    plots: list[str] = []
    if not a.no_plots:
        try:
            plots = run_plots(cols, run, bag, out)
        except ImportError:  # pragma: no cover - mwm_cycles is part of the workspace
            pass
    summary["outputs"] = {"timeseries": str(out / "timeseries.csv"), "plots": plots}
    if a.parquet:
        summary["outputs"]["timeseries_parquet"] = str(out / "timeseries.parquet")
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if a.json:
        print(json.dumps(summary))
    else:
        print(format_summary(summary))
        print(f"time series: {out / 'timeseries.csv'}")
        if a.parquet:
            print(f"time series: {out / 'timeseries.parquet'}")
        for p in plots:
            print(f"plot: {p}")
    return exit_code(summary["health"])


if __name__ == "__main__":
    sys.exit(run_tool("mwm-analyze", main))
