"""Helpers for tests that start ROS 2 processes from the built workspace.

- :class:`DomainIdAllocator` hands out ROS_DOMAIN_IDs that no other test (of this or of another
  pytest run on the same machine) is using: each id is held through an flock on a file in
  ``$TMPDIR/mwm-hil-ros-domains``, released when the holder closes it or exits.
- :func:`ros_environment` builds the environment of a test process: the sourced workspace
  environment plus a domain id, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and unbuffered output.
- :class:`ManagedProcess` runs a command in its own process group, collects its output (stdout and
  stderr merged) in a thread, can wait for an output line, and stops robustly: SIGINT (what
  ``ros2 launch`` sends), then SIGTERM, then SIGKILL, each after a timeout (Fast DDS 2.14 can hang
  in ``rclpy.shutdown()``).
"""

from __future__ import annotations

import fcntl
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO

# Fast DDS derives its ports from the domain id: on Linux 0..101 stay clear of the ephemeral port
# range. 0 is the default domain of every interactive shell: not used by tests.
TEST_DOMAIN_IDS: tuple[int, ...] = tuple(range(1, 102))

LOCK_DIR = Path(tempfile.gettempdir()) / "mwm-hil-ros-domains"


class DomainIdAllocator:
    """Machine-wide unique ROS_DOMAIN_IDs for tests (held by file locks)."""

    def __init__(self, ids: Sequence[int] = TEST_DOMAIN_IDS, lock_dir: Path = LOCK_DIR) -> None:
        self._ids = tuple(ids)
        self._lock_dir = lock_dir
        self._held: dict[int, IO[str]] = {}

    def acquire(self) -> int:
        """Lock and return a free domain id; raises RuntimeError when all are taken."""
        self._lock_dir.mkdir(parents=True, exist_ok=True)
        start = random.SystemRandom().randrange(len(self._ids))
        for k in range(len(self._ids)):
            domain_id = self._ids[(start + k) % len(self._ids)]
            if domain_id in self._held:
                continue
            handle = open(self._lock_dir / f"{domain_id}.lock", "a")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            self._held[domain_id] = handle
            return domain_id
        raise RuntimeError(f"no free ROS_DOMAIN_ID among {len(self._ids)} (see {self._lock_dir})")

    def release(self, domain_id: int) -> None:
        handle = self._held.pop(domain_id, None)
        if handle is not None:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()

    def release_all(self) -> None:
        for domain_id in list(self._held):
            self.release(domain_id)


def ros_environment(
    domain_id: int, base: Mapping[str, str] | None = None, **extra: str
) -> dict[str, str]:
    """Environment for a ROS 2 test process on ``domain_id``, kept on this machine."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range above
    env.pop("ROS_STATIC_PEERS", None)
    env["PYTHONUNBUFFERED"] = "1"
    env.update(extra)
    return env


class ManagedProcess:
    """A child process in its own process group, with its output collected line by line."""

    def __init__(
        self,
        args: Sequence[str],
        *,
        env: Mapping[str, str] | None = None,
        cwd: str | os.PathLike[str] | None = None,
        name: str | None = None,
    ) -> None:
        self.args = [str(a) for a in args]
        self.name = name or Path(self.args[0]).name
        self._lines: list[str] = []
        self._cond = threading.Condition()
        from mwm_bringup.run import start_process  # the sourced workspace's (mwm-graph's)

        self.popen = start_process(
            self.args, env=None if env is None else dict(env), cwd=None if cwd is None else str(cwd)
        )
        self._reader = threading.Thread(target=self._read, name=f"out-{self.name}", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            with self._cond:
                self._lines.append(line.rstrip("\n"))
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def lines(self) -> list[str]:
        """Output lines so far (stdout and stderr merged)."""
        with self._cond:
            return list(self._lines)

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def running(self) -> bool:
        return self.popen.poll() is None

    def wait_for_line(self, match: str | Callable[[str], bool], timeout: float = 30.0) -> str:
        """First output line containing ``match`` (or satisfying it, if callable).

        Raises TimeoutError after ``timeout`` seconds, or earlier if the process ended without
        printing such a line.
        """
        pred: Callable[[str], bool] = match if callable(match) else (lambda s: match in s)
        deadline = time.monotonic() + timeout
        seen = 0
        with self._cond:
            while True:
                for line in self._lines[seen:]:
                    if pred(line):
                        return line
                seen = len(self._lines)
                ended = not self._reader.is_alive()
                remaining = deadline - time.monotonic()
                if ended or remaining <= 0:
                    why = f"exited with {self.popen.poll()}" if ended else f"{timeout} s passed"
                    raise TimeoutError(
                        f"{self.name}: no line matching {match!r} ({why}); output:\n"
                        + "\n".join(self._lines[-50:])
                    )
                self._cond.wait(min(remaining, 0.5))

    def wait(self, timeout: float | None = None) -> int:
        """Wait for the exit code (raises subprocess.TimeoutExpired)."""
        code = self.popen.wait(timeout)
        self._reader.join(timeout=5.0)
        return code

    def _signal_group(self, sig: int) -> None:
        try:
            os.killpg(self.popen.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, timeout: float = 5.0) -> int:
        """Stop the process group: SIGINT, then SIGTERM, then SIGKILL; returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            if self.popen.poll() is not None:
                break
            self._signal_group(sig)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                continue
        if self.popen.poll() is None:
            self._signal_group(signal.SIGKILL)
            self.popen.wait(timeout)
        # leftovers of the group (children of the child), if any
        self._signal_group(signal.SIGKILL)
        self._reader.join(timeout=5.0)
        return self.popen.returncode

    def __enter__(self) -> ManagedProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class ProcessGroup:
    """Starts processes and stops all of them at the end (the ``procs`` fixture)."""

    def __init__(self, env: Mapping[str, str] | None = None) -> None:
        self.env = env
        self.processes: list[ManagedProcess] = []

    def spawn(
        self,
        args: Sequence[str],
        *,
        env: Mapping[str, str] | None = None,
        cwd: str | os.PathLike[str] | None = None,
        name: str | None = None,
    ) -> ManagedProcess:
        proc = ManagedProcess(args, env=self.env if env is None else env, cwd=cwd, name=name)
        self.processes.append(proc)
        return proc

    def spawn_python(
        self,
        script: str | os.PathLike[str],
        *script_args: str,
        env: Mapping[str, str] | None = None,
        cwd: str | os.PathLike[str] | None = None,
        name: str | None = None,
    ) -> ManagedProcess:
        """Run a Python script with this interpreter (the workspace venv's python)."""
        return self.spawn(
            [sys.executable, str(script), *script_args],
            env=env,
            cwd=cwd,
            name=name or Path(script).stem,
        )

    def stop_all(self, timeout: float = 5.0) -> None:
        for proc in reversed(self.processes):
            proc.stop(timeout)

    def report(self) -> str:
        parts = []
        for proc in self.processes:
            parts.append(f"----- {proc.name} (pid {proc.pid}, exit {proc.popen.returncode})")
            parts.append(proc.output)
        return "\n".join(parts)
