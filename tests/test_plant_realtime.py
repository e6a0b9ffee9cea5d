"""The real plant_node process with the real-time options: a refused SCHED_FIFO priority is one
warning line and the node goes on ticking; cpu_affinity binds every thread of the process; a
granted priority (root) puts every thread under SCHED_FIFO."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.ros_probe import RosProbe
from helpers.workspace import Workspace

pytestmark = pytest.mark.ros_graph


def _cpus_allowed(pid: int) -> set[str]:
    out = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        for line in (task / "status").read_text().splitlines():
            if line.startswith("Cpus_allowed_list:"):
                out.add(line.split(":", 1)[1].strip())
    return out


def _policies(pid: int) -> set[int]:
    return {os.sched_getscheduler(int(t.name)) for t in Path(f"/proc/{pid}/task").iterdir()}


@pytest.mark.skipif(shutil.which("setpriv") is None, reason="needs setpriv (util-linux)")
def test_refused_priority_is_one_warning_and_the_node_ticks_on_one_cpu(
    procs: ProcessGroup, workspace: Workspace, ros_env: dict[str, str]
) -> None:
    exe = workspace.executable("mwm_plant", "plant_node")
    cpu = max(os.sched_getaffinity(0))
    # without CAP_SYS_NICE (dropped from the bounding set, as for a normal user without an
    # rtprio limit) sched_setscheduler(SCHED_FIFO) fails with EPERM
    cmd = ["setpriv", "--bounding-set", "-sys_nice", str(exe), "--ros-args"]
    cmd += ["-r", "__ns:=/rt1", "-p", "realtime_priority:=10", "-p", f"cpu_affinity:={cpu}"]
    node = procs.spawn(cmd, name="plant_node/rt1")
    granted = None
    if os.geteuid() == 0:  # root has the right: every thread SCHED_FIFO at the priority asked
        granted = procs.spawn(
            [str(exe), "--ros-args", "-r", "__ns:=/rt2", "-p", "realtime_priority:=10"],
            name="plant_node/rt2",
        )
    node.wait_for_line("ready", timeout=60)
    if granted is not None:
        granted.wait_for_line("ready", timeout=60)
        tasks = list(Path(f"/proc/{granted.pid}/task").iterdir())
        assert {os.sched_getscheduler(int(t.name)) for t in tasks} == {os.SCHED_FIFO}
        assert {os.sched_getparam(int(t.name)).sched_priority for t in tasks} == {10}
        assert not [ln for ln in granted.lines if "refused" in ln]
        granted.stop()
    with RosProbe(int(ros_env["ROS_DOMAIN_ID"]), ns="/rt1") as probe:
        probe.wait_for(lambda: len(probe.states) >= 50, timeout=30)  # ticking: 100 Hz
        t = [s.sim_time for s in probe.states[-50:]]
        assert t == sorted(t) and t[-1] - t[0] == pytest.approx(0.49, abs=0.1)
    refused = [ln for ln in node.lines if "refused" in ln]
    assert len(refused) == 1, node.output
    assert (
        "realtime_priority 10 refused (sched_setscheduler SCHED_FIFO: Operation not "
        in (refused[0])
    )
    assert refused[0].rstrip().endswith("running with normal scheduling")
    assert "WARN" in refused[0]
    # every thread (executor, DDS, the tick thread) on the one CPU asked for, none of them FIFO
    # (setpriv and the entry script exec: the node has the pid spawned)
    assert _cpus_allowed(node.pid) == {str(cpu)}
    assert _policies(node.pid) == {os.SCHED_OTHER}
    assert node.running()
