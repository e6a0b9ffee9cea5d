"""`mwm-fault` against a real plant_node (real time, in a namespace): inject, status, clear,
and the user errors (one line, exit 2, before any ROS traffic)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from helpers.nodes import spawn_node
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph
NS = "/fc1"


def fault(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "mwm_bringup.faultcli", *args, "--namespace", NS]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)


def test_inject_status_clear_through_the_plant(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    spawn_node(procs, workspace, "mwm_plant", "plant_node", NS)
    r = fault(ros_env, "inject", "engine_speed.not_available;edc_a.open")
    assert r.returncode == 0, r.stderr
    # the plant's canonical text: catalogue order (sensors before coils)
    assert r.stdout.strip() == "active runtime faults: engine_speed.not_available;edc_a.open"
    r = fault(ros_env, "status")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "active faults: engine_speed.not_available;edc_a.open"
    r = fault(ros_env, "clear", "edc_a.open")
    assert (r.returncode, r.stdout.strip()) == (
        0,
        "active runtime faults: engine_speed.not_available",
    ), r.stderr
    r = fault(ros_env, "clear")
    assert (r.returncode, r.stdout.strip()) == (0, "active runtime faults: (none)")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["inject", "edc_a.closed"], "unknown mode 'closed' (allowed: open, short)"),
        (["inject", "engine_speed.stuck, edc_a.open"], "separate several faults with ';'"),
        (["inject", "engine.derate=150"], "out of range [0, 100] %"),
        (["inject"], "inject needs FAULTS"),
        (["inject", "edc_a.open", "--duration", "-1"], "--duration must be >= 0"),
    ],
)
def test_user_errors_are_one_line_exit_2(
    ros_env: dict[str, str], args: list[str], needle: str
) -> None:
    r = fault(ros_env, *args)
    assert r.returncode == 2 and needle in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_no_plant_is_one_line_exit_1(ros_env: dict[str, str]) -> None:
    r = fault(ros_env, "inject", "edc_a.open", "--timeout", "1")
    assert r.returncode == 1 and r.stderr.strip() == (
        f"mwm-fault: no plant answers on {NS}/plant_node/inject_fault within 1 s"
    ), r.stderr


def test_list_is_the_catalogue() -> None:
    from mwm_common.faults import markdown_table

    r = subprocess.run(
        [sys.executable, "-m", "mwm_bringup.faultcli", "list"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0 and r.stdout.strip() == markdown_table()
