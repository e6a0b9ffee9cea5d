"""`mwm-graph`: start the node graph of ``launch/mwm_graph.launch.py`` as processes.

    mwm-graph [--scenario mode_b|none|FILE] [--drive-mode normal|optimal] [--real-time]
              [--compose]
              [--namespace /m1] [--record DIR] [--plant-params F] [--controller-params F]
              [--controller node|can|loop] [--can-params F] [--can-interface I]
              [--can-channel C] [--can-bitrate B] [--can-hub [PORT]] [--ecu CMD]
              [--duration S] [--analyze] [--desk] [--desk-port N]

The same nodes with the same parameters as ``ros2 launch mwm_bringup mwm_graph.launch.py``
(see :mod:`mwm_bringup.graph`), for machines where ros2launch is not installed. With
``--compose`` (lockstep only) the plant, controller and driver run in one process with one
executor (:mod:`mwm_bringup.compose`), the other nodes as before. With
``--namespace /m2`` every node's /clock is remapped to /m2/clock: lockstep machines in two
namespaces of one domain keep their own clocks. With a scenario
it runs until the scenario driver exits (the working cycle is done), then stops the other nodes
(SIGINT, then SIGTERM, then SIGKILL) and, with ``--analyze``, prints the analysis of the
recording; while it runs, a progress line every 5 s of wall time (machine time, rate, segment,
route position: :mod:`mwm_bringup.progress`). Without a scenario (``--scenario none``) it runs
until the ECU command (``--ecu``) exits, Ctrl-C or ``--duration``. SIGTERM and SIGHUP stop it as
Ctrl-C does (the nodes in order, then exit 130), and its nodes get SIGTERM when it dies however
it dies (SIGKILL too): no node outlives a run.

ECU mode (``--controller can``, real time only): the CAN bridge in ECU mode takes the place of
the controller, the scenario's operator inputs go on the bus as OPI1. The bus is resolved by
:func:`mwm_bringup.canbus.resolve_can_bus` (command line > ``--can-params`` > python-can's
configuration > the bridge's defaults) and printed; ``--can-hub [PORT]`` starts the user-space
hub (:mod:`mwm_can_bridge.hub`) and points the bridge at it; ``--ecu CMD`` starts the ECU
program (a shell command; ``{interface}``, ``{channel}``, ``{bitrate}`` in it are replaced, and
``CAN_INTERFACE`` / ``CAN_CHANNEL`` / ``CAN_BITRATE`` are set for python-can). ``--controller
loop``: the built-in controller as an ECU on the bus (mirror bridge -> bus -> ECU-mode bridge).

A failing node fails the run loudly: when any node other than the driver (and the ECU) exits
(crash, kill, bad parameter, a bus that does not open) or the driver or ECU exits non-zero
(cycle failed or aborted, e.g. the plant restarted), its last output lines go to stderr and the
exit code is non-zero (the driver's, else 1).

Desk (``--desk``, ``--desk-port N``; real time only): desk_node (:mod:`mwm_desk`) serves the
live control desk on http://127.0.0.1:N/ in place of the scenario driver; a scenario beside it
or the lockstep is one line, exit 2.

Health (:mod:`mwm_bringup.health`): the nodes' diagnostics are judged against the documented
bounds; the verdict (``health ok`` or ``health DEGRADED: reasons``) is printed at the end, added
to ``--summary-file`` as ``health`` (the driver's summary; without a driver a file of its own),
and sets the exit code: 0 ok, 3 degraded,
1 failed, 2 a user error.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mwm_common.cli import ArgumentParser, doc_line, output_problem
from mwm_common.shutdown import (
    TOOL_STOP_SIGNALS,
    ignore_stop_signals,
    interrupt_on_stop_signals,
    restore_default_signals,
    term_with_parent,
)

from .graph import (
    COMPOSED,
    CONTROLLERS,
    DESK_DRIVER,
    DESK_LOCKSTEP,
    DESK_PORT,
    FOXGLOVE_PORT,
    HUB_NODE,
    GraphConfig,
    LockstepRefused,
    NodeSpec,
    desk_port_problem,
    foxglove_port_problem,
    graph_nodes,
    namespace_problem,
    scenario_problem,
)
from .health import EXIT_DEGRADED
from .machine_check import graph_mismatches
from .progress import PROGRESS_S, ProgressLine


def executable(package: str, name: str) -> str:
    """What ``ros2 run package name`` starts: <prefix>/lib/<package>/<name>."""
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix(package)) / "lib" / package / name
    if not path.exists():
        raise FileNotFoundError(f"{path} not found (is the workspace built and sourced?)")
    return str(path)


def start_process(
    args: list[str], env: dict[str, str] | None = None, cwd: str | None = None
) -> subprocess.Popen[str]:
    """A child in a session of its own (its process group is stopped as a whole), without stdin,
    its stdout and stderr merged into one line-buffered text pipe; it gets SIGTERM when this
    process dies."""
    return subprocess.Popen(
        args,
        env=env,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        bufsize=1,
        start_new_session=True,
        preexec_fn=term_with_parent(),
    )


class Proc:
    def __init__(
        self,
        name: str,
        args: list[str],
        log_dir: Path | None,
        env: dict[str, str] | None = None,
        echo: bool = False,
    ) -> None:
        self.name = name
        self.echo = echo  # every output line to the console as "[name] line" (the ECU's)
        self.log: IO[str] | None = None
        if log_dir is not None:
            log_dir.mkdir(parents=True, exist_ok=True)
            self.log = open(log_dir / f"{name}.log", "w")
        self.popen = start_process(args, env=env)
        self.ready = threading.Event()
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._pump, daemon=True)
        self._reader.start()

    @classmethod
    def node(cls, spec: NodeSpec, namespace: str, log_dir: Path | None) -> Proc:
        args = [executable(spec.package, spec.executable), *spec.ros_args(namespace)]
        return cls(spec.name, args, log_dir)

    def tail(self, n: int = 20) -> str:
        """The last ``n`` output lines (after the process ended: all it wrote)."""
        if self.popen.poll() is not None:
            self._reader.join(timeout=2.0)
        return "".join(self.lines[-n:])

    def report_exit(self) -> None:
        """'<node> exited with N' and the node's last output lines, on stderr."""
        print(
            f"mwm-graph: {self.name} exited with {self.popen.returncode}; "
            f"its last output:\n{self.tail()}",
            file=sys.stderr,
            end="",
            flush=True,
        )

    def _pump(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.lines.append(line)
            if self.log is not None:
                self.log.write(line)
                self.log.flush()
            if "ready" in line.lower() or BRIDGE_UP in line:
                self.ready.set()
            if (
                self.echo
                or os.environ.get("MWM_GRAPH_VERBOSE") == "1"
                or "ERROR" in line
                or "FATAL" in line
            ):
                sys.stderr.write(f"[{self.name}] {line}")

    def stop(self, timeout: float = 5.0) -> int:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.popen.poll() is not None:
                break
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                continue
        return self.popen.wait()


ECU_NAME = "ecu"
HUB_READY_S = 10.0  # the hub listens within this, or the run fails
BRIDGE_READY_S = 30.0  # the ECU starts once the bridges are up, at the latest after this
BRIDGE_UP = "J1939 bridge on"  # the bridge's line once its bus is open


def ecu_process(command: str, cfg: GraphConfig, log_dir: Path | None) -> Proc:
    """The ECU program (a shell command, run in mwm-graph's working directory) with the
    bridges' bus: ``{interface}``, ``{channel}``, ``{bitrate}`` replaced, CAN_INTERFACE /
    CAN_CHANNEL / CAN_BITRATE set; its output is shown on the console as ``[ecu] ...``."""
    bus = {"interface": cfg.can_interface, "channel": cfg.can_channel, "bitrate": cfg.can_bitrate}
    text = command
    for k, v in bus.items():
        text = text.replace("{" + k + "}", str(v))
    env = dict(os.environ)
    env.update({f"CAN_{k.upper()}": str(v) for k, v in bus.items()})
    return Proc(ECU_NAME, ["/bin/sh", "-c", text], log_dir, env=env, echo=True)


@dataclass
class RunResult:
    code: int = 0
    end: float | None = None  # monotonic time the run's finisher (driver, ECU) exited
    failed: bool = False  # a node failed (the code is its or 1)


def run_graph(
    cfg: GraphConfig,
    *,
    duration: float = 0.0,
    timeout: float = 3600.0,
    log_dir: Path | None = None,
    quiet: bool = False,
    ecu_command: str = "",
    result: RunResult | None = None,
    progress: Callable[[], Mapping[str, str] | None] | None = None,
) -> int:
    """Start the graph; return the scenario driver's (else the ECU's) exit code, 0 when
    neither; ``result`` gets the end time of the run for the health verdict. ``progress``
    gives the scenario driver's latest diagnostic values: a progress line from them every
    :data:`~.progress.PROGRESS_S` of wall time."""
    res = result if result is not None else RunResult()
    specs = graph_nodes(cfg)
    procs: list[Proc] = []
    t0 = time.monotonic()
    progress_line = ProgressLine()
    next_progress = t0 + PROGRESS_S

    def started(name: str, what: str) -> None:
        if not quiet:
            print(f"mwm-graph: started {what} as {cfg.namespace or ''}/{name}", flush=True)

    interrupt_on_stop_signals()
    try:
        # hub, recorder and plant first so that nothing is missed; the plant waits for its
        # subscribers in lockstep mode anyway
        rank = {HUB_NODE: -1, "recorder_node": 0, "plant_node": 1, COMPOSED: 1}
        order = sorted(specs, key=lambda s: rank.get(s.name, 2))
        for spec in order:
            try:
                proc = Proc.node(spec, cfg.namespace, log_dir)
            except FileNotFoundError as exc:
                print(f"mwm-graph: {exc}", file=sys.stderr)
                return 2
            procs.append(proc)
            started(spec.name, f"{spec.package}/{spec.executable}")
            if spec.name == HUB_NODE:
                deadline = time.monotonic() + HUB_READY_S
                while not proc.ready.wait(0.05):
                    if proc.popen.poll() is not None or time.monotonic() > deadline:
                        proc.stop()
                        proc.report_exit()
                        res.failed = True
                        return 1
        if ecu_command:
            # the ECU starts when the bridges are on the bus (or one failed: reported below)
            bridges = [p for p in procs if p.name.startswith("can_bridge")]
            deadline = time.monotonic() + BRIDGE_READY_S
            while not all(p.ready.is_set() for p in bridges) and time.monotonic() < deadline:
                if any(p.popen.poll() is not None for p in procs):
                    break
                time.sleep(0.05)
            procs.append(ecu_process(ecu_command, cfg, log_dir))
            started(ECU_NAME, repr(ecu_command))
        # the driver's process: its own, or the composed one it runs in (--compose)
        drivers = ("driver_node", COMPOSED) if cfg.driver else ("driver_node",)
        driver = next((p for p in procs if p.name in drivers), None)
        ecu = next((p for p in procs if p.name == ECU_NAME), None)
        finisher = driver or ecu
        if driver is None:
            progress = None  # the progress comes from the driver: none without one
        while True:
            time.sleep(0.2)
            if progress is not None and not quiet and time.monotonic() >= next_progress:
                next_progress += PROGRESS_S
                print(progress_line.line(progress(), time.monotonic() - t0), flush=True)
            for p in procs:
                if p is finisher or p.popen.poll() is None:
                    continue
                if p is ecu and p.popen.returncode == 0:
                    continue  # the ECU's program is done; the driver goes on
                p.report_exit()
                res.failed = True
                return 1 if p is not ecu else p.popen.returncode
            if finisher is not None and finisher.popen.poll() is not None:
                res.end = time.monotonic()
                code = finisher.popen.returncode
                if code != 0:
                    finisher.report_exit()
                    res.failed = True
                if not quiet:
                    what = "scenario" if finisher is driver else "ECU"
                    print(
                        f"mwm-graph: {what} done after {time.monotonic() - t0:.1f} s wall "
                        f"({finisher.name} exit code {code})",
                        flush=True,
                    )
                return code
            elapsed = time.monotonic() - t0
            if (duration and elapsed >= duration) or elapsed > timeout:
                res.end = time.monotonic()
                if finisher is not None and elapsed > timeout:
                    print(f"mwm-graph: timeout after {timeout:.0f} s", file=sys.stderr)
                    res.failed = True
                    return 1
                return 0
    except KeyboardInterrupt:
        res.end = time.monotonic()
        return 130
    finally:
        ignore_stop_signals(TOOL_STOP_SIGNALS)  # a SIGTERM now must not cut the stop short
        # in the reverse order of their start (the commanders before the plant, the hub after
        # the bridges), the recorder last, so that it gets everything the others sent
        for p in sorted(reversed(procs), key=lambda p: p.name == "recorder_node"):
            p.stop()
            if p.log is not None:
                p.log.close()
        restore_default_signals(TOOL_STOP_SIGNALS)


LOCKSTEP_REFUSAL = (
    "--controller {c} puts an ECU on the CAN bus, which runs in real time only "
    "(it cannot follow the lockstep's machine time): add --real-time"
)


def _add_health(summary_file: str, verdict: dict[str, object]) -> None:
    """The verdict into the driver's summary JSON, as ``health`` (without a driver: a file of
    its own with only ``health``)."""
    path = Path(summary_file)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    if isinstance(data, dict):
        data["health"] = verdict
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data, indent=1))


