"""The main job's explanation of its figures (`python -m mwm_cycles.cycles.explain`): the
numbers it prints from hand-made summaries, and its errors. That the READMEs show what it
prints for the shipped Mode B is checked by tests/test_generated_docs.py (block 'main job
explanation', ros2_ws/gen_docs.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from mwm_cycles.cycles.explain import explain, main


def summary(mode: str, fuel: float, time_s: float, driving: float) -> dict[str, Any]:
    return {
        "scenario": "mode_b",
        "drive_mode": mode,
        "fuel_l": fuel,
        "cycle_time_s": time_s,
        "distance_m": 60.0,
        "max_engine_speed_rpm": 1980.0,
        "fuel_at_min_bsfc_l": 0.04,
        "energy_kj": {"engine_work": 570.0},
        "thesis": {"fuel_l": 0.035, "cycle_time_s": 70.0},
        "fuel_split": {"engine_no_load_l": 0.03, "hst_drag_l": 0.01, "work_l": 0.03},
        "time_split": {
            "driving_s": driving,
            "final_approach_s": 14.0,
            "dwell_s": 6.0,
            "standstill_s": time_s - driving - 20.0,
            "marks": 4,
            "approach_distance_m": 1.2,
            "approach_speed_m_s": 0.35,
        },
    }


def test_the_numbers_it_prints() -> None:
    n = summary("normal", 0.07, 65.0, 42.0)
    o = summary("optimal", 0.063, 59.0, 36.0)
    o["fuel_split"] = {"engine_no_load_l": 0.024, "hst_drag_l": 0.008, "work_l": 0.031}
    text = "\n".join(explain([n, o]))
    assert "normal       0.0700     65.00     60.00  0.0350 l / 70.0 s" in text
    # -10 % fuel, 6 s of 65 s = -9.2 % time
    assert "optimal vs normal: fuel -10.0 %, time -9.2 %" in text
    assert "0.0700 l = 2.00 x the thesis' 0.0350 l" in text
    # 0.03 / 0.07 = 43 %, 0.01 / 0.07 = 14 %
    assert "0.0300 l  43 %" in text and "0.0100 l  14 %" in text
    assert "no load at 2000 rpm" in text  # at the highest engine speed, to 100 rpm
    # 0.024 / 0.03 - 1 = -20 %, 0.008 / 0.01 - 1 = -20 %, 0.031 / 0.03 - 1 = +3.3 %
    assert "by part: engine no-load -20.0 %, HST drag -20.0 %, work +3.3 %" in text
    # the fixed part 23 s in both; the optimal mode's 6 s are 6/42 = -14.3 % of the driving
    assert "approach, dwell and standing: 23.0 s (normal), 23.0 s (optimal)" in text
    assert "its 6.0 s while driving (-14.3 % of the driving time), -9.2 % of the cycle" in text
    assert max(len(line) for line in text.splitlines()) <= 96  # fits a README code block


def test_a_summary_without_splits_gets_its_table_row_only() -> None:
    s = summary("normal", 0.07, 65.0, 42.0)
    del s["fuel_split"], s["time_split"], s["thesis"]
    assert explain([s])[1:] == ["normal       0.0700     65.00     60.00  -"]


def test_errors_are_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(tmp_path / "none.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.json: cannot read" in err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"fuel_l": 1}))
    assert main([str(bad)]) == 2
    assert "bad.json: not a run summary" in capsys.readouterr().err
    assert main([]) == 2


def test_the_work_line_says_how_the_work_compares() -> None:
    """Mode B: the work alone is about the thesis' fuel (0.04 / 0.035 = 1.14); Mode A-like: twice
    it (0.07 / 0.035), which is not 'about', and one mark is one mark."""
    s = summary("normal", 0.07, 65.0, 42.0)
    assert "about the thesis' 0.0350 l (1.14 x): its figures leave" in "\n".join(explain([s]))
    s["fuel_at_min_bsfc_l"] = 0.07
    s["time_split"]["marks"] = 1
    text = "\n".join(explain([s]))
    assert "about the thesis'" not in text
    assert "2.00 x the thesis' 0.0350 l: our cycle asks more work" in text
    assert "final approach to the 1 mark 14.0 s" in text
