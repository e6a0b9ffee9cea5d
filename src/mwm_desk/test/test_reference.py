"""The reference run: a result folder's velocity over distance (a folder made here)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mwm_desk.reference import REFERENCE_POINTS, load_reference

from mwm_common.errors import UserError


def result_folder(path: Path, rows: int) -> Path:
    lines = ["t,distance,velocity"] + [f"{k * 0.01},{k * 0.02},2.0" for k in range(rows)]
    path.mkdir()
    (path / "timeseries.csv").write_text("\n".join(lines) + "\n")
    summary = {"scenario": "mode_b", "drive_mode": "optimal", "fuel_l": 0.05, "cycle_time_s": 50}
    (path / "summary.json").write_text(json.dumps(summary))
    return path


def test_a_result_folder_is_a_reference(tmp_path: Path) -> None:
    ref = load_reference(str(result_folder(tmp_path / "run", 5001)))
    assert "optimal drive mode" in ref.label
    # 5001 rows thinned to at most REFERENCE_POINTS: every third row (0, 0.06 m, ...)
    assert len(ref.distance) == 1667 <= REFERENCE_POINTS
    assert ref.distance[:3] == [0.0, 0.06, 0.12] and set(ref.velocity) == {2.0}
    with pytest.raises(UserError, match="no such folder"):
        load_reference(str(tmp_path / "missing"))