def _argument_problem(a: Any) -> str:
    """The first problem of mwm-graph's arguments that needs no file or node to see, else ''."""
    problem = namespace_problem(a.namespace, "--namespace")
    if problem:
        return problem
    if a.duration < 0:
        return f"--duration must be >= 0 s (0: no limit), got {a.duration:g}"
    if a.timeout <= 0:
        return f"--timeout must be > 0 s, got {a.timeout:g}"
    if a.compose and a.real_time:
        return (
            "--compose runs the lockstep only (plant, controller and driver in one process); "
            "drop --real-time, or --compose"
        )
    if a.foxglove_port is not None:
        problem = foxglove_port_problem(a.foxglove_port, "--foxglove-port")
        if problem:
            return problem
    if a.analyze and not a.record:
        return "--analyze needs --record DIR (it analyses that recording)"
    if a.out and not a.analyze:
        return "--out is the folder of --analyze's results: add --analyze (and --record DIR)"
    for opt, path, folder in (
        ("--record", a.record, True),
        ("--log-dir", a.log_dir, True),
        ("--summary-file", a.summary_file, False),
        ("--out", a.out, True),
    ):
        problem = output_problem(path, opt, folder=folder) if path else ""
        if problem:
            return problem
    return ""


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="mwm-graph", description=doc_line(__doc__))
    ap.add_argument(
        "--scenario",
        default=None,
        metavar="NAME|FILE",
        help="the driver's scenario: a shipped name (mwm-sim list) or a file; 'none' (or '') = "
        "no driver (default mode_b; none with --desk)",
    )
    ap.add_argument(
        "--drive-mode",
        default="",
        choices=["", "normal", "optimal"],
        help="drive mode of the controller (default: the scenario's)",
    )
    ap.add_argument(
        "--real-time",
        action="store_true",
        help="wall-clock real time instead of the deterministic lockstep",
    )
    ap.add_argument(
        "--compose",
        action="store_true",
        help="lockstep: plant, controller and driver in one process with one executor "
        "(mwm_bringup/composition; several times faster)",
    )
    ap.add_argument(
        "--namespace",
        default="",
        metavar="NS",
        help="namespace of the machine's nodes and of its clock: '/' and names of letters, "
        "digits and '_' joined by '/', e.g. /m2 (default: the root)",
    )
    ap.add_argument(
        "--controller",
        default="node",
        choices=list(CONTROLLERS),
        help="node: controller_node; can: an ECU on the CAN bus; loop: controller_node as an "
        "ECU on the bus",
    )
    ap.add_argument(
        "--plant-params", default="", metavar="FILE", help="plant_node's ROS parameter file"
    )
    ap.add_argument(
        "--controller-params",
        default="",
        metavar="FILE",
        help="controller_node's ROS parameter file",
    )
    ap.add_argument("--can-params", default="", help="CAN bridge ROS parameter file")
    ap.add_argument("--can-interface", default="", help="python-can interface of the bridges")
    ap.add_argument("--can-channel", default="", help="CAN channel of the bridges")
    ap.add_argument("--can-bitrate", type=int, default=0, help="bit rate [bit/s] of the bridges")
    ap.add_argument(
        "--can-hub",
        nargs="?",
        type=int,
        const=-1,
        default=None,
        metavar="PORT",
        help="start the user-space CAN hub (on PORT, default a free port) for the bridges",
    )
    ap.add_argument("--ecu", default="", help="shell command of the ECU program to start")
    ap.add_argument("--record", default="", help="rosbag2 (MCAP) folder to record into")
    ap.add_argument(
        "--summary-file",
        default="",
        metavar="FILE",
        help="the driver's summary JSON, with the health verdict added",
    )
    ap.add_argument("--log-dir", default="", help="write each node's output to DIR/<node>.log")
    ap.add_argument(
        "--duration",
        type=float,
        default=0.0,
        metavar="S",
        help="stop after S >= 0 s wall (default 0: never)",
    )
    ap.add_argument(
        "--timeout",
        type=float,
        default=3600.0,
        metavar="S",
        help="give up (stop the graph, exit 1) after S > 0 s wall (default 3600)",
    )
    ap.add_argument(
        "--analyze", action="store_true", help="analyse the recording (--record DIR) at the end"
    )
    ap.add_argument(
        "--out", default="", metavar="DIR", help="with --analyze: folder for summary and plots"
    )
    ap.add_argument(
        "--no-health", action="store_true", help="no health monitor (no verdict, exit code)"
    )
    # --- Foxglove live view (mwm_foxglove) ---
    ap.add_argument(
        "--foxglove",
        action="store_true",
        help=f"serve every topic to Foxglove / Lichtblick (ws://127.0.0.1:{FOXGLOVE_PORT})",
    )
    ap.add_argument(
        "--foxglove-port",
        type=int,
        default=None,
        metavar="N",
        help=f"the Foxglove server's port (default {FOXGLOVE_PORT}; 0 = a free one); "
        "implies --foxglove",
    )
    # --- the live control desk (mwm_desk) ---
    ap.add_argument(
        "--desk",
        action="store_true",
        help="serve the live control desk (a web page that watches and drives the machine; "
        "real time, instead of the scenario driver) on http://127.0.0.1:PORT/",
    )
    ap.add_argument(
        "--desk-port",
        type=int,
        default=None,
        metavar="N",
        help=f"the desk's TCP port (default {DESK_PORT}; implies --desk)",
    )
    a = ap.parse_args(argv)
    if a.desk_port is not None:
        a.desk = True
    if a.desk and a.scenario is not None and a.scenario not in ("", "none"):
        print(f"mwm-graph: --desk: {DESK_DRIVER}", file=sys.stderr)
        return 2
    if a.desk and not a.real_time:
        print(f"mwm-graph: --desk: {DESK_LOCKSTEP}", file=sys.stderr)
        return 2
    problem = "" if a.desk_port is None else desk_port_problem(a.desk_port, "--desk-port")
    if problem:
        print(f"mwm-graph: {problem}", file=sys.stderr)
        return 2
    if a.scenario is None:
        a.scenario = "none" if a.desk else "mode_b"
    problem = _argument_problem(a)
    if problem:
        print(f"mwm-graph: {problem}", file=sys.stderr)
        return 2
    try:
        cfg = GraphConfig(
            namespace=a.namespace,
            scenario=a.scenario,
            drive_mode=a.drive_mode,
            lockstep=not a.real_time,
            controller=a.controller,
            plant_params=a.plant_params,
            controller_params=a.controller_params,
            can_params=a.can_params,
            record=a.record,
            summary_file=a.summary_file,
            compose=a.compose,
            foxglove=a.foxglove or a.foxglove_port is not None,
            foxglove_port=FOXGLOVE_PORT if a.foxglove_port is None else a.foxglove_port,
            desk=a.desk,
            desk_port=a.desk_port if a.desk_port is not None else DESK_PORT,
        )
    except LockstepRefused:
        print(f"mwm-graph: {LOCKSTEP_REFUSAL.format(c=a.controller)}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"mwm-graph: {exc}", file=sys.stderr)
        return 2
    bus_given = a.can_interface or a.can_channel or a.can_bitrate or a.can_hub is not None
    if not cfg.on_bus and (bus_given or a.ecu):
        opt = "--ecu" if a.ecu and not bus_given else "--can-*"
        print(
            f"mwm-graph: {opt} needs a CAN bus: add --controller can (an ECU drives) or "
            "--controller loop",
            file=sys.stderr,
        )
        return 2
    if cfg.driver:
        problem = scenario_problem(cfg.scenario)
        if problem:
            print(f"mwm-graph: {problem}", file=sys.stderr)
            return 2
    try:
        mismatches = graph_mismatches(cfg)
    except ValueError as exc:
        print(f"mwm-graph: {exc}", file=sys.stderr)
        return 2
    if mismatches:  # the plant and the controller describe different machines
        print(f"mwm-graph: {mismatches[0]}", file=sys.stderr)
        return 2
    if a.record and Path(a.record).exists():
        print(f"mwm-graph: {a.record} exists; choose a new recording folder", file=sys.stderr)
        return 2
    if cfg.on_bus:
        from mwm_can_bridge.hub import free_port

        from .canbus import resolve_can_bus

        port = 0 if a.can_hub is None else (a.can_hub if a.can_hub > 0 else free_port())
        try:
            bus = resolve_can_bus(
                a.can_interface, a.can_channel, a.can_bitrate, port, cfg.can_params
            )
        except ValueError as exc:
            print(f"mwm-graph: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        print(f"mwm-graph: {bus.text()}", flush=True)
        cfg = bus.configure(cfg, port)
    monitor = None
    if not a.no_health:
        from .health import Health
        from .monitor import GraphMonitor

        monitor = GraphMonitor(cfg.namespace, Health(lockstep=cfg.lockstep))
    if cfg.desk:
        print(f"mwm-graph: the desk: http://127.0.0.1:{cfg.desk_port}/", flush=True)
    res = RunResult()
    try:
        code = run_graph(
            cfg,
            duration=a.duration,
            timeout=a.timeout,
            log_dir=Path(a.log_dir) if a.log_dir else None,
            ecu_command=a.ecu,
            result=res,
            progress=monitor.driver_values if monitor is not None else None,
        )
    finally:
        verdict = monitor.verdict(res.end) if monitor is not None else None
        if monitor is not None:
            monitor.stop()
    if verdict is not None and not res.failed and code in (0, 130):
        from .health import exit_code, format_verdict

        print(f"mwm-graph: {format_verdict(verdict)}", flush=True)
        if cfg.summary_file:
            _add_health(cfg.summary_file, verdict)
        if code == 0:
            code = exit_code(verdict)
    if code in (0, EXIT_DEGRADED) and a.analyze and a.record:
        from .analysis import main as analyze

        acode = analyze([a.record, *(["--out", a.out] if a.out else [])])
        return acode if acode != 0 else code
    return code


if __name__ == "__main__":
    from mwm_common.cli import run_tool

    sys.exit(run_tool("mwm-graph", main))
