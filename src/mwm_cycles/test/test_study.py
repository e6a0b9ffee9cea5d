"""Sweeps on the local process pool and on a Dask cluster (a LocalCluster started here), and the
optimiser with a small budget."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from mwm_cycles.cycles.cli import main as cli_main
from mwm_cycles.cycles.runner import MachineConfig, parameter_value, split_overrides
from mwm_cycles.cycles.scenario import load_scenario
from mwm_cycles.cycles.study import objective, parse_bounds, parse_grid, sweep

GRID = {"optimal.n_ps_rpm": [1100.0, 1400.0, 1800.0]}


def test_parse_specs() -> None:
    assert parse_grid("optimal.n_ps_rpm=1000:1200:3") == ("optimal.n_ps_rpm", [1000, 1100, 1200])
    assert parse_grid("body.mass_kg=7000,7500") == ("body.mass_kg", [7000.0, 7500.0])
    assert parse_bounds("optimal.n_ps_rpm=900:2000") == ("optimal.n_ps_rpm", (900.0, 2000.0))
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        parse_grid("nope=1:2:3")
    with pytest.raises(ValueError, match="START:STOP:COUNT"):
        parse_grid("optimal.n_ps_rpm=1:2")
    with pytest.raises(ValueError, match="LO < HI"):
        parse_bounds("optimal.n_ps_rpm=5:1")


def test_parameters_of_plant_and_controller() -> None:
    plant, ctl = split_overrides(
        {"optimal.n_ps_rpm": 1200, "engine.max_power_kw": 80, "plant.body.mass_kg": 7100}
    )
    assert ctl == {"optimal.n_ps_rpm": 1200.0}
    assert plant == {"engine.max_power_kw": 80.0, "body.mass_kg": 7100.0}
    cfg = MachineConfig().with_overrides({"optimal.n_ps_rpm": 1300, "body.mass_kg": 7200})
    assert parameter_value("optimal.n_ps_rpm", cfg) == 1300.0
    assert parameter_value("body.mass_kg", cfg) == 7200.0
    assert parameter_value("normal.n_ps_rpm") == 1600.0
    # resolved: no files needed any more, same machine
    r = cfg.resolved()
    assert r.param_files == () and r.plant_params() == cfg.plant_params()
    assert r.controller_params() == cfg.controller_params()


def test_sweep_on_the_process_pool_and_on_dask() -> None:
    sc = load_scenario("kick_down")
    local = sweep([sc], GRID, "optimal", workers=2)
    assert [r["optimal.n_ps_rpm"] for r in local.rows] == GRID["optimal.n_ps_rpm"]
    assert all(r["completed"] for r in local.rows)
    fuels = [r["fuel_l"] for r in local.rows]
    assert len(set(fuels)) == 3  # the parameter reaches the controller
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        remote = sweep([sc], GRID, "optimal", cluster=cluster.scheduler_address)
    assert "Dask" in remote.workers
    for a, b in zip(local.rows, remote.rows, strict=True):
        assert (a["fuel_l"], a["cycle_time_s"]) == (b["fuel_l"], b["cycle_time_s"])


def test_objective() -> None:
    ok = {"completed": True, "fuel_l": 0.1, "cycle_time_s": 60.0}
    assert objective(ok, 61.0) == 0.1
    assert objective(ok, 59.0) > 0.2  # any violation is worse than any feasible fuel
    assert objective({"completed": False}, 100.0) >= 1e3


def test_optimize_small_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`mwm-sim optimize` (in process) with a budget too small to converge in: the best is
    within the bounds and never worse than the defaults, and the report says that the optimizer
    stopped at its generation limit rather than presenting an optimum."""
    assert cli_main(["optimize", "mode_b", "--budget", "3"]) == 2  # below one population
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mwm-sim: --budget 3: at least 5 (scipy's smallest population)"]
    args = ["optimize", "mode_b", "--param", "optimal.n_ps_rpm=1000:1600", "--budget", "10"]
    assert cli_main([*args, "--max-time", "70", "--workers", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    d = json.loads((tmp_path / "optimize.json").read_text())
    assert 1000.0 <= d["best"]["optimal.n_ps_rpm"] <= 1600.0
    best, base = d["best_run"], d["baseline_run"]
    assert best["completed"] and best["cycle_time_s"] <= 70.0
    # the defaults (n_ps 1100) are in the first population: the best is never worse
    assert best["fuel_l"] <= base["fuel_l"] + 1e-12
    assert math.isfinite(d["fuel_saving_pct"])
    # one parameter: scipy's smallest population, 5 members; a budget of 10 runs allows the
    # first population and 1 generation, 10 runs (an earlier version ran 24 for a budget of 6)
    assert (d["converged"], d["generations"], d["evaluations"]) == (False, 1, 10)
    assert d["message"] == "Maximum number of iterations has been exceeded."
    assert out[-1] == (
        "  optimizer: differential evolution, 1 generation: NOT converged (Maximum number of "
        "iterations has been exceeded.): the best found, not an optimum; raise --budget"
    )
