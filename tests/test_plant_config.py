"""plant_node started with bad configuration: one line naming the key and what is allowed,
exit code 2, no traceback; an integer for a double parameter is accepted."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph


def run_plant(
    workspace: Workspace, env: dict[str, str], *ros_args: str, timeout: float = 60.0
) -> subprocess.CompletedProcess[str]:
    exe = str(workspace.executable("mwm_plant", "plant_node"))
    return subprocess.run(
        [exe, "--ros-args", "-r", "__ns:=/cfg", *ros_args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def error_line(out: subprocess.CompletedProcess[str]) -> str:
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr and "Traceback" not in out.stdout
    lines = [ln for ln in out.stderr.splitlines() if ln.startswith("plant_node: ")]
    assert len(lines) == 1, out.stderr
    return lines[0]


@pytest.mark.parametrize(
    "arg,expected",
    [
        (
            "command_timeout_s:=-1.0",
            "plant_node: command_timeout_s: -1.0 is out of range in [0.005, 60]",
        ),
        ("rate_hz:=0.0", "plant_node: rate_hz: 0.0 is out of range in [1, 1000]"),
        ("rate_hz:=fast", "plant_node: rate_hz: must be a number in [1, 1000], got 'fast'"),
        ("lockstp:=true", "plant_node: unknown parameter 'lockstp' (did you mean 'lockstep'?)"),
        (
            "engine.max_power_kw:=2000.0",
            "engine.max_power_kw out of range Min: 5.0, Max: 1000.0",
        ),
        ("environment.payload_kg:=14000.0", "maximum payload 2500 kg"),
    ],
)
def test_bad_values_on_the_command_line(
    workspace: Workspace, ros_env: dict[str, str], arg: str, expected: str
) -> None:
    line = error_line(run_plant(workspace, ros_env, "-p", arg))
    assert expected in line


def test_bad_parameter_files(workspace: Workspace, ros_env: dict[str, str], tmp_path: Path) -> None:
    # unknown key in the ROS --params-file
    f = tmp_path / "ros.yaml"
    f.write_text("/**:\n  ros__parameters:\n    engine:\n      max_powr_kw: 80.0\n")
    line = error_line(run_plant(workspace, ros_env, "--params-file", str(f)))
    assert "unknown parameter 'engine.max_powr_kw' (did you mean 'engine.max_power_kw'?)" in line
    # unknown key in the library parameter file given as params_file
    g = tmp_path / "plant.yaml"
    g.write_text("plant_node:\n  ros__parameters:\n    hst:\n      relief_bar: 400.0\n")
    line = error_line(run_plant(workspace, ros_env, "-p", f"params_file:={g}"))
    assert f"{g}: unknown parameter 'hst.relief_bar'" in line
    # YAML syntax error: the line is named
    h = tmp_path / "broken.yaml"
    h.write_text("/**:\n  ros__parameters:\n    rate_hz: [100\n")
    line = error_line(run_plant(workspace, ros_env, "--params-file", str(h)))
    assert "params file" in line.lower() and "line" in line


def test_integer_for_a_double_is_accepted(workspace: Workspace, ros_env: dict[str, str]) -> None:
    """-p engine.max_power_kw:=100 (an integer) and -p rate_hz:=100 start the node; lockstep
    without a commander never starts, so a short run time ends it (timeout, not an error)."""
    exe = str(workspace.executable("mwm_plant", "plant_node"))
    proc = subprocess.Popen(
        [
            exe,
            "--ros-args",
            "-r",
            "__ns:=/cfg",
            "-p",
            "engine.max_power_kw:=100",
            "-p",
            "rate_hz:=100",
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if "plant_node ready" in line:
                break
            assert "plant_node: " not in line, line
        else:
            pytest.fail("plant_node ended before it was ready")
    finally:
        proc.terminate()
        rest = proc.communicate(timeout=20)[0]
    assert proc.returncode == 0, rest
