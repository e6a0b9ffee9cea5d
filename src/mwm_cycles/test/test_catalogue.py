"""The shipped catalogue offline: every scenario in both drive modes completes, stops at its
marks, is reproducible run to run, and shows the thesis' qualitative findings that our model
reproduces (README "Our numbers beside the thesis'" says where it does not, and why).

The catalogue runs in both modes on a local process pool (about 25 s wall on two cores), and
again each scenario in one of the modes (alternating: every scenario and both modes are
repeated once) to check that a run is reproducible; the runs are shared by the tests of this
module.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from mwm_cycles.cycles.catalogue import CATALOGUE, MODES
from mwm_cycles.cycles.runner import MachineConfig
from mwm_cycles.cycles.scenario import load_scenario
from mwm_cycles.cycles.study import Job, executor, run_jobs

Runs = dict[tuple[str, str], dict[str, Any]]


@pytest.fixture(scope="module")
def runs() -> Iterator[tuple[Runs, Runs]]:
    cfg = MachineConfig().resolved()
    scenarios = {n: load_scenario(n) for n in CATALOGUE}
    # the longest runs first, so that two workers finish together
    order = sorted(
        ((n, m) for n in CATALOGUE for m in MODES),
        key=lambda nm: -(scenarios[nm[0]].route_length_m + 10 * (nm[1] == "optimal")),
    )
    jobs = [Job(scenarios[n], m, cfg, detail=True) for n, m in order]
    again = [
        Job(scenarios[n], m, cfg, detail=True)
        for n, m in order
        if MODES.index(m) == CATALOGUE.index(n) % len(MODES)
    ]
    with executor(workers=2) as ex:
        first = run_jobs(ex, jobs)
        second = run_jobs(ex, again)
    yield (
        {(r["scenario"], r["drive_mode"]): r for r in first},
        {(r["scenario"], r["drive_mode"]): r for r in second},
    )


def s(runs: tuple[Runs, Runs], name: str, mode: str) -> dict[str, Any]:
    summary: dict[str, Any] = runs[0][(name, mode)]["summary"]
    return summary


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", CATALOGUE)
def test_runs_in_both_modes_and_reproducible(runs: tuple[Runs, Runs], name: str, mode: str) -> None:
    a = runs[0][(name, mode)]
    assert a["status"] == "completed", a["status"]
    assert a["summary"]["drive_mode"] == mode
    b = runs[1].get((name, mode))
    if b is not None:  # repeated: the whole time series, bit for bit, and the summary
        assert a["digest"] == b["digest"]
        sa = {k: v for k, v in a["summary"].items() if k != "wall_time_s"}
        sb = {k: v for k, v in b["summary"].items() if k != "wall_time_s"}
        assert sa == sb
    assert a["summary"]["max_stop_error_m"] <= 0.5
    assert a["summary"]["min_engine_speed_rpm"] > 650.0  # never near a stall


def test_stops_at_every_mark(runs: tuple[Runs, Runs]) -> None:
    for mode in MODES:
        stops = s(runs, "mode_b", mode)["stops"]
        assert [st["mark_m"] for st in stops] == [15.0, 30.0, 45.0, 60.0]
        assert all(abs(st["error_m"]) <= 0.5 for st in stops)
        for rpm in (1500, 1800, 2000, 2200):
            (stop,) = s(runs, f"mode_a_{rpm}", mode)["stops"]
            assert stop["mark_m"] == 500.0 and abs(stop["error_m"]) <= 0.5


def test_mode_b_optimal_saves_fuel_and_time(runs: tuple[Runs, Runs]) -> None:
    """Table 6.2: optimal -22.5 % fuel, -11.4 % time. Ours: both lower as well."""
    n, o = s(runs, "mode_b", "normal"), s(runs, "mode_b", "optimal")
    assert o["fuel_l"] < 0.95 * n["fuel_l"]
    assert o["cycle_time_s"] < 0.95 * n["cycle_time_s"]
    # cycle time close to the thesis' (70 s / 62 s): within 20 %
    assert n["cycle_time_s"] == pytest.approx(70.0, rel=0.2)
    assert o["cycle_time_s"] == pytest.approx(62.0, rel=0.2)


def test_mode_a_normal_faster_with_engine_speed(runs: tuple[Runs, Runs]) -> None:
    """Table 6.1, normal mode: range time falls with the demanded engine speed, and so does the
    fuel from 1500 to 2000 rpm."""
    t = [s(runs, f"mode_a_{r}", "normal")["cycle_time_s"] for r in (1500, 1800, 2000, 2200)]
    f = [s(runs, f"mode_a_{r}", "normal")["fuel_l"] for r in (1500, 1800, 2000, 2200)]
    assert t[0] > t[1] > t[2] > t[3]
    assert f[0] > f[1] > f[2]
    # the thesis' 1800 rpm range time (150.3 s) is matched within 10 %
    assert t[1] == pytest.approx(150.3, rel=0.1)


def test_mode_a_1500_optimal_worse_than_normal(runs: tuple[Runs, Runs]) -> None:
    """Table 6.1, 1500 rpm: the optimal mode uses more fuel (+16.4 %) and is slower (+41.9 %)."""
    n, o = s(runs, "mode_a_1500", "normal"), s(runs, "mode_a_1500", "optimal")
    assert o["fuel_l"] > n["fuel_l"] and o["cycle_time_s"] > n["cycle_time_s"]


def test_mode_a_optimal_better_from_1800_rpm(runs: tuple[Runs, Runs]) -> None:
    """Table 6.1, 1800-2200 rpm: the optimal mode (automatic upshift from 1500 rpm with the motor
    at 0.75 or less) is faster and uses less fuel than the normal mode (thesis: -5.4 ... -13.7 %
    fuel, -16.4 ... -26.4 % time). At 1500 rpm it stays in first gear (motor above 0.75)."""
    assert s(runs, "mode_a_1500", "optimal")["time_in_gear_s"]["2"] == 0.0
    for rpm in (1800, 2000, 2200):
        o = s(runs, f"mode_a_{rpm}", "optimal")
        n = s(runs, f"mode_a_{rpm}", "normal")
        assert o["time_in_gear_s"]["2"] > 0.7 * o["cycle_time_s"]
        assert n["time_in_gear_s"]["2"] > 0.8 * n["cycle_time_s"]
        assert o["cycle_time_s"] < n["cycle_time_s"]
        assert o["fuel_l"] < n["fuel_l"]


def test_kick_down_does_not_reach_maximum_speed(runs: tuple[Runs, Runs]) -> None:
    """6.1: the proportional governor keeps the engine below n_max (2400 rpm) under load."""
    for mode in MODES:
        k = s(runs, "kick_down", mode)
        assert 2200.0 < k["max_engine_speed_rpm"] < 2400.0
        assert k["time_in_gear_s"]["2"] == 0.0


def test_max_speed_shifts_to_second_gear(runs: tuple[Runs, Runs]) -> None:
    """6.3: after the first gear's maximum the machine shifts up and goes faster."""
    first_gear_max = s(runs, "kick_down", "normal")["max_speed_m_s"]
    for mode in MODES:
        m = s(runs, "max_speed", mode)
        assert m["time_in_gear_s"]["2"] > 20.0
        assert m["max_speed_m_s"] > 2.5 * first_gear_max


def test_tinker_forward_and_reverse(runs: tuple[Runs, Runs]) -> None:
    for mode in MODES:
        phases = s(runs, "tinker_fwd_rev", mode)["phases"]
        fwd, rev = phases[1], phases[2]
        assert fwd["direction"] == "forward" and rev["direction"] == "reverse"
        assert fwd["distance_m"] > 10.0 and rev["distance_m"] > 10.0
        assert rev["max_speed_m_s"] == pytest.approx(fwd["max_speed_m_s"], rel=0.05)
