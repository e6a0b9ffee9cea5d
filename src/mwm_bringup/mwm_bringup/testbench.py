"""`mwm-test`: run scenarios with expectations as tests: one line each, JUnit XML, a report.

    mwm-test [SUITE_OR_SCENARIO ...] [--controller node|loop|can] [--offline]
             [--junit FILE] [--report DIR] [--out DIR]
             [--can-interface I --can-channel C --can-bitrate B | --can-hub | --can-params F]
             [--ecu CMD] [--graph-arg ARG]

With no argument it runs the shipped fault suite (``mwm_cycles/scenarios/faults/suite.yaml``).
A SUITE is a YAML file ``{name, description, tests: [scenario files, relative to the suite]}``;
a scenario is a file or a shipped scenario's name. Each scenario's ``expect:`` list is its
verdict (``mwm_cycles.cycles.expect``); without a ``status`` expectation the run must complete.

Backends: ``--offline`` runs the built-in controller in-process (the runner of ``mwm-sim``: the
same physics, controller and fault code as the graph, no ROS, deterministic; what CI runs);
without it each scenario runs through ``mwm-graph`` and is judged on its recording:
``--controller node`` (default: the built-in controller node, lockstep), ``loop`` (the built-in
controller as an ECU on the bus through the CAN bridge, real time) or ``can`` (your ECU on the
bus, real time; ``--can-interface/--can-channel/--can-bitrate``, ``--can-hub``,
``--can-params``, ``--ecu`` go to mwm-graph as they are). Tests that
need the bus (``can.*`` faults, ``dtc`` expectations) are skipped offline and with ``node``.

Exit codes: 0 every test passed and the runs' health is ok; 1 a test failed or could not be
judged; 3 every test passed but a run's health verdict was degraded (it is named); 2 a user
error (a bad suite or scenario file, a bad option).
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mwm_common.cli import doc_line, output_problem

from .junit import ERROR, FAIL, PASS, SKIP, CaseResult, write_junit

if TYPE_CHECKING:
    from mwm_cycles.cycles.scenario import Scenario

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_DEGRADED = 0, 1, 2, 3
BACKENDS = ("node", "loop", "can")
DEFAULT_SUITE = "faults/suite.yaml"  # below the shipped scenarios folder


class UsageError(Exception):
    """A bad suite, scenario or option: one line, exit code 2."""


# ---------------------------------------------------------------------------------------------
# suites
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    tests: tuple[Path, ...]
    source: str


def _shipped_dir() -> Path:
    from mwm_cycles.cycles.scenario import shipped_dir

    return shipped_dir()


def load_suite(arg: str) -> Suite:
    """A suite file, or a scenario (a suite of one)."""
    from mwm_cycles.cycles.scenario import LDict, LList, ScenarioError, load_yaml, resolve

    p = Path(arg)
    if not p.exists():
        cand = _shipped_dir() / arg
        if cand.is_file():
            p = cand
    if p.is_file() and p.suffix in (".yaml", ".yml"):
        try:
            doc = load_yaml(p.read_text(encoding="utf-8"), str(p))
        except ScenarioError as exc:
            raise UsageError(str(exc)) from None
        except UnicodeDecodeError:
            raise UsageError(f"{p}: not a suite or scenario (a YAML text file): binary") from None
        if isinstance(doc, LDict) and "tests" in doc:
            for k in doc:
                if k not in ("name", "description", "tests"):
                    raise UsageError(
                        f"{p}:{doc.line_of(k)}: unknown key '{k}' in the suite "
                        "(known: name, description, tests)"
                    )
            items = doc["tests"]
            if not isinstance(items, LList) or not items:
                raise UsageError(f"{p}:{doc.line_of('tests')}: 'tests' must be a non-empty list")
            tests = []
            for i, t in enumerate(items):
                tp = (p.parent / str(t)) if not Path(str(t)).is_absolute() else Path(str(t))
                if not tp.is_file():
                    raise UsageError(f"{p}:{items.lines[i]}: no scenario file {t}")
                tests.append(tp)
            return Suite(
                str(doc.get("name", p.stem)), str(doc.get("description", "")), tuple(tests), str(p)
            )
    try:
        sp = resolve(arg)
    except FileNotFoundError as exc:
        raise UsageError(str(exc)) from None
    return Suite(sp.stem, "", (sp,), str(sp))


def _load_scenarios(suites: Sequence[Suite]) -> dict[Path, Scenario]:
    """Every test's scenario, loaded before the first test runs (UsageError naming the first
    that does not load): a bad file in a suite stops the run at once, not after the others."""
    from mwm_cycles.cycles.scenario import ScenarioError, load_scenario

    loaded: dict[Path, Scenario] = {}
    for s in suites:
        for path in s.tests:
            try:
                loaded[path] = load_scenario(path)
            except (ScenarioError, FileNotFoundError) as exc:
                raise UsageError(str(exc)) from None
    return loaded


# ---------------------------------------------------------------------------------------------
# one test
# ---------------------------------------------------------------------------------------------


@dataclass
class Run:
    """What a backend gives for one scenario."""

    columns: dict[str, list[Any]]
    status: str
    health: str = "ok"  # ok | degraded
    health_reasons: list[str] = field(default_factory=list)
    error: str = ""  # the run could not be judged


def _offline_dtcs() -> Any:
    """The CAN bridge's DTC monitor run on a time series (None when it is not installed)."""
    try:
        from mwm_can_bridge.j1939.dtc import dtc_series
    except ImportError:
        return None
    return dtc_series


