"""The benchmark script runs (a short run; the figures themselves are not asserted)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_controller.py"


def test_benchmark_runs() -> None:
    r = subprocess.run(
        [sys.executable, str(BENCH), "--calls", "2000"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    assert "p99" in r.stdout and "share of the 10 ms period" in r.stdout
