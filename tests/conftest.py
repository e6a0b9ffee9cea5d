"""Shared fixtures of the mwm-hil tests.

ROS 2 graph tests (several processes from the built workspace) use:

- ``ros_env``: environment dict for child processes, with a ROS_DOMAIN_ID of its own (unique on
  this machine while the test runs, also across parallel pytest runs) and
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``; ``ros_env["ROS_DOMAIN_ID"]`` tells the id.
- ``procs``: a :class:`helpers.procs.ProcessGroup` on ``ros_env``:
  ``procs.spawn([...])`` / ``procs.spawn_python(script, *args)`` start processes in their own
  process groups; ``proc.wait_for_line("READY", timeout=20)`` waits for output; all processes are
  stopped at the end of the test (SIGINT, SIGTERM, SIGKILL with timeouts) and their output is
  printed (pytest shows it for failing tests).
- ``domain_ids``: the session's :class:`helpers.procs.DomainIdAllocator`, for fixtures of a wider
  scope (``domain_ids.acquire()`` / ``domain_ids.release(id)``).
- ``workspace``: paths of the repository and of ros2_ws/install.

They need the sourced workspace (``source ros2_ws/install/setup.bash``; ros2_ws/test.sh does it).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from helpers.procs import DomainIdAllocator, ProcessGroup, ros_environment
from helpers.workspace import WORKSPACE, Workspace, require_sourced_workspace


@pytest.fixture(scope="session")
def workspace() -> Workspace:
    return WORKSPACE


@pytest.fixture(scope="session")
def domain_ids() -> Iterator[DomainIdAllocator]:
    allocator = DomainIdAllocator()
    yield allocator
    allocator.release_all()


@pytest.fixture
def ros_env(domain_ids: DomainIdAllocator) -> Iterator[dict[str, str]]:
    require_sourced_workspace()
    domain_id = domain_ids.acquire()
    try:
        yield ros_environment(domain_id)
    finally:
        domain_ids.release(domain_id)


@pytest.fixture
def procs(ros_env: dict[str, str]) -> Iterator[ProcessGroup]:
    group = ProcessGroup(env=ros_env)
    try:
        yield group
    finally:
        group.stop_all()
        if group.processes:
            print(f"ROS_DOMAIN_ID={ros_env['ROS_DOMAIN_ID']}")
            print(group.report())
