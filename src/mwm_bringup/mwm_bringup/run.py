"""`mwm-graph`: start the node graph of ``launch/mwm_graph.launch.py`` as processes.

    mwm-graph [--scenario mode_b] [--drive-mode normal|optimal] [--real-time]
              [--namespace /m1] [--record DIR] [--plant-params F] [--controller-params F]
              [--controller node|can] [--duration S] [--analyze]

The same nodes with the same parameters as ``ros2 launch mwm_bringup mwm_graph.launch.py``
(see :mod:`mwm_bringup.graph`), for machines where ros2launch is not installed. With
``--namespace /m2`` every node's /clock is remapped to /m2/clock: lockstep machines in two
namespaces of one domain keep their own clocks. With a scenario
it runs until the scenario driver exits (the working cycle is done), then stops the other nodes
(SIGINT, then SIGTERM, then SIGKILL) and, with ``--analyze``, prints the analysis of the
recording. Without a scenario it runs until Ctrl-C or ``--duration``.

A failing node fails the run loudly: when any node other than the driver exits (crash, kill,
bad parameter) or the driver exits non-zero (cycle failed or aborted, e.g. the plant restarted),
its last output lines go to stderr and the exit code is non-zero (the driver's, else 1).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO

from .graph import GraphConfig, NodeSpec, graph_nodes
from .machine_check import graph_mismatches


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
    its stdout and stderr merged into one line-buffered text pipe."""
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
    )


class Proc:
    def __init__(self, spec: NodeSpec, namespace: str, log_dir: Path | None) -> None:
        self.spec = spec
        args = [executable(spec.package, spec.executable), *spec.ros_args(namespace)]
        self.log: IO[str] | None = None
        if log_dir is not None:
            log_dir.mkdir(parents=True, exist_ok=True)
            self.log = open(log_dir / f"{spec.name}.log", "w")
        self.popen = start_process(args)
        self.ready = threading.Event()
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._pump, daemon=True)
        self._reader.start()

    def tail(self, n: int = 20) -> str:
        """The last ``n`` output lines (after the process ended: all it wrote)."""
        if self.popen.poll() is not None:
            self._reader.join(timeout=2.0)
        return "".join(self.lines[-n:])

    def report_exit(self) -> None:
        """'<node> exited with N' and the node's last output lines, on stderr."""
        print(
            f"mwm-graph: {self.spec.name} exited with {self.popen.returncode}; "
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
            if "ready" in line:
                self.ready.set()
            if os.environ.get("MWM_GRAPH_VERBOSE") == "1" or "ERROR" in line or "FATAL" in line:
                sys.stderr.write(f"[{self.spec.name}] {line}")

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


def run_graph(
    cfg: GraphConfig,
    *,
    duration: float = 0.0,
    timeout: float = 3600.0,
    log_dir: Path | None = None,
    quiet: bool = False,
) -> int:
    """Start the graph; return the scenario driver's exit code (0 when no driver)."""
    specs = graph_nodes(cfg)
    procs: list[Proc] = []
    t0 = time.monotonic()
    try:
        # recorder and plant first so that nothing is missed; the plant waits for its
        # subscribers in lockstep mode anyway
        order = sorted(specs, key=lambda s: {"recorder_node": 0, "plant_node": 1}.get(s.name, 2))
        for spec in order:
            try:
                procs.append(Proc(spec, cfg.namespace, log_dir))
            except FileNotFoundError as exc:
                print(f"mwm-graph: {exc}", file=sys.stderr)
                return 2
            if not quiet:
                print(
                    f"mwm-graph: started {spec.package}/{spec.executable} as "
                    f"{cfg.namespace or ''}/{spec.name}",
                    flush=True,
                )
        driver = next((p for p in procs if p.spec.name == "driver_node"), None)
        while True:
            time.sleep(0.2)
            for p in procs:
                if p is not driver and p.popen.poll() is not None:
                    p.report_exit()
                    return 1
            if driver is not None and driver.popen.poll() is not None:
                if driver.popen.returncode != 0:
                    driver.report_exit()
                if not quiet:
                    print(
                        f"mwm-graph: scenario done after {time.monotonic() - t0:.1f} s wall "
                        f"(driver exit code {driver.popen.returncode})",
                        flush=True,
                    )
                return driver.popen.returncode
            elapsed = time.monotonic() - t0
            if (duration and elapsed >= duration) or elapsed > timeout:
                if driver is not None and elapsed > timeout:
                    print(f"mwm-graph: timeout after {timeout:.0f} s", file=sys.stderr)
                    return 1
                return 0
    except KeyboardInterrupt:
        return 130
    finally:
        # the recorder last, so that it gets everything the others sent
        for p in sorted(procs, key=lambda p: p.spec.name == "recorder_node"):
            p.stop()
            if p.log is not None:
                p.log.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="mwm-graph", description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="mode_b", help="scenario name or file ('' = no driver)")
    ap.add_argument("--drive-mode", default="", choices=["", "normal", "optimal"])
    ap.add_argument(
        "--real-time",
        action="store_true",
        help="wall-clock real time instead of the deterministic lockstep",
    )
    ap.add_argument(
        "--namespace", default="", help="namespace of the machine's nodes and of its clock"
    )
    ap.add_argument("--controller", default="node", choices=["node", "can"])
    ap.add_argument("--plant-params", default="")
    ap.add_argument("--controller-params", default="")
    ap.add_argument("--can-params", default="", help="CAN bridge ROS parameter file")
    ap.add_argument("--record", default="", help="rosbag2 (MCAP) folder to record into")
    ap.add_argument("--summary-file", default="")
    ap.add_argument("--log-dir", default="", help="write each node's output to DIR/<node>.log")
    ap.add_argument("--duration", type=float, default=0.0, help="stop after S s wall (0: never)")
    ap.add_argument("--timeout", type=float, default=3600.0)
    ap.add_argument("--analyze", action="store_true", help="analyse the recording at the end")
    ap.add_argument("--out", default="", help="with --analyze: folder for summary and plots")
    a = ap.parse_args(argv)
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
        )
    except ValueError as exc:
        print(f"mwm-graph: {exc}", file=sys.stderr)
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
    code = run_graph(
        cfg, duration=a.duration, timeout=a.timeout, log_dir=Path(a.log_dir) if a.log_dir else None
    )
    if code == 0 and a.analyze and a.record:
        from .analysis import main as analyze

        return analyze([a.record, *(["--out", a.out] if a.out else [])])
    return code


if __name__ == "__main__":
    sys.exit(main())
