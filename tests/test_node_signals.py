"""Every node of the graph is stopped cleanly by a signal (issue 10): started from a script (no
tty), signalled with SIGINT and with SIGTERM, once it is up and right after its start, and twice in
a row as under ``ros2 launch`` from a terminal (Ctrl-C reaches the whole process group, the
launcher forwards another SIGINT); each time it exits with code 0 and writes no traceback and no
error.

"Right after its start" is the first moment a process can decide what a SIGTERM does: when the
kernel shows it catching SIGTERM (``SigCgt`` in /proc/PID/status). Node executables install
their handlers first thing (`mwm_common.start`), before rclpy, numpy and numba are imported and
long before rclpy is initialised; until then the default action would end them with 143.
"""

from __future__ import annotations

import os
import re
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from helpers.procs import ManagedProcess, ProcessGroup
from helpers.workspace import Workspace

# node: (package, ready line)
NODES: dict[str, tuple[str, str]] = {
    "plant_node": ("mwm_plant", "plant_node ready"),
    "controller_node": ("mwm_hst_controller", "controller_node ready"),
    "can_bridge_node": ("mwm_can_bridge", "J1939 bridge on"),
    "driver_node": ("mwm_cycles", "driver_node ready"),
    "recorder_node": ("mwm_bringup", "recorder_node ready"),
}
# what must not appear in a node's output when it is stopped
UNCLEAN = re.compile(r"Traceback|Error|KeyboardInterrupt|\[ERROR\]|\[FATAL\]")


@pytest.fixture
def can_hub() -> Iterator[str]:
    from mwm_can_bridge.hub import CanHub

    with CanHub() as hub:
        yield hub.url


def start(
    procs: ProcessGroup, ws: Workspace, node: str, tmp_path: Path, hub_url: str
) -> ManagedProcess:
    package, _ = NODES[node]
    args = [str(ws.executable(package, node)), "--ros-args", "-r", "__ns:=/signals"]
    if node == "can_bridge_node":
        args += ["-p", "interface:=remote", "-p", f"channel:={hub_url}"]
    if node == "recorder_node":
        args += ["-p", f"output:={tmp_path / f'rec{len(procs.processes)}'}"]
    return procs.spawn(args, name=node)


def signal_mask(pid: int, field: str) -> int:
    """A signal mask of /proc/PID/status (SigCgt: caught, ShdPnd: pending); 0 once it ended."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    found = re.search(rf"^{field}:\s*([0-9a-f]+)$", status, re.M)
    return int(found.group(1), 16) if found else 0


def catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler of its own for ``sig``."""
    return bool(signal_mask(pid, "SigCgt") >> (sig - 1) & 1)


def wait_until_catching(proc: ManagedProcess, sig: int, timeout: float = 30.0) -> float:
    """Seconds after which ``proc`` catches ``sig``; fails when it does not within ``timeout``."""
    t0 = time.monotonic()
    while not catches(proc.pid, sig):
        assert proc.running(), f"{proc.name} ended before it caught {sig}:\n{proc.output}"
        assert time.monotonic() - t0 < timeout, f"{proc.name} did not catch {sig}"
        time.sleep(0.001)
    return time.monotonic() - t0


def assert_clean_stop(proc: ManagedProcess, node: str) -> None:
    code = proc.wait(30)
    out = proc.output
    assert code == 0, f"{node} exited with {code}:\n{out}"
    unclean = [ln for ln in out.splitlines() if UNCLEAN.search(ln)]
    assert not unclean, f"{node}: {unclean[:5]}\n{out}"


# each signal at one moment per node (SIGINT once up, SIGTERM right after the start: the
# handlers of mwm_common.start are in place before rclpy; SIGINT twice: below)
@pytest.mark.parametrize(
    ("sig", "when"),
    [(signal.SIGINT, "when_up"), (signal.SIGTERM, "right_after_start")],
    ids=["SIGINT-when_up", "SIGTERM-right_after_start"],
)
@pytest.mark.parametrize("node", list(NODES))
def test_signal(
    node: str,
    sig: int,
    when: str,
    procs: ProcessGroup,
    workspace: Workspace,
    tmp_path: Path,
    can_hub: str,
) -> None:
    proc = start(procs, workspace, node, tmp_path, can_hub)
    ready = NODES[node][1]
    if when == "when_up":
        proc.wait_for_line(ready, timeout=60)
    else:
        after = wait_until_catching(proc, signal.SIGTERM)
        print(f"{node}: catches SIGTERM {after:.3f} s after the start; signalled then")
    os.kill(proc.pid, sig)
    assert_clean_stop(proc, node)
    if when == "right_after_start":
        assert not any(ready in ln for ln in proc.lines), "the signal came too late to test this"


@pytest.mark.parametrize("node", list(NODES))
def test_sigint_twice_as_under_launch(
    node: str, procs: ProcessGroup, workspace: Workspace, tmp_path: Path, can_hub: str
) -> None:
    proc = start(procs, workspace, node, tmp_path, can_hub)
    proc.wait_for_line(NODES[node][1], timeout=60)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the terminal's foreground process group
    while signal_mask(proc.pid, "ShdPnd") >> (signal.SIGINT - 1) & 1:
        time.sleep(0.0005)  # delivered: the node is stopping
    os.kill(proc.pid, signal.SIGINT)  # ros2 launch forwards one more
    assert_clean_stop(proc, node)
