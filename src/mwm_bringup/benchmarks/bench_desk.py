#!/usr/bin/env python3
"""The load of the live views on the real-time graph: the plant's tick and every process's CPU.

    source ros2_ws/install/setup.bash
    python src/mwm_bringup/benchmarks/bench_desk.py [--seconds 60] [--rounds 1] [--scenario none]

One run measures, one after the other and printed side by side, the same real-time graph
(``mwm-graph --real-time --scenario none``: plant and controller, the machine standing with its
engine at idle; the plant computes the same physics every tick whether it moves or not) in
each configuration of :data:`CONFIGS`:

* ``graph alone``: the baseline;
* ``+ foxglove, 1 client``: ``--foxglove-port P`` with one Foxglove client (this process,
  tests/helpers/foxglove_ws.py) subscribed to every channel the server advertises, as the
  Foxglove app with the shipped layout open subscribes to its topics; the client's received
  machine_state rate is printed (the server streams at the full rate when it is 100 Hz);
* ``+ desk, 1 browser`` and ``+ foxglove + desk``: ``--desk --desk-port P`` with headless
  Chromium showing the desk page, printed only when ``mwm-graph --desk`` is accepted (the
  desk is another package's; the row appears once it is in the tree, else one line says it
  was skipped) and without a scenario driver (the desk replaces it).

Every configuration runs ``--rounds`` times (default 2), every other round in reverse order,
so that no row always runs first under a load that changes (the figures are those of all its
rounds). For each: after a warm-up (discovery, first messages), over ``--seconds`` of wall time, the
plant's own tick period (``tick_period_p99_ms`` / ``_max_ms`` of its diagnostics at the end of
the window; plant_node computes them over its last 60 s of ticks, so a window of 60 s or more
(the default) leaves the start-up out: with a shorter one they include it and the output says
so), its overruns in the window, the real-time factor, and the
CPU of each process of the graph (``/proc``: user + system time over the window, in % of one
core), and of the clients. The machine's load average and whether a QEMU guest runs are
printed first: compare the rows of one run only. Runs on its own ROS_DOMAIN_ID (default 95)
with localhost discovery.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "tests"))

WARMUP_S = 4.0  # s after the plant's first diagnostics before the window starts
PLANT_WINDOW_S = 60.0  # plant_node keeps the tick periods of its last minute (6000 ticks)
CLK_TCK = os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class Config:
    name: str
    foxglove: bool = False
    desk: bool = False


CONFIGS = (
    Config("graph alone"),
    Config("+ foxglove, 1 client", foxglove=True),
    Config("+ desk, 1 browser", desk=True),
    Config("+ foxglove + desk", foxglove=True, desk=True),
)


@dataclass
class Result:
    config: Config
    p99_ms: list[float] = field(default_factory=list)  # per plant diagnostics window
    max_ms: list[float] = field(default_factory=list)
    overruns: int = 0
    rtf: float = 0.0
    plant_hz: float = 0.0  # states the plant published per second of the window
    cpu: dict[str, float] = field(default_factory=dict)  # process -> % of one core
    client_hz: dict[str, float] = field(default_factory=dict)  # topic -> rate at the client
    note: str = ""


def merged(rs: list[Result]) -> Result:
    """The rounds of one configuration as one row: every 1 s window, the overruns per round
    (mean), CPU and rates averaged."""
    out = Result(rs[0].config)
    n = len(rs)
    for r in rs:
        out.p99_ms += r.p99_ms
        out.max_ms += r.max_ms
        for k, v in r.cpu.items():
            out.cpu[k] = out.cpu.get(k, 0.0) + v / n
        for k, v in r.client_hz.items():
            out.client_hz[k] = out.client_hz.get(k, 0.0) + v / n
        out.note = "; ".join(x for x in (out.note, r.note) if x)
    out.overruns = round(sum(r.overruns for r in rs) / n)
    out.rtf = sum(r.rtf for r in rs) / n
    out.plant_hz = sum(r.plant_hz for r in rs) / n
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def desk_available() -> bool:
    """``mwm-graph --desk`` is accepted (the desk package is in the tree)."""
    out = subprocess.run(
        [sys.executable, "-m", "mwm_bringup.run", "--help"], capture_output=True, text=True
    )
    return "--desk" in out.stdout


def children(pid: int) -> list[int]:
    out: list[int] = []
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/children") as f:
                out += [int(x) for x in f.read().split()]
    except OSError:
        pass
    return out


def descendants(pid: int) -> list[int]:
    todo, seen = [pid], []
    while todo:
        p = todo.pop()
        for c in children(p):
            seen.append(c)
            todo.append(c)
    return seen


def proc_name(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            args = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    except OSError:
        return "?"
    for a in args:
        base = os.path.basename(a)
        if base.endswith("_node") or base in ("composition", "mwm-graph"):
            return base
        if "chrom" in base:
            return "chromium"
    return os.path.basename(args[0]) if args else "?"


def cpu_seconds(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/stat") as f:
            parts = f.read().rsplit(")", 1)[1].split()
        return (int(parts[11]) + int(parts[12])) / CLK_TCK  # utime + stime
    except (OSError, IndexError, ValueError):
        return 0.0


class PlantDiagnostics:
    """The plant's diagnostics values (rclpy, in a thread of this process)."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile

        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node("bench_desk_probe")
        self.samples: list[tuple[float, dict[str, str]]] = []
        self._lock = threading.Lock()

        def on_diag(arr: Any) -> None:
            for s in arr.status:
                if s.name.endswith(": plant"):
                    with self._lock:
                        self.samples.append(
                            (time.monotonic(), {kv.key: kv.value for kv in s.values})
                        )

        self.node.create_subscription(
            DiagnosticArray, "/diagnostics", on_diag, QoSProfile(depth=50)
        )
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop:
            self.rclpy.spin_once(self.node, timeout_sec=0.1)

    def since(self, t: float) -> list[dict[str, str]]:
        with self._lock:
            return [v for w, v in self.samples if w >= t]

    def close(self) -> None:
        self._stop = True
        self._thread.join(timeout=2)
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def measure(
    cfg: Config, a: argparse.Namespace, probe: PlantDiagnostics, env: dict[str, str]
) -> Result:
    res = Result(cfg)
    args = [sys.executable, "-m", "mwm_bringup.run", "--real-time", "--scenario", a.scenario]
    args += ["--no-health", "--duration", str(a.seconds + WARMUP_S + 60)]
    fox_port = desk_port = 0
    if cfg.foxglove:
        fox_port = free_port()
        args += ["--foxglove-port", str(fox_port)]
    if cfg.desk:
        desk_port = free_port()
        args += ["--desk", "--desk-port", str(desk_port)]
    log = open(Path(a.tmp) / f"graph_{len(os.listdir(a.tmp))}.log", "w")  # noqa: SIM115
    graph = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
    client: Any = None
    browser: subprocess.Popen[bytes] | None = None
    try:
        t_start = time.monotonic()
        while not probe.since(t_start):  # the plant is up and reporting
            if graph.poll() is not None or time.monotonic() - t_start > 60:
                res.note = f"graph exited ({graph.returncode}) or no plant diagnostics: {log.name}"
                return res
            time.sleep(0.1)
        if cfg.foxglove:
            from helpers.foxglove_ws import FoxgloveClient

            client = FoxgloveClient(f"ws://127.0.0.1:{fox_port}")
            client.wait(lambda: len(client.channels) >= 6, 15, "the graph's channels")
            for sub, ch in enumerate(list(client.channels.values()), start=1):
                client.subscribe(sub, ch["id"])
        if cfg.desk:
            chrome = shutil.which("chromium") or shutil.which("chromium-browser")
            if chrome is None:
                res.note = "no chromium: the desk ran without a browser"
            else:
                browser = subprocess.Popen(
                    [
                        chrome,
                        "--headless",
                        "--disable-gpu",
                        "--no-sandbox",
                        "--remote-debugging-port=0",
                        f"http://127.0.0.1:{desk_port}/",
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    start_new_session=True,
                )
        time.sleep(WARMUP_S)
        pids = {p: proc_name(p) for p in descendants(graph.pid)}
        if browser is not None:
            pids.update({p: "chromium" for p in [browser.pid, *descendants(browser.pid)]})
        me = os.getpid()
        cpu0 = {p: cpu_seconds(p) for p in pids} | {me: cpu_seconds(me)}
        counts0 = {s: len(v) for s, v in client.messages.items()} if client else {}
        t0 = time.monotonic()
        time.sleep(a.seconds)
        wall = time.monotonic() - t0
        cpu1 = {p: cpu_seconds(p) for p in pids} | {me: cpu_seconds(me)}
        for p, name in pids.items():
            if name in ("mwm-graph",) or name.startswith("python"):
                continue
            res.cpu[name] = res.cpu.get(name, 0.0) + 100.0 * (cpu1[p] - cpu0[p]) / wall
        res.cpu[CLIENTS[0]] = 100.0 * (cpu1[me] - cpu0[me]) / wall
        if client is not None:
            topic_of = {sub: ch["topic"] for sub, ch in enumerate(client.channels.values(), 1)}
            for sub, msgs in client.messages.items():
                n = len(msgs) - counts0.get(sub, 0)
                res.client_hz[topic_of.get(sub, str(sub))] = n / wall
        window = probe.since(t0)[1:]  # the first window after t0 began before it
        # plant_node's figures cover its last PLANT_WINDOW_S of ticks: the last report only
        res.p99_ms = [float(d["tick_period_p99_ms"]) for d in window[-1:]]
        res.max_ms = [float(d["tick_period_max_ms"]) for d in window[-1:]]
        if len(window) >= 2:
            res.overruns = int(window[-1]["overruns"]) - int(window[0]["overruns"])
            res.rtf = float(window[-1]["real_time_factor"])
            states = int(window[-1]["states_published"]) - int(window[0]["states_published"])
            sim = float(window[-1]["sim_time_s"]) - float(window[0]["sim_time_s"])
            res.plant_hz = states / sim if sim > 0 else 0.0
        if graph.poll() is not None:
            res.note = f"the graph ended during the window ({graph.returncode}): {log.name}"
        return res
    finally:
        if client is not None:
            client.close()
        if browser is not None:
            os.killpg(browser.pid, signal.SIGTERM)
            browser.wait(10)
        if graph.poll() is None:
            graph.send_signal(signal.SIGINT)
            try:
                graph.wait(20)
            except subprocess.TimeoutExpired:
                graph.kill()
                graph.wait()
        log.close()


CLIENTS = ("bench (probe, client)", "chromium")


def graph_cpu(r: Result) -> float:
    """The CPU of the graph's processes (the nodes; not the clients)."""
    return sum(v for k, v in r.cpu.items() if k not in CLIENTS)


def fmt(xs: list[float], f: Any) -> str:
    return f"{f(xs):6.2f}" if xs else "     -"


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument(
        "--seconds",
        type=float,
        default=PLANT_WINDOW_S,
        help=f"measured window per row [s] (>= {PLANT_WINDOW_S:g}: the plant's tick figures "
        "without the start-up)",
    )
    ap.add_argument(
        "--scenario", default="none", help="a driver's scenario (real time); none: no driver"
    )
    ap.add_argument("--domain", type=int, default=95, help="ROS_DOMAIN_ID of the run")
    ap.add_argument(
        "--rounds",
        type=int,
        default=1,
        help="measure every configuration this often, every other round in reverse order",
    )
    a = ap.parse_args()
    a.tmp = tempfile.mkdtemp(prefix="bench_desk_")
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    os.environ.update(ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    qemu = subprocess.run(["pgrep", "-f", "qemu-system"], capture_output=True).returncode == 0
    load = os.getloadavg()
    print(
        f"bench_desk: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} "
        f"{load[2]:.2f}, QEMU guest {'running' if qemu else 'not running'}; "
        f"{a.rounds} x {a.seconds:g} s per row (every other round in reverse order) after "
        f"{WARMUP_S:g} s warm-up each; scenario {a.scenario}, real time"
    )
    if a.seconds < PLANT_WINDOW_S:
        print(
            f"bench_desk: --seconds {a.seconds:g} < {PLANT_WINDOW_S:g}: the plant's tick p99 and "
            f"max cover its last {PLANT_WINDOW_S:g} s, the start-up included"
        )
    desk = desk_available()
    if not desk:
        print("bench_desk: desk rows skipped (mwm-graph --desk is not in this tree)")
    elif a.scenario not in ("", "none"):
        desk = False
        print("bench_desk: desk rows skipped (the desk runs without a scenario driver)")
    configs = [c for c in CONFIGS if desk or not c.desk]
    probe = PlantDiagnostics()
    runs: dict[str, list[Result]] = {c.name: [] for c in configs}
    try:
        for k in range(a.rounds):  # every other round backwards: no row always runs first
            for cfg in configs if k % 2 == 0 else configs[::-1]:
                runs[cfg.name].append(measure(cfg, a, probe, env))
    finally:
        probe.close()
    results = [merged(rs) for rs in runs.values()]
    print()
    print(
        f"{'configuration':24s} {'tick p99 [ms]':>14s} {'worst p99':>10s} {'worst max':>10s} "
        f"{'overruns':>9s} {'RTF':>6s}   CPU [% of one core]   (overruns: mean per round)"
    )
    for r in results:
        cpu = ", ".join(f"{k} {v:.1f}" for k, v in sorted(r.cpu.items()))
        print(
            f"{r.config.name:24s} {fmt(r.p99_ms, statistics.median):>14s} "
            f"{fmt(r.p99_ms, max):>10s} {fmt(r.max_ms, max):>10s} {r.overruns:9d} "
            f"{r.rtf:6.3f}   {cpu}"
        )
        if r.client_hz:
            hz = {k: v for k, v in r.client_hz.items() if v > 0.5}
            print(
                f"{'':24s} the client received [1/s]: "
                + ", ".join(f"{k} {v:.1f}" for k, v in sorted(hz.items()))
                + f" (the plant published machine_state at {r.plant_hz:.1f})"
            )
        if r.note:
            print(f"{'':24s} note: {r.note}")
    base = results[0] if results else None
    if base is not None and base.p99_ms:
        for r in results[1:]:
            if r.p99_ms:
                d = statistics.median(r.p99_ms) - statistics.median(base.p99_ms)
                extra = graph_cpu(r) - graph_cpu(base)
                print(
                    f"{r.config.name:24s} vs graph alone: tick p99 {d:+.2f} ms, "
                    f"the graph's CPU {extra:+.1f} % of one core (clients not counted)"
                )
    print(f"logs: {a.tmp}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