def needs_bus(scenario: Any) -> str:
    """Why a scenario needs the bus ('' when it does not): a can.* fault."""
    for sf in getattr(scenario, "faults", ()) or ():
        f = getattr(sf, "fault", None)
        if f is not None and f.group == "can":
            return f"its fault {f.key} acts on the bus"
    return ""


def dtc_source(backend: str, offline: bool) -> str:
    """Where the run's DTCs come from ('' none: its dtc expectations are skipped): the CAN
    bridge's DTC monitor, on the bus (loop, can) or offline on the states."""
    if offline:
        return "the bridge's DTC monitor on the states" if _offline_dtcs() is not None else ""
    return "" if backend == "node" else "the recorded dtc topic"


def dtc_codes(text: str) -> str:
    """``engine:190.0;transmission:520192.5`` (the monitor's text) -> ``190:0;520192:5``."""
    codes = []
    for part in text.split(";"):
        _ca, _, code = part.rpartition(":")
        spn, _, fmi = code.partition(".")
        if spn.isdigit() and fmi.isdigit():
            codes.append(f"{int(spn)}:{int(fmi)}")
    return ";".join(dict.fromkeys(codes))


def run_offline(scenario: Any) -> Run:
    from mwm_common.messages import MachineState
    from mwm_cycles.cycles.expect import DTC_COLUMN
    from mwm_cycles.cycles.runner import run_scenario

    res = run_scenario(scenario)
    cols = res.columns
    series = _offline_dtcs()
    if series is not None and cols and any(e.kind == "dtc" for e in scenario.expect):
        keys = [k for k in MachineState.keys() if k in cols]
        states = (
            MachineState.from_dict({k: cols[k][i] for k in keys}) for i in range(len(cols["t"]))
        )
        cols[DTC_COLUMN] = [dtc_codes(x) for x in series(states)]
    return Run(cols, res.status)


def dtc_column(rec: Any, stamps: Sequence[int]) -> list[str]:
    """'SPN:FMI;...' of the active DTCs at each state stamp, from the recorded ``dtc`` topic
    (diagnostic_msgs/DiagnosticArray stamped with the state's machine time, one status per
    controller application, one KeyValue ``SPN n FMI m`` per DTC, its value ``OC k active`` or
    ``... previously active``); '' where none was active or no dtc message came yet."""
    from .bagio import typestore

    ts = typestore()
    events: list[tuple[int, str]] = []
    for topic, _t, raw in rec.messages:
        if topic.rsplit("/", 1)[-1] != "dtc":
            continue
        try:
            msg = ts.deserialize_cdr(raw, rec.types[topic])
        except Exception:  # noqa: BLE001 - counted by load_columns' own pass
            continue
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        codes: list[str] = []
        for st in msg.status:  # one per CA; a KeyValue per DTC: 'SPN 520192 FMI 5': 'OC 1 active'
            for v in st.values:
                m = re.fullmatch(r"\s*SPN\s+(\d+)\s+FMI\s+(\d+)\s*", str(v.key))
                if m and "previously" not in str(v.value):
                    codes.append(f"{int(m.group(1))}:{int(m.group(2))}")
        events.append((stamp, ";".join(dict.fromkeys(codes))))
    events.sort()
    out, j, cur = [], 0, ""
    for s in stamps:
        while j < len(events) and events[j][0] <= s:
            cur = events[j][1]
            j += 1
        out.append(cur)
    return out


