"""mwm_common.profiling: a node process profiled on request (MWM_PROFILE_DIR), else untouched."""

import json
import os
from pathlib import Path

import pytest

from mwm_common.profiling import ENV, run_profiled


def busy() -> int:
    return sum(i * i for i in range(200_000)) % 7


def test_profiled_run_writes_profile_and_cpu_seconds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import pstats

    monkeypatch.setenv(ENV, str(tmp_path / "prof"))
    assert run_profiled("plant_node", busy) == busy()
    stem = tmp_path / "prof" / f"plant_node-{os.getpid()}"
    info = json.loads(Path(f"{stem}.json").read_text())
    assert info["name"] == "plant_node" and info["pid"] == os.getpid()
    assert info["user_s"] > 0.0 and info["wall_s"] > 0.0
    stats = pstats.Stats(f"{stem}.prof")
    assert any(func[2] == "busy" for func in stats.stats)  # type: ignore[attr-defined]


def test_without_the_variable_nothing_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert run_profiled("plant_node", lambda: 5) == 5
    assert list(tmp_path.iterdir()) == []
