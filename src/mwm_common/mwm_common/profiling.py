"""A node process's profile on request: ``MWM_PROFILE_DIR=DIR`` (no ROS here).

With the variable set, `mwm_common.start` runs a node (imports, build, spin: the whole process)
under :mod:`cProfile` and writes, when it ends:

- ``DIR/<executable>-<pid>.prof``: the profile (``python -m pstats``, snakeviz);
- ``DIR/<executable>-<pid>.json``: ``{"name", "pid", "user_s", "system_s", "wall_s"}``, the CPU
  seconds of the process (``resource.getrusage``) and its wall time from the start of `main`.

The benchmark ``src/mwm_bringup/benchmarks/bench_lockstep.py --profile`` reads them. Without
the variable nothing changes (no profiler, no files).
"""

from __future__ import annotations

import json
import os
import resource
import time
from collections.abc import Callable
from pathlib import Path

ENV = "MWM_PROFILE_DIR"


def profile_dir() -> Path | None:
    """The folder of ``MWM_PROFILE_DIR``, None when it is not set (or empty)."""
    value = os.environ.get(ENV, "")
    return Path(value) if value else None


def run_profiled(name: str, fn: Callable[[], int]) -> int:
    """``fn()`` under cProfile when ``MWM_PROFILE_DIR`` is set (files above), else just ``fn()``."""
    folder = profile_dir()
    if folder is None:
        return fn()
    import cProfile

    t0 = time.monotonic()
    prof = cProfile.Profile()
    try:
        return prof.runcall(fn)
    finally:
        folder.mkdir(parents=True, exist_ok=True)
        stem = folder / f"{name}-{os.getpid()}"
        prof.dump_stats(f"{stem}.prof")
        ru = resource.getrusage(resource.RUSAGE_SELF)
        info = {
            "name": name,
            "pid": os.getpid(),
            "user_s": ru.ru_utime,
            "system_s": ru.ru_stime,
            "wall_s": time.monotonic() - t0,
        }
        Path(f"{stem}.json").write_text(json.dumps(info) + "\n", encoding="utf-8")
