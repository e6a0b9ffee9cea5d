"""``mwm-sim``: run, compare, sweep and optimise working cycles offline.

    mwm-sim list
    mwm-sim run [SCENARIO] [--drive-mode normal|optimal] [--params FILE ...] [--param KEY=V]
                [--set NAME=V] [--out DIR] [--json] [--no-plots]
    mwm-sim compare [SCENARIO ...] [--params FILE ...] [--json] [--out DIR]
    mwm-sim sweep SCENARIO ... --param KEY=START:STOP:COUNT|V1,V2 [...] [--drive-mode M]
                [--cluster ADDRESS] [--workers N] [--out DIR] [--json]
    mwm-sim optimize SCENARIO [--param KEY=LO:HI ...] [--max-time S] [--budget N]
                [--cluster ADDRESS] [--workers N] [--seed N] [--out DIR] [--json]

SCENARIO is a shipped scenario's name (``mwm-sim list``), a glob over those names
(``mode_a_*``) or a path to a YAML file. ``run`` without one runs ``mode_b``. Exit codes: 0 ok,
1 a run did not complete (engine stall, time limit), 2 bad usage or an invalid file.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mwm_common.cli import ArgumentParser, output_problem, require_parquet, run_tool
from mwm_common.errors import UserError

from .metrics import json_safe
from .scenario import Scenario, ScenarioError, load_scenario, parse_set, shipped_names

DEFAULT_SCENARIO = "mode_b"


def _expand(names: Sequence[str]) -> list[str]:
    out: list[str] = []
    known = shipped_names()
    for n in names:
        if any(ch in n for ch in "*?[") and not Path(n).exists():
            hits = fnmatch.filter(known, n)
            if not hits:
                raise FileNotFoundError(f"no shipped scenario matches '{n}' ({', '.join(known)})")
            out.extend(hits)
        else:
            out.append(n)
    return out


def _load(names: Sequence[str], sets: Sequence[str] = ()) -> list[Scenario]:
    overrides = parse_set(sets) if sets else None
    return [load_scenario(n, overrides) for n in _expand(names)]


def _config(args: argparse.Namespace) -> Any:
    from .runner import MachineConfig

    cfg = MachineConfig(tuple(str(p) for p in (args.params or ())))
    values: dict[str, float] = {}
    for item in getattr(args, "param_values", None) or ():
        key, sep, val = item.partition("=")
        if not sep:
            raise ValueError(f"--param needs KEY=VALUE, got {item!r}")
        try:
            values[key.strip()] = float(val)
        except ValueError:
            raise ValueError(f"--param {key}: not a number: {val!r}") from None
    cfg = cfg.with_overrides(values) if values else cfg
    cfg.plant_params()  # fail early on bad files / keys
    cfg.controller_params()
    return cfg


class _Progress:
    """Progress of a long run on stderr: a rewritten line on a terminal, else every 60 s."""

    def __init__(self, label: str, quiet: bool = False) -> None:
        self.label = label
        self.tty = sys.stderr.isatty()
        self.quiet = quiet
        self.shown = False

    def __call__(self, t: float, limit: float) -> None:
        if self.quiet:
            return
        if self.tty:
            sys.stderr.write(f"\r{self.label}: t = {t:6.0f} s (limit {limit:.0f} s)")
            sys.stderr.flush()
            self.shown = True
        elif int(t) % 60 == 0:
            print(f"{self.label}: t = {t:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2, default=_json_default) + "\n", encoding="utf-8")


def _json_default(o: Any) -> Any:
    if isinstance(o, float) and not math.isfinite(o):
        return None
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# ---------------------------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------------------------


def cmd_list(args: argparse.Namespace) -> int:
    rows = []
    for name in shipped_names():
        try:
            sc = load_scenario(name)
            ref = f"Table {sc.thesis.table}" if sc.thesis else ""
            rows.append((name, sc.title, ref))
        except ScenarioError as exc:
            rows.append((name, f"INVALID: {exc}", ""))
    if args.json:
        print(json.dumps([{"name": n, "title": t, "thesis": r} for n, t, r in rows]))
    else:
        for n, t, r in rows:
            print(f"{n:<16} {t}" + (f"  [{r}]" if r else ""))
    return 0


def run_one(
    scenario: Scenario,
    mode: str | None,
    cfg: Any,
    out_dir: Path | None,
    plots: bool = True,
    quiet: bool = False,
    parquet: bool = False,
) -> Any:
    """Run, write the time series (CSV, also parquet if asked), summary and plots; returns the
    RunResult."""
    from .runner import run_scenario

    label = f"{scenario.name} ({mode or scenario.drive_mode})"
    prog = _Progress(label, quiet)
    try:
        res = run_scenario(scenario, mode, cfg, progress=prog)
    finally:
        prog.close()
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        df = res.frame()
        df.to_csv(out_dir / "timeseries.csv", index=False, float_format="%.9g")
        files = ["timeseries.csv", "summary.json"]
        if parquet:  # checked before the run: pyarrow is installed
            df.to_parquet(out_dir / "timeseries.parquet", index=False)
            files.append("timeseries.parquet")
        if plots:
            from .plots import plot_run, run_title

            title = run_title(scenario.title or scenario.name, res.drive_mode)
            sub = f"offline run (mwm-sim run) of the scenario {scenario.name}"
            for p in plot_run(res.columns, title, out_dir / "plots", sub, res.scenario):
                files.append(str(p.relative_to(out_dir)))
        res.summary["files"] = files
        res.summary["out_dir"] = str(out_dir)
        _write_json(out_dir / "summary.json", json_safe(res.summary))
    return res


def cmd_run(args: argparse.Namespace) -> int:
    from .metrics import format_summary

    if args.parquet:
        require_parquet("--parquet")
    (scenario,) = _load([args.scenario], args.set or ())
    cfg = _config(args)
    mode = args.drive_mode or scenario.drive_mode
    out = Path(args.out) if args.out else Path("out") / f"{scenario.name}-{mode}"
    res = run_one(
        scenario,
        mode,
        cfg,
        out,
        plots=not args.no_plots,
        quiet=args.quiet,
        parquet=args.parquet,
    )
    if args.json:
        print(json.dumps(json_safe(res.summary)))
    else:
        print(format_summary(res.summary))
        print(f"  wrote {out}/ ({', '.join(res.summary.get('files', []))})")
    return 0 if res.completed else 1


def _fmt(x: Any, spec: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _pair(ours: str, thesis: str, width: int, thesis_w: int = 7) -> str:
    """'ours | thesis' in ``width`` characters, the bars of a column one above the other."""
    return f"{ours:>{width - 3 - thesis_w}} | {thesis:<{thesis_w}}"


def compare_table(results: Sequence[dict[str, Any]]) -> str:
    """Tables 6.1 / 6.2 layout: per table, the normal block, the optimal block, the relative
    block; ours beside the thesis' numbers. Scenarios without thesis numbers come last."""
    from .thesis import TABLE_6_1_TITLE, TABLE_6_2_TITLE, relative

    groups: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        groups.setdefault(r.get("table") or "", []).append(r)
    titles = {
        "6.1": TABLE_6_1_TITLE,
        "6.2": TABLE_6_2_TITLE,
        "": "Other scenarios (no thesis numbers)",
    }
    first_col = {
        "6.1": "Demanded CE speed [1/min]",
        "6.2": "Loading resistance, load",
        "": "Scenario",
    }
    lines: list[str] = []
    for table in sorted(groups, key=lambda t: (t == "", t)):
        rows = groups[table]
        w = max(len(first_col[table]), *(len(r["label"]) for r in rows)) + 2
        lines += ["", titles[table], "  (ours | thesis)" if table else ""]
        for mode in ("normal", "optimal"):
            lines.append(f"{mode.upper()} DRIVE MODE")
            lines.append(
                f"{first_col[table]:<{w}}{'Fuel consumption [l]':>26}{'Range time [s]':>24}"
            )
            for r in rows:
                m = r[mode]
                th = r.get(f"thesis_{mode}") or {}
                fuel = _pair(_fmt(m["fuel_l"], ".4f"), _fmt(th.get("fuel_l"), ".4f"), 26)
                tim = _pair(_fmt(m["cycle_time_s"], ".1f"), _fmt(th.get("time_s"), ".1f"), 24)
                flag = "" if m["completed"] else f"   ({m['status']})"
                lines.append(f"{r['label']:<{w}}{fuel:>26}{tim:>24}{flag}")
        lines.append("OPTIMAL vs NORMAL DRIVE MODE")
        lines.append(f"{first_col[table]:<{w}}{'Fuel consumption [%]':>26}{'Range time [%]':>24}")
        for r in rows:
            n, o = r["normal"], r["optimal"]
            fo = relative(o["fuel_l"], n["fuel_l"])
            to = relative(o["cycle_time_s"], n["cycle_time_s"])
            tn, tt = r.get("thesis_normal"), r.get("thesis_optimal")
            ft = relative(tt["fuel_l"], tn["fuel_l"]) if tn and tt else None
            ttt = relative(tt["time_s"], tn["time_s"]) if tn and tt else None
            fuel = _pair(_fmt(fo, "+.1f"), _fmt(ft, "+.1f"), 26)
            tim = _pair(_fmt(to, "+.1f"), _fmt(ttt, "+.1f"), 24)
            lines.append(f"{r['label']:<{w}}{fuel:>26}{tim:>24}")
    return "\n".join(line.rstrip() for line in lines).lstrip("\n")