def health_of(summary: Mapping[str, Any]) -> tuple[str, list[str]]:
    """('ok'|'degraded', reasons) from an analysis summary's ``health`` entry (ok if none)."""
    h = summary.get("health")
    if isinstance(h, str):
        return ("degraded" if h == "degraded" else "ok"), []
    if isinstance(h, Mapping):
        verdict = str(h.get("verdict", h.get("status", "ok")))
        reasons = [str(r) for r in h.get("reasons", ())]
        return ("degraded" if verdict == "degraded" else "ok"), reasons
    return "ok", []


def run_live(
    scenario_path: Path,
    backend: str,
    workdir: Path,
    graph_args: Sequence[str],
    timeout_s: float,
) -> Run:
    """One scenario through mwm-graph, judged on its recording."""
    from .analysis import load_columns, summarize
    from .bagcheck import RecordingError, open_recording

    bag = workdir / "recording"
    summary_file = workdir / "driver_summary.json"
    cmd = [
        _mwm_graph(),
        "--scenario",
        str(scenario_path),
        "--record",
        str(bag),
        "--summary-file",
        str(summary_file),
        "--controller",
        backend,
        "--log-dir",
        str(workdir / "logs"),
        "--timeout",
        f"{timeout_s:g}",
        *(["--real-time"] if backend != "node" else []),
        *graph_args,
    ]
    proc = subprocess.run(
        cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout_s + 60
    )
    (workdir / "mwm-graph.log").write_text(proc.stdout + proc.stderr)
    tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
    if not bag.exists():
        return Run({}, "", error=f"mwm-graph exited with {proc.returncode}, no recording: {tail}")
    try:
        rec = open_recording(bag)
        cols, counts = load_columns(rec, partial=True)
        summary = summarize(cols, counts, rec)
    except (RecordingError, ValueError, KeyError) as exc:
        return Run({}, "", error=f"recording {bag}: {exc}")
    cols[_dtc()] = dtc_column(rec, [int(s) for s in cols.get("stamp_ns", [])])
    status = ""
    driver: dict[str, Any] = {}
    if summary_file.is_file():
        try:
            driver = json.loads(summary_file.read_text())
            status = str(driver.get("status", ""))
        except (OSError, ValueError):
            status = ""
    if not status:
        status = f"failed: no driver summary (mwm-graph exit code {proc.returncode}: {tail})"
    # the run's health verdict: mwm-graph's (in the driver's summary), else the recording's
    health, reasons = health_of(driver if "health" in driver else summary)
    if proc.returncode == EXIT_DEGRADED and health == "ok":
        health, reasons = "degraded", [f"mwm-graph exited with 3 (degraded): {tail}"]
    return Run(cols, status, health, reasons)


def _dtc() -> str:
    from mwm_cycles.cycles.expect import DTC_COLUMN

    return DTC_COLUMN


def _mwm_graph() -> str:
    from .run import executable

    try:
        return executable("mwm_bringup", "mwm-graph")
    except (FileNotFoundError, Exception):  # noqa: BLE001 - ament index missing: PATH
        return "mwm-graph"


@dataclass
class TestOutcome:
    case: CaseResult
    outcomes: list[Any]
    run: Run | None
    scenario: Any


