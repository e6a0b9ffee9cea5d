"""`mwm-sim` end to end (in process): run writes pandas-readable series, summary and plots;
--json prints one object; compare lays out Tables 6.1/6.2; bad files exit 2 naming the line."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from mwm_cycles.cycles.cli import compare_table, main


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "mode_b" in out and "[Table 6.2]" in out and "kick_down" in out


def test_run_json_files_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "kd"
    code = main(["run", "kick_down", "--drive-mode", "optimal", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)  # stdout is exactly one JSON object
    assert summary["scenario"] == "kick_down" and summary["drive_mode"] == "optimal"
    for key in ("fuel_l", "cycle_time_s", "distance_m", "energy_kj", "time_in_gear_s"):
        assert key in summary
    df = pd.read_csv(out / "timeseries.csv")
    assert {"t", "engine_speed", "energy_fuel_energy", "op_joystick", "env_payload_mass"} <= set(
        df.columns
    )
    assert len(df) > 1000 and df["fuel_used"].is_monotonic_increasing
    assert json.loads((out / "summary.json").read_text())["fuel_l"] == summary["fuel_l"]
    for png in ("time.png", "path.png"):
        assert (out / "plots" / png).read_bytes()[:4] == b"\x89PNG"


def test_run_with_parameters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    params = tmp_path / "heavy.yaml"
    params.write_text("plant_node:\n  ros__parameters:\n    body:\n      mass_kg: 9000.0\n")
    base = ["run", "kick_down", "--json", "--no-plots", "--out", str(tmp_path / "a")]
    assert main(base) == 0
    light = json.loads(capsys.readouterr().out)
    assert main([*base, "--params", str(params), "--param", "normal.n_ps_rpm=1500"]) == 0
    heavy = json.loads(capsys.readouterr().out)
    assert heavy["distance_m"] != light["distance_m"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "plant_node:\n  ros__parameters:\n    engine:\n      max_powr_kw: 80.0\n",
            "unknown parameter 'engine.max_powr_kw' (did you mean 'engine.max_power_kw'?)",
        ),
        (
            "controller_node:\n  ros__parameters:\n    optimal:\n      n_ps_rpmx: 1200.0\n",
            "unknown parameter 'optimal.n_ps_rpmx'",
        ),
    ],
)
def test_unknown_key_in_a_parameter_file_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    """mwm-sim refuses a misspelt key in a plant or controller file (exit 2, one line)."""
    params = tmp_path / "p.yaml"
    params.write_text(text)
    assert (
        main(["run", "kick_down", "--no-plots", "--out", str(tmp_path), "--params", str(params)])
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{params}: {expected}" in err[0], err


def test_bad_scenario_exits_2_with_the_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("segments:\n  - length_m: 10\n    engine_speed_rpm: 1500\n    gear: 3\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:4: 'gear' = '3' is not one of" in err


def test_compare_layout(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["compare", "kick_down", "--out", str(tmp_path), "--workers", "2"]) == 0
    cap = capsys.readouterr()
    out = cap.out
    assert "NORMAL DRIVE MODE" in out and "OPTIMAL vs NORMAL DRIVE MODE" in out
    assert (tmp_path / "compare.json").is_file()
    # progress on stderr: what runs, then one line per finished run with the time so far
    err = cap.err.splitlines()
    assert err[0] == "  2 runs (1 scenario x 2 drive modes)"
    assert [ln.split(" (")[0] for ln in err[1:]] == ["  runs done: 1/2", "  runs done: 2/2"]
    assert all(ln.endswith(" s)") for ln in err[1:])
    fake = [
        {
            "scenario": f"mode_a_{rpm}",
            "label": str(rpm),
            "table": "6.1",
            "normal": {"fuel_l": 0.2, "cycle_time_s": 100.0, "completed": True, "status": "ok"},
            "optimal": {"fuel_l": 0.1, "cycle_time_s": 50.0, "completed": True, "status": "ok"},
            "thesis_normal": {"fuel_l": 0.1322, "time_s": 150.3},
            "thesis_optimal": {"fuel_l": 0.1141, "time_s": 110.6},
        }
        for rpm in (1500, 1800)
    ]
    table = compare_table(fake)
    assert table.splitlines()[0].startswith("Table 6.1")
    assert "0.2000 | 0.1322" in table and "100.0 | 150.3" in table
    assert "-50.0 | -13.7" in table and "-50.0 | -26.4" in table
    # the bars of a column one above the other, whatever the widths of the numbers
    fake[1]["normal"]["cycle_time_s"] = 1000.0
    rows = [ln for ln in compare_table(fake).splitlines() if ln[:4] in ("1500", "1800")]
    bars = {tuple(i for i, c in enumerate(ln) if c == "|") for ln in rows}
    assert len(rows) == 6 and len(bars) == 1, rows


def test_optimizer_status_says_converged_or_not() -> None:
    """The optimize report's last line: scipy's message and whether it is an optimum (the
    not-converged case runs for real in test_study.py)."""
    from mwm_cycles.cycles.cli import optimizer_status
    from mwm_cycles.cycles.study import OptimizeResult

    res = OptimizeResult(
        ["optimal.n_ps_rpm"],
        {},
        {},
        {},
        60.0,
        [],
        1.0,
        "Optimization terminated successfully.",
        converged=True,
        generations=5,
    )
    assert optimizer_status(res) == (
        "  optimizer: differential evolution, 5 generations: converged "
        "(Optimization terminated successfully.)"
    )
    res.converged, res.message = False, "Maximum number of iterations has been exceeded."
    assert optimizer_status(res) == (
        "  optimizer: differential evolution, 5 generations: NOT converged (Maximum number of "
        "iterations has been exceeded.): the best found, not an optimum; raise --budget"
    )
