"""mwm-plot: figures of finished runs, from their result folders.

    mwm-plot overlay RUN RUN [...] [--out DIR]   # normal against optimal, one scenario
    mwm-plot thesis [COMPARE_JSON] [--out DIR]    # ours against the thesis' Tables 6.1/6.2

RUN is a result folder with ``timeseries.csv`` and ``summary.json``: ``mwm-sim run``'s
(``out/mode_b-normal``), ``mwm-analyze``'s (``BAG/analysis``) or a live run of
``ros2_ws/run_cycle.sh`` (``out/live/mode_b-normal``: its ``bag/analysis`` and
``driver_summary.json``). ``overlay`` writes ``DIR/<scenario>-overlay-time.png/.pdf`` and
``-overlay-path.png/.pdf``, and when the scenario has thesis numbers and both drive modes ran,
``DIR/<scenario>-thesis.png/.pdf`` (default DIR: the first RUN's parent folder). ``thesis``
draws ``mwm-sim compare``'s ``compare.json`` (default ``out/compare/compare.json``) as
``compare.png/.pdf`` beside it. Exit codes: 0 ok, 2 bad usage (one line naming the folder or
file and what it lacks).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

from mwm_common.cli import ArgumentParser
from mwm_common.errors import EXIT_USER_ERROR, UserError

from .plots import Run, plot_overlay, plot_thesis, thesis_entry
from .scenario import Scenario, ScenarioError, load_scenario


def find_run(folder: Path) -> tuple[Path, Path]:
    """(timeseries.csv, summary.json) of a result folder; UserError naming what is missing."""
    if folder.is_file():
        try:
            find_run(folder.parent)
            hint = f"; did you mean its folder {folder.parent}?"
        except UserError:
            hint = ""
        raise UserError(
            f"{folder}: is a file; RUN is a result folder (with timeseries.csv and summary.json) "
            f"of mwm-sim run, mwm-analyze or run_cycle.sh{hint}"
        )
    if not folder.is_dir():
        raise UserError(f"{folder}: no such folder (a result folder of mwm-sim run, "
                        "mwm-analyze or run_cycle.sh)")  # fmt: skip
    for sub in (folder, folder / "bag" / "analysis", folder / "analysis"):
        csv = sub / "timeseries.csv"
        if csv.is_file():
            summary = folder / "driver_summary.json"
            if not summary.is_file():
                summary = sub / "summary.json"
            if not summary.is_file():
                raise UserError(f"{folder}: has {csv.name} but no summary.json")
            return csv, summary
    raise UserError(
        f"{folder}: no timeseries.csv in it, in bag/analysis/ or analysis/ "
        "(run mwm-sim run or mwm-analyze first)"
    )


def load_run(folder: Path) -> Run:
    import pandas as pd

    csv, summary_path = find_run(folder)
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{summary_path}: not a summary JSON ({exc})") from None
    for key in ("scenario", "drive_mode"):
        if not summary.get(key):
            raise UserError(f"{summary_path}: no '{key}' in it (a summary of a scenario run)")
    frame = pd.read_csv(csv, low_memory=False)
    columns = {str(k): frame[k].tolist() for k in frame.columns}
    if "t" not in columns:
        raise UserError(f"{csv}: no column 't' (a time series of mwm-sim or mwm-analyze)")
    return Run(columns, summary, datetime.fromtimestamp(csv.stat().st_mtime, UTC))


def _scenario(name: str, mode: str) -> Scenario | None:
    try:
        return load_scenario(name).with_drive_mode(mode)
    except (ScenarioError, FileNotFoundError, ValueError):
        return None


def cmd_overlay(args: argparse.Namespace) -> int:
    folders = [Path(f) for f in args.runs]
    if len(folders) < 2:
        raise UserError(f"overlay: needs two runs or more (one per drive mode), got {len(folders)}")
    runs = [load_run(f) for f in folders]
    names = {str(r.summary["scenario"]) for r in runs}
    if len(names) != 1:
        raise UserError(
            f"overlay: the runs are of different scenarios ({', '.join(sorted(names))})"
        )
    name = names.pop()
    scenario = _scenario(name, runs[0].drive_mode)
    title_text = scenario.title if scenario and scenario.title else name
    when = max(r.when or datetime.now(UTC) for r in runs).strftime("%Y-%m-%d %H:%M UTC")
    modes = " against ".join(r.drive_mode for r in runs)
    title = f"{title_text}: {modes} drive mode, {when}"
    subtitle = "runs: " + ", ".join(str(f) for f in folders)
    out = Path(args.out) if args.out else folders[0].resolve().parent
    files = plot_overlay(runs, title, out / f"{name}-overlay", subtitle)
    by_mode = {r.drive_mode: r.summary for r in runs}
    if scenario is not None and scenario.thesis and {"normal", "optimal"} <= set(by_mode):
        entry = thesis_entry(scenario, by_mode["normal"], by_mode["optimal"])
        files += plot_thesis(
            [entry],
            out / f"{name}-thesis",
            f"{title_text}: our figures against the thesis', {when}",
            subtitle,
        )
    for f in files:
        print(f"figure: {f}")
    return 0


def cmd_thesis(args: argparse.Namespace) -> int:
    path = Path(args.compare)
    try:
        entries = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: no such file (mwm-sim compare writes it)") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a compare.json of mwm-sim compare ({exc})") from None
    if not isinstance(entries, list):
        raise UserError(f"{path}: not a compare.json of mwm-sim compare (a list of rows)")
    out = Path(args.out) if args.out else path.parent
    files = plot_thesis(entries, out / "compare", subtitle=f"ours: {path}")
    if not files:
        raise UserError(f"{path}: no row with thesis numbers (Tables 6.1/6.2)")
    for f in files:
        print(f"figure: {f}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(
        prog="mwm-plot",
        description=(__doc__ or "").split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("overlay", help="runs of one scenario in the same panels")
    p.add_argument("runs", nargs="+", metavar="RUN", help="result folders (two or more)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the first RUN's parent)")
    p.set_defaults(fn=cmd_overlay)
    p = sub.add_parser("thesis", help="ours against the thesis' Tables 6.1/6.2 (compare.json)")
    p.add_argument(
        "compare",
        nargs="?",
        default="out/compare/compare.json",
        metavar="COMPARE_JSON",
        help="mwm-sim compare's compare.json (default out/compare/compare.json)",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default: the file's folder)")
    p.set_defaults(fn=cmd_thesis)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.fn(args))
    except UserError as exc:
        print(f"mwm-plot: {exc}", file=sys.stderr)
        return EXIT_USER_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
