#!/usr/bin/env python3
"""The health verdict on a quiet and on a loaded machine, in one run.

    python src/mwm_bringup/benchmarks/bench_health.py [--seconds 15] [--burners N]

Runs ``mwm-graph --real-time --scenario none --duration S`` twice: first as it is (the
baseline), then with N processes burning CPU (default: 8 per core). Prints each run's verdict
line, its exit code and the figures of mwm_bringup.health (overruns, messages lost, watchdog
timeouts, real-time factor) side by side. A loaded machine must be reported degraded with its
reasons (exit code 3); the baseline shows what the machine gives without extra load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

BURN = "import time\nwhile True:\n    pass\n"


def run(seconds: float, domain: int) -> tuple[int, dict[str, object], str]:
    with tempfile.TemporaryDirectory() as d:
        summary = Path(d) / "s.json"
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
        args = [sys.executable, "-m", "mwm_bringup.run", "--real-time", "--scenario", "none"]
        args += ["--duration", str(seconds), "--summary-file", str(summary)]
        p = subprocess.run(args, env=env, capture_output=True, text=True, timeout=seconds + 120)
        line = next((ln for ln in p.stdout.splitlines() if "health" in ln), p.stderr[-300:])
        health = json.loads(summary.read_text())["health"] if summary.exists() else {}
        return p.returncode, health, line


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--burners", type=int, default=8 * (os.cpu_count() or 1))
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "91")))
    a = ap.parse_args()
    results = {"baseline": run(a.seconds, a.domain)}
    burners = [subprocess.Popen([sys.executable, "-c", BURN]) for _ in range(a.burners)]
    try:
        results[f"{a.burners} CPU burners"] = run(a.seconds, a.domain)
    finally:
        for b in burners:
            b.kill()
            b.wait()
    keys = ("overruns", "messages_lost", "watchdog_timeouts", "real_time_factor")
    print(f"{'run':16s} {'exit':>4s} {'states':>7s} " + " ".join(f"{k:>18s}" for k in keys))
    for name, (code, h, _line) in results.items():
        crit = h.get("criteria", {})
        vals = " ".join(f"{crit.get(k, {}).get('value')!s:>18s}" for k in keys)  # type: ignore[union-attr]
        print(f"{name:16s} {code:4d} {h.get('states', '-')!s:>7s} {vals}")
    for name, (_code, _h, line) in results.items():
        print(f"{name}: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