def compare_results(
    scenarios: Sequence[Scenario],
    cfg: Any,
    workers: int | None = None,
    cluster: str | None = None,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Both modes of every scenario (in parallel); one dict per scenario. ``progress(done,
    total)`` is called as each run ends."""
    from .plots import thesis_entry
    from .study import Job, executor, run_jobs

    rcfg = cfg.resolved()
    jobs = [Job(sc, mode, rcfg) for sc in scenarios for mode in ("normal", "optimal")]
    with executor(cluster, workers) as ex:
        rows = run_jobs(ex, jobs, progress)
    return [thesis_entry(sc, rows[2 * i], rows[2 * i + 1]) for i, sc in enumerate(scenarios)]


def cmd_compare(args: argparse.Namespace) -> int:
    names = args.scenarios or [n for n in shipped_names() if load_scenario(n).thesis]
    scenarios = _load(names, args.set or ())
    cfg = _config(args)
    quiet = args.quiet or args.json
    if not quiet:
        n = len(scenarios)
        sys.stderr.write(f"  {2 * n} runs ({n} scenario{'s' if n != 1 else ''} x 2 drive modes)\n")
    results = compare_results(
        scenarios,
        cfg,
        workers=args.workers,
        cluster=args.cluster,
        progress=_study_progress(quiet, timed=True),
    )
    out = Path(args.out) if args.out else Path("out") / "compare"
    _write_json(out / "compare.json", json_safe(results))
    table = compare_table(results)
    (out / "compare.txt").write_text(table + "\n", encoding="utf-8")
    from .plots import plot_thesis  # the chart of the same numbers: compare.png/.pdf

    charts = [
        p.name for p in plot_thesis(results, out / "compare", subtitle="ours: mwm-sim compare")
    ]
    if args.json:
        print(json.dumps(json_safe(results)))
    else:
        print(table)
        print(f"\nwrote {out}/compare.txt, compare.json" + "".join(", " + c for c in charts))
    ok = all(r[m]["completed"] for r in results for m in ("normal", "optimal"))
    return 0 if ok else 1


def _study_progress(quiet: bool, timed: bool = False) -> Any:
    t0 = time.monotonic()

    def show(done: int, total: int) -> None:
        if quiet:
            return
        tail = f"/{total}" if total else ""
        if timed:
            tail += f" ({time.monotonic() - t0:.0f} s)"
        end = "\r" if sys.stderr.isatty() and done != total else "\n"
        sys.stderr.write(f"  runs done: {done}{tail}{end}")
        sys.stderr.flush()

    return show


def cmd_sweep(args: argparse.Namespace) -> int:
    from .plots import plot_sweep
    from .study import parse_grid, sweep

    scenarios = _load(args.scenarios, args.set or ())
    grid = dict(parse_grid(s) for s in args.param_values)
    args.param_values = []
    cfg = _config(args)
    res = sweep(
        scenarios,
        grid,
        args.drive_mode,
        cfg,
        cluster=args.cluster,
        workers=args.workers,
        progress=_study_progress(args.quiet or args.json),
    )
    if sys.stderr.isatty() and not (args.quiet or args.json):
        sys.stderr.write("\n")
    name = "-".join(s.name for s in scenarios)[:60]
    out = Path(args.out) if args.out else Path("out") / f"sweep-{name}"
    out.mkdir(parents=True, exist_ok=True)
    df = res.frame()
    df.to_csv(out / "sweep.csv", index=False)
    done = df[df["completed"]]
    best = done.loc[done["fuel_l"].idxmin()].to_dict() if len(done) else None
    summary = {
        "parameters": res.keys,
        "points": len(df),
        "completed": int(df["completed"].sum()),
        "wall_time_s": res.wall_s,
        "workers": res.workers,
        "best_fuel": best,
    }
    _write_json(out / "sweep.json", json_safe(summary))
    if len(res.keys) == 1 and len(scenarios) == 1:
        key = res.keys[0]
        plot_sweep(
            list(df[key]),
            {"fuel [l]": list(df["fuel_l"]), "cycle time [s]": list(df["cycle_time_s"])},
            key,
            f"sweep of {key}: {scenarios[0].name} ({args.drive_mode or scenarios[0].drive_mode})",
            out / "sweep.png",
        )
    if args.json:
        print(json.dumps(json_safe({**summary, "rows": df.to_dict(orient="records")})))
    else:
        cols = [*res.keys, "scenario", "drive_mode", "fuel_l", "cycle_time_s", "status"]
        print(df[cols].to_string(index=False))
        print(
            f"\n{len(df)} runs in {res.wall_s:.1f} s on {res.workers}; "
            f"wrote {out}/sweep.csv, sweep.json"
        )
        if best:
            point = ", ".join(f"{k} = {best[k]:g}" for k in res.keys)
            print(
                f"least fuel: {point} ({best['scenario']}): {best['fuel_l']:.4f} l, "
                f"{best['cycle_time_s']:.1f} s"
            )
    return 0 if summary["completed"] == len(df) else 1


def cmd_optimize(args: argparse.Namespace) -> int:
    from .study import DEFAULT_OPTIMIZE_BOUNDS, optimize, parse_bounds

    if args.budget < 5:
        raise UserError(f"--budget {args.budget}: at least 5 (scipy's smallest population)")
    (scenario,) = _load([args.scenario], args.set or ())
    bounds = dict(parse_bounds(s) for s in args.param_values) or dict(DEFAULT_OPTIMIZE_BOUNDS)
    args.param_values = []
    cfg = _config(args)
    res = optimize(
        scenario,
        bounds,
        drive_mode=args.drive_mode or "optimal",
        time_limit_s=args.max_time,
        budget=args.budget,
        seed=args.seed,
        config=cfg,
        cluster=args.cluster,
        workers=args.workers,
        progress=_study_progress(args.quiet or args.json),
    )
    if sys.stderr.isatty() and not (args.quiet or args.json):
        sys.stderr.write("\n")
    out = Path(args.out) if args.out else Path("out") / f"optimize-{scenario.name}"
    out.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    pd.DataFrame(res.evaluations).to_csv(out / "evaluations.csv", index=False)
    d = json_safe(res.as_dict())
    _write_json(out / "optimize.json", d)
    if args.json:
        print(json.dumps(d))
    else:
        b, base = res.best_row, res.baseline
        print(
            f"{scenario.name} ({args.drive_mode or 'optimal'} mode), cycle time limit "
            f"{res.time_limit_s:.1f} s, {len(res.evaluations)} runs in {res.wall_s:.1f} s"
        )
        for k in res.keys:
            print(f"  {k} = {res.best[k]:.1f}   (bounds {bounds[k][0]:g} .. {bounds[k][1]:g})")
        print(
            f"  best:     fuel {b['fuel_l']:.4f} l, time {b['cycle_time_s']:.1f} s ({b['status']})"
        )
        print(
            f"  defaults: fuel {base['fuel_l']:.4f} l, time {base['cycle_time_s']:.1f} s "
            f"({base['status']})"
        )
        print(f"  fuel {d['fuel_saving_pct']:+.1f} % against the defaults; wrote {out}/")
        print(optimizer_status(res))
    return 0 if res.best_row.get("completed") else 1


def optimizer_status(res: Any) -> str:
    """How the optimizer ended, in its own words: converged, or stopped by the budget (then the
    best point is the best found so far, not an optimum)."""
    gens = f"{res.generations} generation{'' if res.generations == 1 else 's'}"
    head = f"  optimizer: differential evolution, {gens}: "
    message = " ".join(str(res.message).split())
    if res.converged:
        return head + f"converged ({message})"
    return head + f"NOT converged ({message}): the best found, not an optimum; raise --budget"


# ---------------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------------


def _workers(text: str) -> int:
    """--workers N: a count of processes >= 0 (0, as not given: the CPU count)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0 (0: the CPU count), got {n}")
    return n


def build_parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(
        prog="mwm-sim",
        description="Working cycles of the mwm-hil telehandler emulator, offline.",
    )
    sub = ap.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser, *, mode: bool = True) -> None:
        p.add_argument(
            "--params",
            nargs="+",
            action="extend",
            metavar="FILE",
            help="plant and/or controller parameter files (ROS 2 parameter layout: "
            "plant_node: / controller_node:), applied in order",
        )
        p.add_argument(
            "--set",
            action="append",
            metavar="NAME=VALUE",
            help="scenario parameter (e.g. --set rpm=1700 for mode_a)",
        )
        if mode:
            p.add_argument(
                "--drive-mode",
                choices=("normal", "optimal"),
                help="drive mode (default: the scenario's)",
            )
        p.add_argument("--out", metavar="DIR", help="output folder (default: out/...)")
        p.add_argument("--json", action="store_true", help="print the result as one JSON object")
        p.add_argument("--quiet", action="store_true", help="no progress on stderr")

    p = sub.add_parser("list", help="the shipped scenarios")
    p.add_argument("--json", action="store_true", help="print the list as one JSON array")
    p.set_defaults(fn=cmd_list)

    p = sub.add_parser("run", help="run one scenario offline: time series, plots, summary")
    p.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help=f"name or path (default {DEFAULT_SCENARIO})",
    )
    common(p)
    p.add_argument(
        "--param",
        dest="param_values",
        action="append",
        metavar="KEY=VALUE",
        help="a plant or controller parameter, e.g. optimal.n_ps_rpm=1200",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument(
        "--parquet",
        action="store_true",
        help="the time series also as timeseries.parquet (needs pyarrow; CSV always)",
    )
    p.set_defaults(fn=cmd_run)

    p = sub.add_parser("compare", help="normal vs optimal, laid out like Tables 6.1/6.2")
    p.add_argument(
        "scenarios", nargs="*", help="names, globs or paths (default: those with thesis numbers)"
    )
    common(p, mode=False)
    p.add_argument(
        "--param",
        dest="param_values",
        action="append",
        metavar="KEY=VALUE",
        help="a plant or controller parameter for every run, e.g. optimal.n_ps_rpm=1200",
    )
    p.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="local processes (default and 0: the CPU count)",
    )
    p.add_argument("--cluster", metavar="ADDRESS", help="Dask scheduler address")
    p.set_defaults(fn=cmd_compare)

    p = sub.add_parser("sweep", help="grid sweep of plant/controller parameters")
    p.add_argument("scenarios", nargs="+", help="names, globs or paths of the scenarios")
    common(p)
    p.add_argument(
        "--param",
        dest="param_values",
        action="append",
        required=True,
        metavar="KEY=SPEC",
        help="KEY=START:STOP:COUNT or KEY=V1,V2,... (repeat for a multi-dimensional grid)",
    )
    p.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="local processes (default and 0: the CPU count)",
    )
    p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (runs the sweep there)",
    )
    p.set_defaults(fn=cmd_sweep)

    p = sub.add_parser("optimize", help="tune parameters for least fuel under a time limit")
    p.add_argument("scenario", help="name or path of the scenario")
    common(p)
    p.add_argument(
        "--param",
        dest="param_values",
        action="append",
        default=[],
        metavar="KEY=LO:HI",
        help="a parameter and its bounds (default: "
        "optimal.n_ps_rpm=900:2000, optimal.n_motor_end_rpm=2100:2400)",
    )
    p.add_argument(
        "--max-time",
        type=float,
        metavar="S",
        help="cycle time limit [s] (default: the normal mode's time)",
    )
    p.add_argument(
        "--budget",
        type=int,
        default=60,
        help="at most this many runs besides the baselines, at least 5 (default 60)",
    )
    p.add_argument(
        "--seed", type=int, default=1, help="seed of the optimizer's random numbers (default 1)"
    )
    p.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="local processes (default and 0: the CPU count)",
    )
    p.add_argument("--cluster", metavar="ADDRESS", help="Dask scheduler address")
    p.set_defaults(fn=cmd_optimize)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    problem = output_problem(args.out, "--out", folder=True) if getattr(args, "out", "") else ""
    if problem:
        print(f"mwm-sim: {problem}", file=sys.stderr)
        return 2
    try:
        return int(args.fn(args))
    except (ScenarioError, FileNotFoundError, ValueError, UserError) as exc:
        print(f"mwm-sim: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_tool("mwm-sim", main))
