"""No node outlives its `mwm-graph`: stopped by SIGTERM it stops its nodes and exits 130, and
killed by SIGKILL (no chance to clean up) its nodes get SIGTERM from the kernel and end.

Two graphs (plant_node and controller_node, no driver) in two namespaces at once; when both
have started their nodes, one gets SIGTERM, the other SIGKILL. Their node processes (the
children found in /proc) must all have ended within 15 s.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(120)]
NODES = ("plant_node", "controller_node")


def children(pid: int) -> list[int]:
    """The pids whose parent is ``pid`` (from /proc/<pid>/stat: field 4 is the ppid)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[1]) == pid:
            out.append(int(d.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"  # a zombie has ended


def test_no_node_outlives_its_graph(procs: ProcessGroup) -> None:
    graphs = {}
    for ns in ("/term", "/kill"):
        args = [sys.executable, "-m", "mwm_bringup.run", "--scenario", "none", "--namespace", ns]
        graphs[ns] = procs.spawn([*args, "--duration", "100"], name=f"mwm-graph{ns}")
    for g in graphs.values():
        for node in NODES:
            g.wait_for_line(f"{node} as", 60)
    nodes = {ns: children(g.popen.pid) for ns, g in graphs.items()}
    for ns, pids in nodes.items():
        assert len(pids) >= len(NODES), (ns, pids, graphs[ns].output)
    os.kill(graphs["/term"].popen.pid, signal.SIGTERM)
    os.kill(graphs["/kill"].popen.pid, signal.SIGKILL)
    assert graphs["/term"].wait(30) == 130, graphs["/term"].output
    assert graphs["/kill"].wait(10) == -signal.SIGKILL
    deadline = time.monotonic() + 15
    left = [p for pids in nodes.values() for p in pids]
    while left and time.monotonic() < deadline:
        left = [p for p in left if alive(p)]
        time.sleep(0.1)
    assert left == [], f"nodes still running after their graph ended: {left}"
