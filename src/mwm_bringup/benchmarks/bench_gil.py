#!/usr/bin/env python3
"""What the GIL switch interval costs a deadline thread: one process, one run, both settings.

    python src/mwm_bringup/benchmarks/bench_gil.py [--seconds 5] [--rounds 2]

A thread wakes at absolute 10 ms deadlines (``mwm_common.realtime.Deadlines``, as plant_node's
tick thread) while a second Python thread of the same process stays busy (as an executor
converting messages, or the CAN bridge's receive thread under a flood). Printed: the wake-up
lateness p50/p99/max and the deadlines missed with CPython's default switch interval (5 ms,
the baseline) and with ``mwm_common.realtime.SWITCH_INTERVAL_S`` (what the nodes set),
alternating, in the same run.
"""

from __future__ import annotations

import argparse
import sys
import threading

from mwm_common.realtime import SWITCH_INTERVAL_S, Deadlines

DEFAULT_SWITCH_S = 0.005  # CPython's default


def lateness(interval: float, seconds: float) -> tuple[list[float], int]:
    old = sys.getswitchinterval()
    sys.setswitchinterval(interval)
    stop = threading.Event()

    def busy() -> None:
        x = 0
        while not stop.is_set():
            for _ in range(1000):
                x += 1

    worker = threading.Thread(target=busy, daemon=True)
    worker.start()
    d = Deadlines(0.01)
    late: list[float] = []
    try:
        for _ in range(int(seconds / 0.01)):
            d.wait()
            late.append(d.late)
    finally:
        stop.set()
        worker.join()
        sys.setswitchinterval(old)
    return late, d.missed


def pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    print("deadline thread at 100 Hz beside a busy Python thread (one process)")
    for _ in range(a.rounds):
        for name, iv in (("default (baseline)", DEFAULT_SWITCH_S), ("nodes'", SWITCH_INTERVAL_S)):
            late, missed = lateness(iv, a.seconds)
            print(
                f"  switch interval {iv * 1e3:4.1f} ms {name:18s} wake-up late p50 "
                f"{pct(late, 0.5) * 1e3:6.2f}  p99 {pct(late, 0.99) * 1e3:6.2f}  max "
                f"{max(late) * 1e3:6.2f} ms, {missed} deadlines missed of {len(late) + missed}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