def run_test(
    path: Path,
    scenario: Scenario,
    *,
    backend: str,
    offline: bool,
    workdir: Path,
    graph_args: Sequence[str] = (),
    classname: str = "",
) -> TestOutcome:
    from mwm_cycles.cycles.expect import evaluate, fault_names_of

    t0 = time.perf_counter()
    name = scenario.name
    why = needs_bus(scenario)
    if why and (offline or backend == "node"):
        where = "offline" if offline else "with --controller node"
        case = CaseResult(
            name, SKIP, 0.0, [f"needs the bus ({why}): not run {where}"], classname=classname
        )
        return TestOutcome(case, [], None, scenario)
    try:
        if offline:
            run = run_offline(scenario)
        else:
            base, n = workdir, 1
            while workdir.exists():  # --out DIR used before: a folder of its own per run
                n += 1
                workdir = base.with_name(f"{base.name}-{n}")
            workdir.mkdir(parents=True)
            limit = scenario.time_limit_s * (1.0 if backend == "node" else 1.5) + 120.0
            run = run_live(path, backend, workdir, graph_args, limit)
    except subprocess.TimeoutExpired:
        run = Run({}, "", error="mwm-graph did not finish in time")
    except Exception as exc:  # noqa: BLE001 - the test is an ERROR, the others still run
        run = Run({}, "", error=f"{type(exc).__name__}: {exc}")
    dt = time.perf_counter() - t0
    if run.error:
        return TestOutcome(
            CaseResult(name, ERROR, dt, [run.error], classname=classname), [], run, scenario
        )
    source = dtc_source(backend, offline)
    judged = [e for e in scenario.expect if e.kind != "dtc" or source]
    unjudged = [e for e in scenario.expect if e not in judged]
    try:
        outcomes = evaluate(
            judged,
            run.columns,
            status=run.status,
            standstill=scenario.operator.standstill_speed_m_s,
            fault_names=fault_names_of(scenario),
        )
    except (ValueError, TypeError, KeyError) as exc:  # a column that is not what it should be
        msg = f"cannot judge the run: {type(exc).__name__}: {exc}"
        return TestOutcome(
            CaseResult(name, ERROR, dt, [msg], classname=classname), [], run, scenario
        )
    failed = [o for o in outcomes if not o.passed]
    lines = [
        f"{'PASS' if o.passed else 'FAIL'} {o.expectation.name}"
        + ("" if o.passed else f": {o.message}")
        for o in outcomes
    ]
    where = "offline" if offline else f"with --controller {backend}"
    lines += [f"SKIP {e.name}: no DTC source {where} (the bus backends have one)" for e in unjudged]
    if run.health != "ok":
        lines.append(f"health {run.health}: {'; '.join(run.health_reasons)}")
    case = CaseResult(
        name,
        FAIL if failed else PASS,
        dt,
        [f"{o.expectation.name}: {o.message}" for o in failed],
        lines,
        classname=classname,
        file=str(path),
    )
    return TestOutcome(case, outcomes, run, scenario)


# ---------------------------------------------------------------------------------------------
# the report: Markdown with the plots of the failed expectations
# ---------------------------------------------------------------------------------------------


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")[:60] or "x"


def signal_unit(signal: str) -> str:
    """The SI unit of a time-series column, from the message dataclasses ('' unknown)."""
    import dataclasses

    from mwm_common import messages as m

    for prefix, cls in (
        ("op_", m.OperatorInput),
        ("cmd_", m.ActuatorCommand),
        ("ctl_", m.ControllerStatus),
        ("env_", m.WorkEnvironment),
        ("energy_", m.EnergyBalance),
        ("", m.MachineState),
    ):
        if signal.startswith(prefix):
            name = signal[len(prefix) :]
            for f in dataclasses.fields(cls):
                if f.name == name:
                    return str(f.metadata.get("unit", ""))
    return ""


