"""`bash ros2_ws/run_cycle.sh` refuses a wrong argument before it sets anything up.

Each user error: one line on stderr naming the value and what is allowed, exit code 2, nothing
on stdout, no set-up step run (setup.sh would print its ``[setup.sh]`` lines) and no result
folder created. The allowed values are the shipped scenarios (what ``mwm-sim list`` lists) and
``mwm_bringup.graph.DRIVE_MODES``: the script's lists must stay equal to those.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from helpers.workspace import WORKSPACE

from mwm_bringup.graph import DRIVE_MODES
from mwm_cycles.cycles.scenario import shipped_names

SCRIPT = WORKSPACE.ws / "run_cycle.sh"
OUT = WORKSPACE.repo / "out" / "live"


def run_cycle(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", str(SCRIPT), *args],
        cwd=cwd or WORKSPACE.repo,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=20,
        check=False,
    )


def refused(args: tuple[str, ...], folder: str | None = None) -> str:
    """The one stderr line of a refused call; checks exit code 2, no stdout, no folder."""
    existed = folder is not None and (OUT / folder).exists()
    res = run_cycle(*args)
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    if folder is not None and not existed:
        assert not (OUT / folder).exists()
    return lines[0]


def test_unknown_scenario_names_it_and_the_shipped_ones() -> None:
    line = refused(("mode_c",), "mode_c-normal")
    allowed = ", ".join(shipped_names())
    assert line == f"run_cycle.sh: no scenario 'mode_c' (a scenario file, or one of: {allowed})"
    assert "mode_b" in shipped_names() and "mode_a_2000" in shipped_names()


def test_unknown_mode_names_it_and_the_drive_modes() -> None:
    line = refused(("mode_b", "fast"), "mode_b-fast")
    assert line == f"run_cycle.sh: no drive mode 'fast' (MODE is one of: {', '.join(DRIVE_MODES)})"


def test_a_bad_mode_after_a_good_one_is_refused_before_the_first_runs() -> None:
    line = refused(("mode_b", "optimal", "Normal"), "mode_b-Normal")
    assert line.startswith("run_cycle.sh: no drive mode 'Normal' (")


def test_mode_given_twice() -> None:
    assert refused(("mode_b", "normal", "normal")) == (
        "run_cycle.sh: drive mode 'normal' given twice"
    )


def test_a_folder_is_no_scenario_file() -> None:
    line = refused((str(WORKSPACE.repo / "src"),))
    assert line.startswith(f"run_cycle.sh: no scenario '{WORKSPACE.repo / 'src'}' (")


def test_unknown_option() -> None:
    line = refused(("--fast",))
    usage = "(usage: bash ros2_ws/run_cycle.sh [SCENARIO] [MODE...]; --help)"
    assert line == f"run_cycle.sh: unknown option '--fast' {usage}"


@pytest.mark.parametrize("flag", ["-h", "--help"])
def test_help_is_the_header_and_exits_0(flag: str) -> None:
    res = run_cycle(flag)
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""
    assert "bash ros2_ws/run_cycle.sh [SCENARIO] [MODE...]" in res.stdout
    assert "set -eo" not in res.stdout and "#!" not in res.stdout


def test_setup_sh_refuses_an_unknown_argument() -> None:
    res = subprocess.run(
        ["bash", str(WORKSPACE.ws / "setup.sh"), "--bogus"],
        capture_output=True,
        text=True,
        timeout=20,
        check=False,
    )
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr.splitlines() == [
        "setup.sh: unknown argument '--bogus' (--main: only what run_cycle.sh needs; --help)"
    ]


def test_a_bad_scenario_file_is_refused_before_any_run(tmp_path: Path) -> None:
    """A scenario file that exists but does not load: after the set-up (its contents need the
    packages), before any run header or result folder; the error names file, line and key."""
    bad = tmp_path / "bad_len.yaml"
    bad.write_text("name: bad\nsegments:\n  - length_m: -3\n    engine_speed_rpm: 2000\n")
    res = run_cycle(str(bad))
    assert res.returncode == 2, res.stdout + res.stderr
    assert "===" not in res.stdout  # no run started
    errors = [ln for ln in res.stderr.splitlines() if not ln.startswith("[setup.sh]")]
    assert errors == [
        f"run_cycle.sh: {bad}:3: 'length_m' = -3 out of range (must be in (0, 100000])"
    ], res.stderr
    assert not (OUT / "bad_len-normal").exists()
