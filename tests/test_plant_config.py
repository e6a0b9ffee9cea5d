"""plant_node started with bad configuration: one line naming the key and what is allowed,
exit code 2, no traceback; an integer for a double parameter is accepted."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from helpers.ros_probe import RosProbe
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
    """The one line of a refused start: every parameter is checked before the node logs
    anything (no INFO parameter lines, no "ready", no warning), so it is the only output."""
    assert out.returncode == 2, out.stdout + out.stderr
    assert out.stdout == "", out.stdout
    lines = out.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("plant_node: "), out.stderr
    return lines[0]


@pytest.mark.parametrize(
    "arg,expected",
    [
        (
            "command_timeout_s:=-1.0",
            "plant_node: command_timeout_s: -1.0 is out of range"
            " (allowed: a number in [0.005, 60])",
        ),
        (
            "rate_hz:=0.0",
            "plant_node: rate_hz: 0.0 is out of range (allowed: a number in [1, 1000])",
        ),
        ("rate_hz:=fast", "plant_node: rate_hz: must be a number in [1, 1000], got 'fast'"),
        ("lockstp:=true", "plant_node: unknown parameter 'lockstp' (did you mean 'lockstep'?)"),
        (
            "enginee.max_power_kw:=80.0",  # a physics key misspelt: issue 13's first-hour case
            "plant_node: unknown parameter 'enginee.max_power_kw'"
            " (did you mean 'engine.max_power_kw'?)",
        ),
        (
            "engine.max_power_kw:=2000.0",
            "plant_node: engine.max_power_kw: 2000.0 is out of range"
            " (allowed: a number in [5, 1000])",
        ),
        ("environment.payload_kg:=14000.0", "maximum payload 2500 kg"),
    ],
)
def test_bad_values_on_the_command_line(
    workspace: Workspace, ros_env: dict[str, str], arg: str, expected: str
) -> None:
    line = error_line(run_plant(workspace, ros_env, "-p", arg))
    assert expected in line


def test_unknown_parameter_before_the_rate_warning(
    workspace: Workspace, ros_env: dict[str, str]
) -> None:
    """-p rate_hz:=10 alone warns (publish_rate_hz above it); with a misspelt name beside it the
    refusal comes first and is the only line: names are checked before any other message."""
    out = run_plant(workspace, ros_env, "-p", "rate_hz:=10", "-p", "lockstp:=true")
    assert error_line(out) == "plant_node: unknown parameter 'lockstp' (did you mean 'lockstep'?)"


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
    assert str(h) in line and "line " in line


def test_integer_for_a_double_is_accepted(workspace: Workspace, ros_env: dict[str, str]) -> None:
    """-p engine.max_power_kw:=100 and -p rate_hz:=100 (integers for doubles) start the node:
    it publishes machine states; SIGTERM then ends it with exit code 0."""
    exe = str(workspace.executable("mwm_plant", "plant_node"))
    args = ["-p", "engine.max_power_kw:=100", "-p", "rate_hz:=100"]
    proc = subprocess.Popen(
        [exe, "--ros-args", "-r", "__ns:=/cfg", *args],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        # spinning: states arrive (a SIGTERM before rclpy.spin is a separate mwm_common race)
        with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/cfg") as probe:
            probe.wait_for(lambda: len(probe.states) > 3, timeout=30)
            assert probe.states[-1].total_mass == 7000.0
    finally:
        proc.terminate()
        rest = proc.communicate(timeout=20)[0]
    assert proc.returncode == 0, rest
    assert "plant_node ready" in rest and "plant_node: " not in rest


def test_tick_rate_alone_publishes_every_tick(
    workspace: Workspace, ros_env: dict[str, str]
) -> None:
    """-p rate_hz:=10 without publish_rate_hz (default 100 Hz, above the tick rate) starts with
    a warning and publishes one state per 0.1 s tick (machine time between states)."""
    exe = str(workspace.executable("mwm_plant", "plant_node"))
    proc = subprocess.Popen(
        [exe, "--ros-args", "-r", "__ns:=/cfg10", "-p", "rate_hz:=10"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/cfg10") as probe:
            probe.wait_for(lambda: len(probe.states) > 8, timeout=30)
            times = [s.sim_time for s in probe.states]
    finally:
        proc.terminate()
        rest = proc.communicate(timeout=20)[0]
    assert proc.returncode == 0, rest
    assert "publish_rate_hz 100 is above rate_hz 10" in rest
    gaps = sorted(b - a for a, b in zip(times[1:], times[2:], strict=False))
    assert 0.09 <= gaps[len(gaps) // 2] <= 0.11, gaps
