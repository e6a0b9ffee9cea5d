"""Start the project's nodes from the built workspace in graph tests."""

from __future__ import annotations

from typing import Any

from helpers.procs import ManagedProcess, ProcessGroup
from helpers.workspace import Workspace

READY = {
    "plant_node": "plant_node ready",
    "controller_node": "controller_node ready",
    "driver_node": "driver_node ready",
}


def _literal(v: Any) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def spawn_node(
    procs: ProcessGroup,
    ws: Workspace,
    package: str,
    executable: str,
    ns: str,
    params: dict[str, Any] | None = None,
    *,
    wait: bool = True,
    timeout: float = 60.0,
) -> ManagedProcess:
    """What `ros2 run package executable --ros-args -r __ns:=ns -p k:=v ...` starts; waits for
    the node's ready line."""
    args = [str(ws.executable(package, executable)), "--ros-args", "-r", f"__ns:={ns}"]
    for k, v in (params or {}).items():
        args += ["-p", f"{k}:={_literal(v)}"]
    proc = procs.spawn(args, name=f"{executable}{ns}")
    if wait and executable in READY:
        proc.wait_for_line(READY[executable], timeout=timeout)
    return proc
