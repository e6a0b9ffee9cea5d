#!/usr/bin/env python3
"""Real-time benchmark of the live graph (plant_node + controller_node + an operator probe).

    source ros2_ws/install/setup.bash
    python src/mwm_bringup/benchmarks/bench_graph.py [--seconds 60]

Prints: the plant's real-time factor and overruns, its tick period p50/p99 (from its
diagnostics) beside a bare Python sleep loop measured in the same run, the CPU used by each node
process, and the end-to-end latency from an actuator command to the first machine_state that
reflects it: the probe (the operator) moves the pedal once a second; the latency runs from the
arrival of the controller's actuator_command with the new engine speed request to the arrival of
the first machine_state whose engine_speed_demand equals it (both seen by the probe, one clock).
Runs on its own ROS_DOMAIN_ID (default 97) and localhost discovery.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "tests"))


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def sleep_loop(seconds: float, period: float, out: list[float]) -> None:
    t_end = time.monotonic() + seconds
    last = time.monotonic()
    nxt = last + period
    while last < t_end:
        time.sleep(max(0.0, nxt - time.monotonic()))
        now = time.monotonic()
        out.append(now - last)
        last = now
        nxt += period


def pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))] if s else math.nan


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--domain", type=int, default=97)
    a = ap.parse_args()
    from helpers.ros_probe import RosProbe
    from helpers.workspace import WORKSPACE

    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    ns = "/bench"

    def start(pkg: str, exe: str) -> subprocess.Popen[bytes]:
        return subprocess.Popen(
            [str(WORKSPACE.executable(pkg, exe)), "--ros-args", "-r", f"__ns:={ns}"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

    procs = {
        "plant_node": start("mwm_plant", "plant_node"),
        "controller_node": start("mwm_hst_controller", "controller_node"),
    }
    from mwm_interfaces.msg import ActuatorCommand, MachineState, OperatorInput

    probe = RosProbe(a.domain, ns=ns, name="bench_probe")
    cmd_seen: dict[float, float] = {}  # a changed engine request -> its arrival
    last_req = [math.nan]
    lat: list[float] = []

    def on_cmd(m: ActuatorCommand) -> None:
        v = round(m.engine_speed_request, 9)
        if v != last_req[0]:
            last_req[0] = v
            cmd_seen.clear()
            cmd_seen[v] = time.monotonic()

    def on_state(m: MachineState) -> None:
        t_cmd = cmd_seen.pop(round(m.engine_speed_demand, 9), None)
        if t_cmd is not None:
            lat.append(time.monotonic() - t_cmd)

    from helpers.ros_probe import RELIABLE

    probe.node.create_subscription(ActuatorCommand, "actuator_command", on_cmd, RELIABLE)
    probe.node.create_subscription(MachineState, "machine_state", on_state, RELIABLE)
    try:
        probe.wait_for(
            lambda: (
                len(probe.states) > 10 and probe.commands and probe.pub_op.get_subscription_count()
            ),
            timeout=60,
        )
        pedal = [0.3]

        def act() -> None:
            now = time.monotonic()
            if int(now) != int(now - 0.01):
                pedal[0] = 0.6 if pedal[0] == 0.3 else 0.3
            op = OperatorInput(direction=1, accelerator_pedal=pedal[0])
            op.header.stamp = probe.node.get_clock().now().to_msg()
            probe.pub_op.publish(op)

        bare: list[float] = []
        th = threading.Thread(target=sleep_loop, args=(a.seconds, 0.01, bare), daemon=True)
        cpu0 = {k: cpu_seconds(p.pid) for k, p in procs.items()}
        cpu_probe0 = time.process_time()
        t0 = time.monotonic()
        th.start()
        probe.spin_for(a.seconds, every=0.01, action=act)
        wall = time.monotonic() - t0
        th.join()
        cpu = {k: (cpu_seconds(p.pid) - cpu0[k]) / wall for k, p in procs.items()}
        cpu["probe (operator + measurement, this process)"] = (
            time.process_time() - cpu_probe0
        ) / wall
        probe.spin_for(1.2)
        d = probe.last_diag()
    finally:
        probe.close()
        for p in procs.values():
            p.terminate()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
    print(f"live graph, {a.seconds:.0f} s real time, 100 Hz plant tick (1 ms physics steps)")
    print(f"  plant real-time factor      {float(d['real_time_factor']):.3f} (last second)")
    print(f"  plant overruns (>1.5 tick)  {d['overruns']}")
    print(
        f"  plant tick period p50/p99   {float(d['tick_period_p50_ms']):.2f} / "
        f"{float(d['tick_period_p99_ms']):.2f} ms (max {float(d['tick_period_max_ms']):.2f})"
    )
    print(
        f"  bare sleep loop p50/p99     {pct(bare, 0.5) * 1e3:.2f} / {pct(bare, 0.99) * 1e3:.2f}"
        f" ms (max {max(bare) * 1e3:.2f}), same run"
    )
    print(f"  plant tick cost             {float(d['tick_cost_us']):.0f} us per tick")
    for k, v in cpu.items():
        print(f"  CPU {k:40s} {v * 100:.1f} % of one core")
    lat = lat[1:]  # the first change meets the graph still settling after discovery
    if lat:
        print(
            f"  command -> state latency    p50 {statistics.median(lat) * 1e3:.1f} ms, "
            f"p90 {pct(lat, 0.9) * 1e3:.1f} ms, max {max(lat) * 1e3:.1f} ms "
            f"({len(lat)} pedal changes)"
        )
        if os.environ.get("MWM_BENCH_VERBOSE"):
            print("  latencies [ms]:", " ".join(f"{x * 1e3:.1f}" for x in lat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
