#!/usr/bin/env python3
"""Lockstep benchmark: Mode B (optimal) through the live nodes, each way side by side in one run.

    source ros2_ws/install/setup.bash
    python src/mwm_bringup/benchmarks/bench_lockstep.py [--ways separate,compose,single]
        [--scenario mode_b] [--drive-mode optimal] [--profile DIR]

Ways: ``separate`` (the baseline: ``mwm-graph``, one process per node), ``compose``
(``mwm-graph --compose``: plant, controller and driver in one process, rclpy's EventsExecutor),
``single`` (the same composition with rclpy's SingleThreadedExecutor, started directly). For
each: the wall time of the command (start-up included), split into the start-up (from the
command to the plant's first tick: process starts, imports, numba load, DDS discovery) and the
ticks (first tick to the driver's summary), the lockstep real-time factor (machine time of the
ticks over their wall time), the CPU seconds of all its processes, and whether the driver's
summary equals the offline library run (``mwm-sim run``, timed too: the floor) to the last bit.
Times come from the nodes' own log stamps. ``--profile DIR``: each node process writes a
cProfile (``MWM_PROFILE_DIR``, ``mwm_common.profiling``) under DIR/<way>/. The machine load
(load average, a QEMU guest) is printed beside the figures: compare ways of one run only.
Runs on its own ROS_DOMAIN_ID (default 98) and localhost discovery.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

KEYS = ("fuel_l", "cycle_time_s", "distance_m", "max_speed_m_s", "max_stop_error_m", "stops")
WAYS = ("separate", "compose", "single")
FIRST_TICK = "lockstep: graph connected, starting at t = 0"
SUMMARY = "]: summary: fuel"
STAMP = re.compile(r"^\[\w+\] \[(\d+\.\d+)\]")


def load() -> str:
    one, five, _ = os.getloadavg()
    qemu = subprocess.run(["pgrep", "-f", "qemu-system"], capture_output=True).returncode == 0
    return f"load {one:.2f}/{five:.2f}" + (", QEMU guest running" if qemu else "")


def stamp_of(lines: list[str], marker: str) -> float | None:
    for line in lines:
        if marker in line:
            m = STAMP.match(line)
            if m:
                return float(m.group(1))
    return None


@dataclass
class Result:
    way: str
    code: int
    wall_s: float
    startup_s: float
    ticks_s: float
    machine_s: float
    cpu_s: float
    identical: bool
    note: str

    @property
    def rtf(self) -> float:
        return self.machine_s / self.ticks_s if self.ticks_s > 0 else 0.0


def command(way: str, scenario: str, mode: str, summary: Path, logs: Path) -> list[str]:
    base = ["--scenario", scenario, "--drive-mode", mode, "--summary-file", str(summary)]
    if way in ("separate", "compose"):
        extra = ["--compose"] if way == "compose" else []
        return ["mwm-graph", *base, *extra, "--log-dir", str(logs), "--no-health"]
    from mwm_bringup.graph import GraphConfig, graph_nodes
    from mwm_bringup.run import executable

    cfg = GraphConfig(scenario=scenario, drive_mode=mode, summary_file=str(summary), compose=True)
    spec = graph_nodes(cfg)[0]
    return [executable(spec.package, spec.executable), "--executor", "single", *spec.args]


def run_way(way: str, a: argparse.Namespace, off: dict[str, Any], tmp: Path) -> Result:
    summary, logs = tmp / f"{way}.json", tmp / f"{way}-logs"
    env = dict(os.environ)
    if a.profile:
        env["MWM_PROFILE_DIR"] = str(Path(a.profile) / way)
    cmd = command(way, a.scenario, a.drive_mode, summary, logs)
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=a.timeout)
    wall = time.time() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    lines = (res.stdout + res.stderr).splitlines()  # ROS logs go to stderr
    if logs.is_dir():
        for f in sorted(logs.glob("*.log")):
            lines += f.read_text(errors="replace").splitlines()
    first, end = stamp_of(lines, FIRST_TICK), stamp_of(lines, SUMMARY)
    if res.returncode != 0 or first is None or end is None or not summary.is_file():
        tail = "\n".join((res.stdout + res.stderr).splitlines()[-15:])
        print(f"{way}: FAILED (exit {res.returncode}):\n{tail}", file=sys.stderr)
        return Result(way, res.returncode, wall, 0.0, 0.0, 0.0, cpu, False, "failed")
    live = json.loads(summary.read_text())
    same = [k for k in (*KEYS, "energy_kj") if live.get(k) == off.get(k)]
    identical = len(same) == len(KEYS) + 1
    note = "" if identical else "differs: " + ", ".join(sorted(set(KEYS) - set(same)))
    machine = live["live"]["states"] * 0.01  # one state per 10 ms tick, final hold included
    return Result(way, 0, wall, first - t0, end - first, machine, cpu, identical, note)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--ways", default="separate,compose,single", help="comma-separated: " + ", ".join(WAYS)
    )
    ap.add_argument("--scenario", default="mode_b")
    ap.add_argument("--drive-mode", default="optimal", choices=["normal", "optimal"])
    ap.add_argument("--domain", type=int, default=98)
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--profile", default="", metavar="DIR", help="cProfile of each node process")
    a = ap.parse_args()
    ways = [w for w in a.ways.split(",") if w]
    bad = [w for w in ways if w not in WAYS]
    if bad:
        print(
            f"bench_lockstep: --ways {bad[0]!r}: must be among {', '.join(WAYS)}", file=sys.stderr
        )
        return 2
    os.environ["ROS_DOMAIN_ID"] = str(a.domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    from mwm_cycles.cycles.runner import run_scenario
    from mwm_cycles.cycles.scenario import load_scenario

    print(f"bench_lockstep: {a.scenario} ({a.drive_mode}), lockstep; {load()}")
    t0 = time.perf_counter()
    off = run_scenario(load_scenario(a.scenario), drive_mode=a.drive_mode).summary
    t_off = time.perf_counter() - t0
    print(f"offline mwm-sim run (the floor): {t_off:.2f} s for a {off['cycle_time_s']} s cycle")
    results = []
    with tempfile.TemporaryDirectory(prefix="bench_lockstep_") as tmp:
        for way in ways:
            before = load()
            r = run_way(way, a, off, Path(tmp))
            results.append((r, before))
    head = (
        f"{'way':<9} {'wall s':>7} {'start-up s':>10} {'ticks s':>8} {'RTF':>6} "
        f"{'CPU s':>6}  bit-identical  load before"
    )
    print(head)
    for r, before in results:
        same = "yes" if r.identical else f"NO {r.note}"
        print(
            f"{r.way:<9} {r.wall_s:7.2f} {r.startup_s:10.2f} {r.ticks_s:8.2f} {r.rtf:6.2f} "
            f"{r.cpu_s:6.1f}  {same:<13}  {before}"
        )
    base = next((r for r, _ in results if r.way == "separate" and r.code == 0), None)
    for r, _ in results:
        if base is not None and r is not base and r.code == 0 and r.ticks_s > 0:
            print(
                f"{r.way} vs separate: ticks {base.ticks_s / r.ticks_s:.1f}x faster, wall "
                f"{base.wall_s / r.wall_s:.1f}x, start-up {base.startup_s:.1f} -> "
                f"{r.startup_s:.1f} s"
            )
    print(f"after: {load()}")
    return 0 if all(r.code == 0 and r.identical for r, _ in results) else 1


if __name__ == "__main__":
    sys.exit(main())
