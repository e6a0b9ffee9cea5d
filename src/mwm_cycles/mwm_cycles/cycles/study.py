"""Parameter studies: grid sweeps and optimisation of the control characteristics.

Every evaluation is one offline run (:func:`run_job`), a plain function of picklable data, so
the same study runs on any ``concurrent.futures.Executor``:

* by default a local :class:`~concurrent.futures.ProcessPoolExecutor` (one process per core);
* with a cluster address, an existing Dask cluster through its standard executor interface
  (``distributed.Client(address).get_executor()``).

The machine is resolved before submission (:meth:`MachineConfig.resolved`: every plant and
controller value travels with the job), and so is the scenario (the parsed object): the workers
need the packages, not the files.

* :func:`sweep`: the cartesian grid of one or more parameters (``KEY=START:STOP:COUNT`` or
  ``KEY=V1,V2,...``) over one or more scenarios; a table of the metrics per point.
* :func:`optimize`: scipy's differential evolution (its ``workers`` argument takes the
  executor's ``map``) minimising fuel with a cycle-time limit as a penalty; bounds per
  parameter (``KEY=LO:HI``); failed runs (engine stall, time limit) are infeasible.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from .runner import MachineConfig, parameter_value, run_scenario, split_overrides
from .scenario import Scenario

METRICS = (
    "fuel_l",
    "cycle_time_s",
    "distance_m",
    "mean_speed_m_s",
    "max_stop_error_m",
    "max_pressure_bar",
    "gear_shifts",
)

# what `mwm-sim optimize` tunes by default: the optimal mode's regulation line (Figure 5.5)
DEFAULT_OPTIMIZE_BOUNDS: dict[str, tuple[float, float]] = {
    "optimal.n_ps_rpm": (900.0, 2000.0),
    "optimal.n_motor_end_rpm": (2100.0, 2400.0),
}


@dataclass(frozen=True)
class Job:
    """One evaluation: a scenario in a drive mode on a machine with some parameters changed."""

    scenario: Scenario
    drive_mode: str
    config: MachineConfig
    point: tuple[tuple[str, float], ...] = ()
    tag: int = 0
    detail: bool = False  # also return the whole summary and a digest of the time series


def run_job(job: Job) -> dict[str, Any]:
    """Run one job (in a worker); the metrics plus the point, status and wall time."""
    cfg = job.config.with_overrides(dict(job.point))
    try:
        res = run_scenario(job.scenario, job.drive_mode, cfg, record=True)
        s = res.summary
        row: dict[str, Any] = {k: s.get(k, math.nan) for k in METRICS}
        row.update(status=s["status"], completed=s["completed"], wall_time_s=res.wall_s)
        if job.detail:
            row["summary"] = s
            row["digest"] = series_digest(res.columns)
    except ValueError as exc:  # e.g. a parameter combination the validation refuses
        row = {k: math.nan for k in METRICS}
        row.update(status=f"failed: {exc}", completed=False, wall_time_s=0.0)
    row.update(dict(job.point))
    row.update(scenario=job.scenario.name, drive_mode=job.drive_mode, tag=job.tag)
    return row


def series_digest(columns: Mapping[str, Sequence[Any]]) -> str:
    """SHA-256 over every recorded column (names, values): equal digests = equal runs."""
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for k, col in columns.items():
        h.update(k.encode())
        if col and isinstance(col[0], str):
            h.update("\n".join(col).encode())
        else:
            h.update(np.asarray(col, dtype=float).tobytes())
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------------------------


@contextlib.contextmanager
def executor(cluster: str | None = None, workers: int | None = None) -> Iterator[Executor]:
    """A process pool (``workers``, default the CPU count), or with ``cluster`` an executor on
    an existing Dask cluster (scheduler address, e.g. ``tcp://127.0.0.1:8786``)."""
    if cluster:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - distributed is in requirements.txt
            raise RuntimeError("--cluster needs the 'distributed' package (Dask)") from exc
        client = Client(cluster)
        try:
            yield client.get_executor()
        finally:
            client.close()
    else:
        import multiprocessing

        n = workers or os.cpu_count() or 1
        with ProcessPoolExecutor(
            max_workers=n, mp_context=multiprocessing.get_context("spawn")
        ) as ex:
            yield ex


def run_jobs(
    ex: Executor, jobs: Sequence[Job], progress: Callable[[int, int], None] | None = None
) -> list[dict[str, Any]]:
    """Submit all jobs, collect the rows in job order."""
    futures: dict[Future[dict[str, Any]], int] = {
        ex.submit(run_job, j): i for i, j in enumerate(jobs)
    }
    out: list[dict[str, Any] | None] = [None] * len(jobs)
    for done, fut in enumerate(as_completed(futures), 1):
        out[futures[fut]] = fut.result()
        if progress is not None:
            progress(done, len(jobs))
    return [r for r in out if r is not None]


# ---------------------------------------------------------------------------------------------
# sweeps
# ---------------------------------------------------------------------------------------------


def parse_grid(spec: str) -> tuple[str, list[float]]:
    """``KEY=START:STOP:COUNT`` (inclusive, evenly spaced) or ``KEY=V1,V2,...``."""
    if "=" not in spec:
        raise ValueError(f"--param needs KEY=START:STOP:COUNT or KEY=V1,V2,..., got {spec!r}")
    key, rhs = (s.strip() for s in spec.split("=", 1))
    split_overrides({key: 0.0})  # unknown keys fail here, before anything runs
    try:
        if ":" in rhs:
            parts = rhs.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1:
                raise ValueError
            values = [a + (b - a) * i / (n - 1) for i in range(n)] if n > 1 else [a]
        else:
            values = [float(v) for v in rhs.split(",") if v.strip()]
    except ValueError:
        raise ValueError(
            f"--param {key}: cannot read {rhs!r} (START:STOP:COUNT or V1,V2,...)"
        ) from None
    if not values:
        raise ValueError(f"--param {key}: no values")
    return key, values


def parse_bounds(spec: str) -> tuple[str, tuple[float, float]]:
    """``KEY=LO:HI`` for :func:`optimize`."""
    key, _, rhs = spec.partition("=")
    key = key.strip()
    split_overrides({key: 0.0})
    try:
        lo, hi = (float(v) for v in rhs.split(":"))
    except ValueError:
        raise ValueError(f"--param {key}: bounds must be LO:HI, got {rhs!r}") from None
    if not lo < hi:
        raise ValueError(f"--param {key}: needs LO < HI")
    return key, (lo, hi)


@dataclass
class SweepResult:
    keys: list[str]
    rows: list[dict[str, Any]]
    wall_s: float
    workers: str

    def frame(self) -> Any:
        import pandas as pd

        return pd.DataFrame(self.rows)


def sweep(
    scenarios: Sequence[Scenario],
    grid: Mapping[str, Sequence[float]],
    drive_mode: str | None = None,
    config: MachineConfig | None = None,
    *,
    cluster: str | None = None,
    workers: int | None = None,
    ex: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Run every grid point on every scenario; one row per (point, scenario)."""
    t0 = time.perf_counter()
    cfg = (config or MachineConfig()).resolved()
    keys = list(grid)
    points = list(itertools.product(*(grid[k] for k in keys)))
    jobs = [
        Job(sc, drive_mode or sc.drive_mode, cfg, tuple(zip(keys, map(float, p), strict=True)), i)
        for i, p in enumerate(points)
        for sc in scenarios
    ]
    where = f"Dask cluster {cluster}" if cluster else f"{workers or os.cpu_count()} local processes"
    if ex is not None:
        rows = run_jobs(ex, jobs, progress)
    else:
        with executor(cluster, workers) as pool:
            rows = run_jobs(pool, jobs, progress)
    return SweepResult(keys, rows, time.perf_counter() - t0, where)


# ---------------------------------------------------------------------------------------------
# optimisation
# ---------------------------------------------------------------------------------------------


@dataclass
class OptimizeResult:
    keys: list[str]
    best: dict[str, float]
    best_row: dict[str, Any]
    baseline: dict[str, Any]
    time_limit_s: float
    evaluations: list[dict[str, Any]]
    wall_s: float
    message: str
    """The optimizer's own words on how it ended (scipy's ``OptimizeResult.message``)."""
    converged: bool = False
    """True when the population converged (scipy's ``success``); False when it stopped at the
    budget's number of generations ("Maximum number of iterations has been exceeded.")."""
    generations: int = 0
    """Generations of differential evolution run (scipy's ``nit``)."""

    def as_dict(self) -> dict[str, Any]:
        return {
            "parameters": self.keys,
            "best": self.best,
            "best_run": self.best_row,
            "baseline_run": self.baseline,
            "time_limit_s": self.time_limit_s,
            "evaluations": len(self.evaluations),
            "fuel_saving_pct": (
                100.0
                * (self.best_row["fuel_l"] - self.baseline["fuel_l"])
                / self.baseline["fuel_l"]
                if self.baseline.get("fuel_l")
                else math.nan
            ),
            "wall_time_s": self.wall_s,
            "message": self.message,
            "converged": self.converged,
            "generations": self.generations,
        }


PENALTY_L_PER_S = 0.01  # fuel-equivalent penalty per second over the time limit [l/s]
VIOLATION_STEP_L = 0.1  # fixed penalty of any violation of the time limit [l]
INFEASIBLE = 1.0e3  # objective of a failed run


def objective(row: Mapping[str, Any], time_limit_s: float) -> float:
    """Fuel [l], plus a steep penalty per second over the limit; failed runs are infeasible."""
    if not row.get("completed"):
        return INFEASIBLE
    over = max(float(row["cycle_time_s"]) - time_limit_s, 0.0)
    # any violation costs more than the fuel differences between feasible points (~0.1 l)
    step = VIOLATION_STEP_L if over > 0.0 else 0.0
    return float(row["fuel_l"]) + PENALTY_L_PER_S * over + step


class _Evaluator:
    """Vector -> objective with a cache; runs batches of vectors on the executor (the
    ``workers`` map of differential evolution)."""

    def __init__(
        self,
        scenario: Scenario,
        drive_mode: str,
        cfg: MachineConfig,
        keys: list[str],
        time_limit_s: float,
        ex: Executor,
        progress: Callable[[int, int], None] | None,
    ) -> None:
        self.scenario, self.drive_mode, self.cfg = scenario, drive_mode, cfg
        self.keys, self.time_limit_s, self.ex = keys, time_limit_s, ex
        self.cache: dict[tuple[float, ...], dict[str, Any]] = {}
        self.evaluations: list[dict[str, Any]] = []
        self.progress = progress

    def key(self, x: Sequence[float]) -> tuple[float, ...]:
        return tuple(round(float(v), 3) for v in x)

    def rows(self, xs: Sequence[Sequence[float]]) -> list[dict[str, Any]]:
        todo = [k for k in dict.fromkeys(self.key(x) for x in xs) if k not in self.cache]
        jobs = [
            Job(self.scenario, self.drive_mode, self.cfg, tuple(zip(self.keys, k, strict=True)))
            for k in todo
        ]
        for k, row in zip(todo, run_jobs(self.ex, jobs), strict=True):
            row["objective"] = objective(row, self.time_limit_s)
            self.cache[k] = row
            self.evaluations.append(row)
        if self.progress is not None:
            self.progress(len(self.evaluations), 0)
        return [self.cache[self.key(x)] for x in xs]

    def map(self, fn: Callable[[Any], float], xs: Sequence[Any]) -> list[float]:
        # differential evolution calls workers(func, population); we ignore func (it is
        # self.__call__) and evaluate the whole population in parallel
        del fn
        return [float(r["objective"]) for r in self.rows(list(xs))]

    def __call__(self, x: Sequence[float]) -> float:
        return float(self.rows([x])[0]["objective"])


def optimize(
    scenario: Scenario,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    *,
    drive_mode: str = "optimal",
    time_limit_s: float | None = None,
    budget: int = 60,
    seed: int = 1,
    config: MachineConfig | None = None,
    cluster: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> OptimizeResult:
    """Tune parameters (default: the optimal mode's regulation line) to minimise the fuel of
    ``scenario`` with its cycle time at most ``time_limit_s`` (default: the time of the normal
    mode with the default machine). ``budget``: how many runs at most, besides the baselines
    (at least one population: 5 runs or more)."""
    import numpy as np
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    bounds = dict(bounds or DEFAULT_OPTIMIZE_BOUNDS)
    keys = list(bounds)
    cfg = (config or MachineConfig()).resolved()
    with executor(cluster, workers) as ex:
        base_jobs = [Job(scenario, drive_mode, cfg)]
        if time_limit_s is None:
            base_jobs.append(Job(scenario, "normal", cfg))
        base = run_jobs(ex, base_jobs)
        baseline = base[0]
        limit = float(time_limit_s) if time_limit_s is not None else float(base[1]["cycle_time_s"])
        if not math.isfinite(limit):
            raise RuntimeError("the normal-mode baseline did not complete: give --max-time")
        ev = _Evaluator(scenario, drive_mode, cfg, keys, limit, ex, progress)
        ndim = len(keys)
        popsize = max(2, min(8, budget // (3 * ndim) or 2))
        # scipy's population: popsize * ndim members, at least 5; a Sobol start rounds it up to
        # a power of two, so Sobol only when it is one. Runs = members * (1 + generations).
        members = max(5, popsize * ndim)
        sobol = members & (members - 1) == 0
        maxiter = max(0, budget // members - 1)
        x0 = np.array([parameter_value(k, cfg) for k in keys])
        lo = np.array([bounds[k][0] for k in keys])
        hi = np.array([bounds[k][1] for k in keys])
        res = differential_evolution(
            ev,
            list(zip(lo, hi, strict=True)),
            popsize=popsize,
            maxiter=maxiter,
            seed=seed,
            polish=False,
            init="sobol" if sobol else "latinhypercube",
            x0=np.clip(x0, lo, hi),
            workers=ev.map,
            updating="deferred",
            tol=1e-4,
        )
    feasible = [r for r in ev.evaluations if r["objective"] < INFEASIBLE]
    best_row = min(feasible or ev.evaluations, key=lambda r: r["objective"])
    best = {k: float(best_row[k]) for k in keys}
    return OptimizeResult(
        keys,
        best,
        best_row,
        baseline,
        limit,
        ev.evaluations,
        time.perf_counter() - t0,
        str(res.message),
        bool(res.success),
        int(res.nit),
    )
