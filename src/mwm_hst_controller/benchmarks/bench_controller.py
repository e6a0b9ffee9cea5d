"""Cost of one HstController.update() call (mean, p50, p99, max over N calls, default 100 000).

    python src/mwm_hst_controller/benchmarks/bench_controller.py [--calls N]

Runs without ROS (plain Python). The inputs vary every call (engine speed sweep, speed, joystick
and pedals, mode switches every 1000 calls) so that every branch of the law is exercised. Each
call is timed on its own with time.perf_counter_ns (the timer's own cost, measured and printed,
is included). The share of the 10 ms control period (100 Hz) is printed for the mean and p99.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mwm_hst_controller.control import (  # noqa: E402
    RPM,
    HstController,
    OperatorCommand,
    PlantFeedback,
)

PERIOD_S = 0.01


def make_inputs(n: int) -> list[tuple[float, OperatorCommand, PlantFeedback]]:
    out = []
    for k in range(n):
        t = k * PERIOD_S
        mode = (k // 1000) % 2
        phase = (k % 1000) / 1000.0
        lever = 0.5 + 0.5 * math.sin(2 * math.pi * phase)
        op = OperatorCommand(
            drive_mode=mode,
            direction=1 if (k // 3000) % 3 else -1,
            accelerator_pedal=lever,
            joystick=lever,
            brake_pedal=0.5 * max(0.0, math.sin(2 * math.pi * phase * 3)),
            gear_up=(k % 1700) < 5,
            gear_down=(k % 2300) < 5,
        )
        fb = PlantFeedback(
            engine_speed=(850.0 + 1550.0 * phase) * RPM,
            velocity=3.0 * math.sin(2 * math.pi * phase),
            gear=1 + (k // 5000) % 2,
            motor_ratio=0.7,
        )
        out.append((t, op, fb))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000)
    args = ap.parse_args()
    inputs = make_inputs(args.calls)
    c = HstController()
    for t, op, fb in inputs[:2000]:  # warm-up
        c.update(t, op, fb)
    c = HstController()
    clock = time.perf_counter_ns
    overhead = min(-clock() + clock() for _ in range(1000))
    times = []
    for t, op, fb in inputs:
        t0 = clock()
        c.update(t, op, fb)
        times.append(clock() - t0)
    us = sorted(x / 1000.0 for x in times)
    mean = statistics.fmean(us)
    p50 = us[len(us) // 2]
    p99 = us[min(len(us) - 1, int(0.99 * len(us)))]
    period_us = PERIOD_S * 1e6
    print(f"HstController.update(): {len(us)} calls, Python {sys.version.split()[0]}")
    print(f"  mean {mean:.2f} us   p50 {p50:.2f} us   p99 {p99:.2f} us   max {us[-1]:.1f} us")
    print(f"  (timer overhead {overhead / 1000.0:.3f} us per call included)")
    print(
        f"  share of the {PERIOD_S * 1e3:.0f} ms period: mean {100 * mean / period_us:.3f} %, "
        f"p99 {100 * p99 / period_us:.3f} %"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
