"""recorder_node's configuration errors: one line naming the key and what is allowed, exit 2,
no traceback, and no recording folder left behind."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph


def _run(ws: Workspace, env: dict[str, str], *ros_args: str) -> subprocess.CompletedProcess[str]:
    exe = ws.executable("mwm_bringup", "recorder_node")
    return subprocess.run(
        [str(exe), "--ros-args", *ros_args], capture_output=True, text=True, env=env, timeout=60
    )


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            [],
            "recorder_node: output: required: the rosbag2 folder to create (must not exist): "
            "add --ros-args -p output:=DIR",
        ),
        (
            ["-p", "flush_period_s:=5.0"],
            "flush_period_s: 5.0 is out of range (allowed: a number in [0.05, 1])",
        ),
        (["-p", "flush_period_s:=fast"], "flush_period_s: must be a number in [0.05, 1]"),
        (
            ["-p", "flush_period_s:=0"],
            "flush_period_s: 0.0 is out of range (allowed: a number in [0.05, 1])",
        ),
        (["-p", "topics:=[machine_stat]"], "topics: unknown ['machine_stat']; known:"),
        (["-p", "flush_perod_s:=0.5"], "unknown parameter 'flush_perod_s' (did you mean"),
    ],
)
def test_bad_parameter_one_line(
    workspace: Workspace, ros_env: dict[str, str], tmp_path: Path, args: list[str], expected: str
) -> None:
    out = tmp_path / "bag"
    with_output = [] if not args else ["-p", f"output:={out}"]
    res = _run(workspace, ros_env, *with_output, *args)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("recorder_node:")]
    assert len(lines) == 1 and expected in lines[0], res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not out.exists()  # nothing created for a refused configuration


def test_existing_folder_and_bad_yaml(
    workspace: Workspace, ros_env: dict[str, str], tmp_path: Path
) -> None:
    res = _run(workspace, ros_env, "-p", f"output:={tmp_path}")
    assert res.returncode == 2 and "output: " in res.stderr and "exists" in res.stderr
    assert "Traceback" not in res.stderr
    bad = tmp_path / "p.yaml"
    bad.write_text("recorder_node:\n  ros__parameters:\n    output: [\n")
    res = _run(workspace, ros_env, "--params-file", str(bad))
    assert res.returncode == 2 and "recorder_node: Couldn't parse params file" in res.stderr
    assert "Traceback" not in res.stderr