def plot_outcome(
    outcome: Any, columns: Mapping[str, Sequence[Any]], path: Path, title: str
) -> Path:
    """The expectation's signal over time, the fault windows shaded, the bound, the window."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mwm_cycles.cycles.expect import Timeline

    e = outcome.expectation
    t = [float(x) for x in columns.get("t", [])]
    fig, ax = plt.subplots(figsize=(8.0, 3.2))
    if e.kind == "dtc":
        code = f"{e.spn}:{e.fmi}"
        ys = [1.0 if code in str(x).split(";") else 0.0 for x in columns.get(e.signal, [])]
        ax.set_ylabel(f"DTC {code} active [-]")
    elif e.signal in columns:
        ys = [float(x) for x in columns[e.signal]]
        if e.use_abs or e.kind == "at_rest":
            ys = [abs(y) for y in ys]
        unit = signal_unit(e.signal)
        label = f"|{e.signal}|" if e.use_abs or e.kind == "at_rest" else e.signal
        ax.set_ylabel(f"{label} [{unit}]" if unit else label)
    else:
        ys = []
    if ys:
        ax.plot(t, ys, linewidth=1.0, label=e.signal or "signal")
    for i, (key, a, b) in enumerate(Timeline(columns).fault_windows()):
        ax.axvspan(a, b, color="tab:red", alpha=0.12, label="fault active" if i == 0 else None)
        ax.text(a, 1.0, f" {key}", transform=ax.get_xaxis_transform(), fontsize=7, va="top")
    if e.kind == "within":
        ax.axhspan(e.value - e.tol, e.value + e.tol, color="tab:green", alpha=0.15, label="bound")
    elif e.kind in ("below", "above", "never_above", "never_below", "equals"):
        ax.axhline(e.value, color="tab:green", linestyle="--", linewidth=1.0, label="bound")
    if outcome.t_start is not None:
        ax.axvline(outcome.t_start, color="k", linestyle=":", linewidth=0.8, label="window")
        if e.within_s is not None:
            ax.axvline(
                outcome.t_start + e.within_s,
                color="tab:orange",
                linestyle=":",
                linewidth=0.8,
                label="deadline",
            )
    if outcome.t_end is not None:
        ax.axvline(outcome.t_end, color="k", linestyle=":", linewidth=0.8)
    if outcome.t_fail is not None and ys and t:
        i = min(range(len(t)), key=lambda k: abs(t[k] - outcome.t_fail))
        ax.plot([t[i]], [ys[i]], "o", color="tab:red", label="failed here")
    ax.set_xlabel("time [s]")
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize=7, loc="best", frameon=False)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_report(
    folder: Path,
    suite: str,
    tests: Sequence[TestOutcome],
    header: Mapping[str, str],
) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    lines = [f"# mwm-test report: {suite}", ""]
    lines += [f"- {k}: {v}" for k, v in header.items()]
    lines += ["", "| test | result | time [s] | first failure |", "|---|---|---|---|"]
    for t in tests:
        c = t.case
        first = (c.messages[0] if c.messages else "").replace("|", "\\|")
        lines.append(f"| {c.name} | {c.result} | {c.duration_s:.2f} | {first} |")
    for t in tests:
        c = t.case
        if c.result not in (FAIL, ERROR):
            continue
        lines += ["", f"## {c.name}: {c.result}", ""]
        if t.scenario is not None and t.scenario.description:
            lines += [t.scenario.description, ""]
        lines += [f"- {m}" for m in c.messages]
        if t.run is not None and t.run.columns:
            for i, o in enumerate(x for x in t.outcomes if not x.passed):
                png = folder / f"{_slug(c.name)}_{i + 1}.png"
                try:
                    plot_outcome(o, t.run.columns, png, f"{c.name}: {o.expectation.name}")
                except Exception as exc:  # noqa: BLE001 - a plot must not lose the report
                    lines.append(f"- (plot failed: {exc})")
                    continue
                lines += ["", f"![{o.expectation.name}]({png.name})"]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# ---------------------------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------------------------


def _line(c: CaseResult) -> str:
    first = f"  {c.messages[0]}" if c.messages and c.result != PASS else ""
    return f"{c.result:5s} {c.name:40s} {c.duration_s:7.2f} s{first}"


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(argv)
    except UsageError as exc:
        print(f"mwm-test: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_USAGE


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # one line, exit 2
        raise UsageError(message)


def _main(argv: list[str] | None) -> int:
    ap = _Parser(prog="mwm-test", description=doc_line(__doc__))
    ap.add_argument("suites", nargs="*", help="suite files or scenarios (default: the fault suite)")
    ap.add_argument(
        "--controller",
        default="node",
        choices=BACKENDS,
        help="node: through the lockstep graph (default); loop: the built-in controller as an "
        "ECU on CAN; can: your ECU on the bus",
    )
    ap.add_argument("--offline", action="store_true", help="in-process, no ROS (node only)")
    ap.add_argument("--junit", default="", help="write JUnit XML to FILE")
    ap.add_argument("--report", default="", help="write report.md and plots to DIR")
    ap.add_argument("--out", default="", help="keep the live runs' recordings and logs in DIR")
    ap.add_argument("--can-params", default="", help="the CAN bridge's parameter file (loop/can)")
    for opt, what in (
        ("--can-interface", "python-can interface of the bus, e.g. socketcan"),
        ("--can-channel", "its channel, e.g. can0"),
        ("--can-bitrate", "its bit rate [bit/s]"),
        ("--ecu", "command that starts your ECU program with the graph"),
    ):
        ap.add_argument(opt, default="", help=f"{what} (passed to mwm-graph)")
    ap.add_argument(
        "--can-hub", action="store_true", help="the user-space CAN hub as the bus (mwm-graph)"
    )
    ap.add_argument(
        "--graph-arg",
        action="append",
        default=[],
        metavar="ARG",
        help="an extra mwm-graph argument, e.g. --graph-arg=--plant-params=my_plant.yaml",
    )
    a = ap.parse_args(argv)
    if a.offline and a.controller != "node":
        raise UsageError("--offline runs the built-in controller: use it with --controller node")
    for opt, path, folder in (
        ("--junit", a.junit, False),
        ("--report", a.report, True),
        ("--out", a.out, True),
    ):
        problem = output_problem(path, opt, folder=folder) if path else ""
        if problem:
            raise UsageError(problem)
    names = a.suites or [str(_shipped_dir() / DEFAULT_SUITE)]
    suites = [load_suite(n) for n in names]
    scenarios = _load_scenarios(suites)
    suite_name = suites[0].name if len(suites) == 1 else "+".join(s.name for s in suites)
    backend = "offline" if a.offline else a.controller
    graph_args: list[str] = []
    for opt in ("can_params", "can_interface", "can_channel", "can_bitrate", "ecu"):
        if getattr(a, opt):
            graph_args += ["--" + opt.replace("_", "-"), str(getattr(a, opt))]
    graph_args += ["--can-hub"] if a.can_hub else []
    if graph_args and (a.offline or a.controller == "node"):
        raise UsageError("the CAN options are for the bus backends: --controller loop or can")
    if a.controller == "loop" and not graph_args:
        graph_args = ["--can-hub"]  # the loop needs no hardware: the user-space hub by default
    if a.graph_arg and a.offline:
        raise UsageError("--graph-arg is for the live runs through mwm-graph, not --offline")
    graph_args += a.graph_arg
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%S")
    t0 = time.perf_counter()
    results: list[TestOutcome] = []
    tmp = tempfile.TemporaryDirectory(prefix="mwm-test-") if not a.out else None
    base = Path(a.out) if a.out else Path(tmp.name)  # type: ignore[union-attr]
    for s in suites:
        for path in s.tests:
            r = run_test(
                path,
                scenarios[path],
                backend=a.controller,
                offline=a.offline,
                workdir=base / s.name / path.stem,
                graph_args=graph_args,
                classname=s.name,
            )
            results.append(r)
            note = ""
            if r.run is not None and r.run.health != "ok":  # a failure may be the load's
                note = f"  [health {r.run.health}: {(r.run.health_reasons or ['?'])[0]}]"
            print(_line(r.case) + note, flush=True)
    wall = time.perf_counter() - t0
    cases = [r.case for r in results]
    n = {k: sum(c.result == k for c in cases) for k in (PASS, FAIL, ERROR, SKIP)}
    degraded = [
        f"{r.case.name}: {'; '.join(r.run.health_reasons) or 'degraded'}"
        for r in results
        if r.run is not None and r.run.health != "ok"
    ]
    health = "degraded" if degraded else "ok"
    print(
        f"mwm-test: {n[PASS]} passed, {n[FAIL]} failed, {n[ERROR]} errors, {n[SKIP]} skipped "
        f"in {wall:.1f} s ({suite_name}, backend {backend}); health {health}"
        + (
            f": {degraded[0]}" + (f" (+{len(degraded) - 1} more)" if len(degraded) > 1 else "")
            if degraded
            else ""
        ),
        flush=True,
    )
    props = {"backend": backend, "health": health, "suite": suite_name}
    if a.junit:
        p = write_junit(a.junit, suite_name, cases, timestamp=stamp, properties=props)
        print(f"mwm-test: JUnit XML {p}")
    if a.report:
        header = {"backend": backend, "started": stamp + " UTC", "health": health}
        header["result"] = (
            f"{n[PASS]} passed, {n[FAIL]} failed, {n[ERROR]} errors, {n[SKIP]} skipped"
        )
        p = write_report(Path(a.report), suite_name, results, header)
        print(f"mwm-test: report {p}")
    if tmp is not None:
        tmp.cleanup()
    if n[FAIL] or n[ERROR]:
        return EXIT_FAIL
    if degraded:
        print(
            "mwm-test: every test passed but the run's health is degraded (exit 3)", file=sys.stderr
        )
        return EXIT_DEGRADED
    return EXIT_OK


if __name__ == "__main__":
    from mwm_common.cli import run_tool

    sys.exit(run_tool("mwm-test", main))
