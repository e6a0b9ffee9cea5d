#!/usr/bin/env python3
"""Benchmark of the working-cycle tooling: the whole catalogue in both drive modes and a
100-point sweep (issue 7).

    python src/mwm_cycles/benchmarks/bench_cycles.py [--workers 2] [--points 100]
           [--sweep-scenario mode_b] [--live] [--json FILE]

Prints, for the catalogue (9 scenarios x 2 modes): machine time, fuel, cycle time and wall time
per run, the total wall time run one after the other in this process, and on the local process
pool; then the wall time of a sweep of ``optimal.n_ps_rpm`` over ``--points`` values on the
pool. ``--live`` also runs the catalogue through the ROS graph in lockstep (plant_node,
controller_node, driver_node; about 20 min on two cores) and compares it with the offline runs.
Run it after sourcing the workspace (``source ros2_ws/install/setup.bash``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mwm_cycles.cycles.catalogue import CATALOGUE, MODES
from mwm_cycles.cycles.runner import MachineConfig, run_scenario
from mwm_cycles.cycles.scenario import load_scenario
from mwm_cycles.cycles.study import Job, executor, run_jobs, sweep


def live_run(name: str, mode: str, domain: int) -> tuple[dict[str, Any], float]:
    """One lockstep run through the graph; (driver summary, wall time)."""
    from ament_index_python.packages import get_package_prefix

    def exe(pkg: str, node: str) -> str:
        return str(Path(get_package_prefix(pkg)) / "lib" / pkg / node)

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    ros = ["--ros-args", "-r", "__ns:=/bench"]
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "summary.json"
        cmds = [
            [
                exe("mwm_plant", "plant_node"),
                *ros,
                "-p",
                "lockstep:=true",
                "-p",
                "lockstep_min_subscribers:=2",
                "-p",
                "lockstep_wait_environment:=true",
            ],
            [
                exe("mwm_hst_controller", "controller_node"),
                *ros,
                "-p",
                "use_sim_time:=true",
                "-p",
                "lockstep:=true",
                "-p",
                "lockstep_wait_operator:=true",
            ],
        ]
        t0 = time.perf_counter()
        others = [
            subprocess.Popen(c, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for c in cmds
        ]
        try:
            drv = [
                exe("mwm_cycles", "driver_node"),
                *ros,
                "-p",
                "use_sim_time:=true",
                "-p",
                f"scenario:={name}",
                "-p",
                f"drive_mode:={mode}",
                "-p",
                "lockstep:=true",
                "-p",
                f"summary_file:={summary}",
            ]
            subprocess.run(
                drv,
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                timeout=3600,
                check=False,
            )
            wall = time.perf_counter() - t0
        finally:
            for p in others:
                p.terminate()
            for p in others:
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
        return json.loads(summary.read_text()), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--points", type=int, default=100)
    ap.add_argument("--sweep-scenario", default="mode_b")
    ap.add_argument("--live", action="store_true", help="also run the catalogue live (lockstep)")
    ap.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    a = ap.parse_args()

    scenarios = {n: load_scenario(n) for n in CATALOGUE}
    run_scenario(scenarios["kick_down"], "normal", record=False)  # load the compiled kernel
    report: dict[str, Any] = {"workers": a.workers, "cpus": os.cpu_count(), "runs": []}

    print(f"catalogue, both modes, one after the other (1 process), {os.cpu_count()} CPUs:")
    print(f"  {'scenario':<16}{'mode':<9}{'machine s':>10}{'fuel l':>9}{'wall s':>8}{'x real':>8}")
    t0 = time.perf_counter()
    offline: dict[tuple[str, str], dict[str, Any]] = {}
    for n in CATALOGUE:
        for m in MODES:
            r = run_scenario(scenarios[n], m)
            s = r.summary
            offline[(n, m)] = s
            print(
                f"  {n:<16}{m:<9}{s['cycle_time_s']:>10.1f}{s['fuel_l']:>9.4f}{r.wall_s:>8.2f}"
                f"{s['cycle_time_s'] / r.wall_s:>8.0f}"
            )
            report["runs"].append(
                {
                    "scenario": n,
                    "mode": m,
                    "machine_s": s["cycle_time_s"],
                    "fuel_l": s["fuel_l"],
                    "wall_s": r.wall_s,
                }
            )
    serial = time.perf_counter() - t0
    machine = sum(s["cycle_time_s"] for s in offline.values())
    print(
        f"  total: {machine:.0f} s machine time in {serial:.1f} s wall "
        f"({machine / serial:.0f}x real time)"
    )

    cfg = MachineConfig().resolved()
    jobs = [Job(scenarios[n], m, cfg) for n in CATALOGUE for m in MODES]
    jobs.sort(key=lambda j: -j.scenario.route_length_m)
    with executor(workers=a.workers) as ex:
        run_jobs(ex, jobs[: a.workers])  # start the workers (import + kernel load) first
        t0 = time.perf_counter()
        run_jobs(ex, jobs)
        pool = time.perf_counter() - t0
    print(f"catalogue, both modes, on {a.workers} local processes: {pool:.1f} s wall")

    sc = scenarios[a.sweep_scenario]
    lo, hi = 900.0, 2000.0
    grid = {"optimal.n_ps_rpm": [lo + (hi - lo) * i / (a.points - 1) for i in range(a.points)]}
    res = sweep([sc], grid, "optimal", workers=a.workers)
    best = min((r for r in res.rows if r["completed"]), key=lambda r: r["fuel_l"])
    print(
        f"sweep of optimal.n_ps_rpm over {a.points} points on {a.sweep_scenario} (optimal): "
        f"{res.wall_s:.1f} s wall on {res.workers} "
        f"(least fuel at {best['optimal.n_ps_rpm']:.0f} rpm: {best['fuel_l']:.4f} l, "
        f"{best['cycle_time_s']:.1f} s)"
    )
    report.update(
        catalogue_serial_wall_s=serial,
        catalogue_machine_s=machine,
        catalogue_pool_wall_s=pool,
        sweep_points=a.points,
        sweep_wall_s=res.wall_s,
    )

    if a.live:
        print("catalogue live (lockstep graph: plant_node, controller_node, driver_node):")
        total = 0.0
        same = 0
        for i, (n, m) in enumerate((n, m) for n in CATALOGUE for m in MODES):
            live, wall = live_run(n, m, 150 + i % 50)
            total += wall
            off = offline[(n, m)]
            eq = all(live[k] == off[k] for k in ("fuel_l", "cycle_time_s", "distance_m"))
            same += eq
            print(
                f"  {n:<16}{m:<9}{live['status']:<11} fuel {live['fuel_l']:.4f} l  time "
                f"{live['cycle_time_s']:7.2f} s  wall {wall:6.1f} s  "
                f"{'= offline' if eq else 'DIFFERS from offline'}"
            )
        print(f"  total {total:.0f} s wall; {same}/{len(offline)} equal to the offline runs")
        report.update(live_wall_s=total, live_equal=same)
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
