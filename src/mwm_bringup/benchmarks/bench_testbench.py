"""Benchmark of `mwm-test --offline`: the shipped fault suite beside its baseline.

    python src/mwm_bringup/benchmarks/bench_testbench.py [--repeat 3]

Baseline: the suite's drive (faults/drive.yaml) run offline as many times as the suite has
tests that run offline, no faults, no expectations. Then the suite itself (faults, the
controller's reactions, the expectations and the DTC monitor). Prints the wall time of each
(best of --repeat, after one warm-up run that compiles the plant kernel) and the ratio: what the
test bench costs on top of the runs it judges. A ratio below 1 is possible: many fault runs are
shorter than the drive (a stall ends the run at 2 s, a stopped machine stops quicker).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import time
from pathlib import Path

from mwm_bringup.testbench import DEFAULT_SUITE, load_suite, main
from mwm_cycles.cycles.runner import run_scenario
from mwm_cycles.cycles.scenario import load_scenario, shipped_dir


def _suite_s() -> float:
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(["--offline"])
    if code != 0:
        raise SystemExit(f"the fault suite did not pass offline (exit {code})")
    return time.perf_counter() - t0


def main_bench() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    suite = load_suite(str(shipped_dir() / DEFAULT_SUITE))
    offline = [p for p in suite.tests if not Path(p).stem.startswith("can_")]
    drive = load_scenario(shipped_dir() / "faults" / "drive.yaml")
    run_scenario(drive)  # warm-up: the plant kernel's JIT
    base = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        for _p in offline:
            run_scenario(drive)
        base.append(time.perf_counter() - t0)
    runs = [_suite_s() for _ in range(a.repeat)]
    b, s = min(base), min(runs)
    print(f"tests run offline          {len(offline)} (of {len(suite.tests)}; can_* need the bus)")
    per = b / len(offline) * 1e3
    print(f"baseline: the drive x {len(offline):2d}   {b:6.2f} s  ({per:.0f} ms a run)")
    print(f"mwm-test --offline (suite) {s:6.2f} s  ({s / len(offline) * 1e3:.0f} ms a test)")
    print(f"ratio suite / baseline     {s / b:6.2f}")


if __name__ == "__main__":
    main_bench()
