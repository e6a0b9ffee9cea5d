"""benchmarks/bench_bridge.py on a bus it is given: options or python-can's configuration
(CAN_INTERFACE / CAN_CHANNEL), here a python-can-remote hub the test starts and listens on. The
bridge and the benchmark's own end must both be on that hub (the test counts their frames
there), the header must name it, and the figures must be there; bad options are one line, exit
2. Before issue 16 the benchmark always started a hub of its own and knew no --interface."""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import threading
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import can
import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

from mwm_can_bridge.hub import CanHub

SECONDS = 1.0  # each live run: 100 machine_state, 100 HCMD1 (ECU mode) or actuator_command


class Listener:
    """A third client on the hub: frames per (source address, PDU format)."""

    def __init__(self, url: str) -> None:
        self.bus = can.Bus(interface="remote", channel=url)
        self.seen: Counter[tuple[int, int]] = Counter()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        while not self.stop.is_set():
            m = self.bus.recv(0.05)
            if m is not None:
                self.seen[(m.arbitration_id & 0xFF, (m.arbitration_id >> 16) & 0xFF)] += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join(2)
        self.bus.shutdown()


@pytest.fixture
def hub() -> Iterator[tuple[CanHub, Listener]]:
    with CanHub() as h:
        listener = Listener(h.url)
        try:
            yield h, listener
        finally:
            listener.close()


def bench_env(ros_env: dict[str, str], tmp_path: Path, **can_vars: str) -> dict[str, str]:
    """``ros_env`` without the caller's python-can configuration (CAN_* variables, ~/.canrc
    through HOME), plus ``can_vars``."""
    env = {k: v for k, v in ros_env.items() if not k.startswith("CAN_")}
    env["HOME"] = str(tmp_path)
    env.update(can_vars)
    return env


def run_bench(
    procs: ProcessGroup, workspace: Workspace, env: dict[str, str], tmp_path: Path, *args: str
) -> tuple[Any, dict[str, Any]]:
    bench = workspace.repo / "src" / "mwm_can_bridge" / "benchmarks" / "bench_bridge.py"
    proc = procs.spawn_python(
        bench, "--seconds", str(SECONDS), "--json", *args, env=env, cwd=tmp_path
    )
    assert proc.wait(60) == 0, proc.output
    line = next(ln for ln in proc.lines if ln.startswith("RESULT "))
    return proc, json.loads(line[len("RESULT ") :])


def check_latency(figures: dict[str, Any] | None, what: str) -> None:
    """Sequence numbers came back through this hub, with a latency that is a latency (> 0,
    under a second). How many of the 100 come back in 1 s is timing, not routing: a loaded CI
    machine gave 41 and 15 with p50 20 and 68 ms (idle here: about 95, p50 under 10 ms), so
    the routing test asks for 5."""
    assert figures is not None, what
    assert figures["n"] >= 5, (what, figures)
    assert 0.0 < figures["p50_ms"] < 1000.0, (what, figures)


MIN_SEEN = 20  # frames of each end the third client must see on the hub in the run
HCMD1_PF, EEC1_PF = 0xEF, 0xF0  # PDU formats (DBC: HCMD1 0x0CEF0327, EEC1 0x0CF00400)


def test_bench_on_the_bus_of_its_options(
    workspace: Workspace,
    procs: ProcessGroup,
    ros_env: dict[str, str],
    tmp_path: Path,
    hub: tuple[CanHub, Listener],
) -> None:
    h, listener = hub
    env = bench_env(ros_env, tmp_path)
    proc, r = run_bench(
        procs,
        workspace,
        env,
        tmp_path,
        "--interface",
        "remote",
        "--channel",
        h.url,
        "--mode",
        "ecu",
    )
    out = proc.output
    assert f"bus: remote {h.url} (interface: command line, channel: command line" in out, out
    assert f"Live, ecu mode, {SECONDS:.1f} s (bus: remote {h.url}, bridge pid" in out, out
    assert (r["interface"], r["channel"], r["bitrate"]) == ("remote", h.url, 250000)
    check_latency(r["ecu"]["frame_in_topic_out"], "HCMD1 -> actuator_command")
    check_latency(r["ecu"]["state_in_eec1_out"], "machine_state -> EEC1")
    assert r["ecu"]["bridge_cpu_percent"] > 0.5, r
    # both ends were on this hub: the bridge's engine (EEC1 from 0x00, 100 per s) and the
    # benchmark's ECU (HCMD1 from 0x27 to 0x03, one per 10 ms); MIN_SEEN of them, not 100,
    # for a loaded machine
    assert listener.seen[(0x00, EEC1_PF)] >= MIN_SEEN, listener.seen
    assert listener.seen[(0x27, HCMD1_PF)] >= MIN_SEEN, listener.seen


def test_bench_on_the_bus_of_python_can_configuration(
    workspace: Workspace,
    procs: ProcessGroup,
    ros_env: dict[str, str],
    tmp_path: Path,
    hub: tuple[CanHub, Listener],
) -> None:
    h, listener = hub
    env = bench_env(ros_env, tmp_path, CAN_INTERFACE="remote", CAN_CHANNEL=h.url)
    proc, r = run_bench(procs, workspace, env, tmp_path, "--mode", "mirror")
    out = proc.output
    assert (
        f"bus: remote {h.url} (interface: python-can configuration, channel: python-can "
        "configuration, bitrate: bridge default)" in out
    ), out
    assert f"(bus: remote {h.url}, bridge pid" in out, out
    check_latency(r["mirror"]["topic_in_frame_out"], "actuator_command -> HCMD1")
    check_latency(r["mirror"]["state_in_eec1_out"], "machine_state -> EEC1")
    # the mirror bridge puts the commands on this hub as the ECU would (HCMD1 from 0x27)
    assert listener.seen[(0x27, HCMD1_PF)] >= MIN_SEEN, listener.seen
    assert listener.seen[(0x00, EEC1_PF)] >= MIN_SEEN, listener.seen


def load_bench(workspace: Workspace) -> ModuleType:
    path = workspace.repo / "src" / "mwm_can_bridge" / "benchmarks" / "bench_bridge.py"
    spec = importlib.util.spec_from_file_location("bench_bridge_under_test", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # for its dataclass
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    ("args", "can_vars", "expected"),
    [
        (["--interface", "remot"], {}, "bench_bridge.py: --interface 'remot': not a python-can "),
        (
            ["--bitrate", "5"],
            {},
            "bench_bridge.py: --bitrate 5: must be a whole number in [10000, ",
        ),
        (
            [],
            {"CAN_INTERFACE": "remote", "CAN_BITRATE": "fast"},
            "bench_bridge.py: python-can configuration (CAN_BITRATE, ~/.canrc): bitrate fast: ",
        ),
        (
            [],
            {"CAN_INTERFACE": "socketcn"},
            "bench_bridge.py: python-can configuration (CAN_INTERFACE, ~/.canrc): interface "
            "'socketcn': not a python-can interface",
        ),
        (["--seconds", "0"], {}, "bench_bridge.py: --seconds 0: must be a duration > 0 s"),
    ],
)
def test_bench_bad_bus_options_are_one_line(
    workspace: Workspace,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    args: list[str],
    can_vars: dict[str, str],
    expected: str,
) -> None:
    """In this process (the checks come before any bus, node or hub): run as its
    ``__main__`` does, through mwm_common.cli.run_tool."""
    from mwm_common.cli import run_tool

    for k in [k for k in os.environ if k.startswith("CAN_")]:
        monkeypatch.delenv(k)
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    for k, v in can_vars.items():
        monkeypatch.setenv(k, v)
    bench = load_bench(workspace)
    assert run_tool("bench_bridge.py", lambda: bench.main(["--no-live", *args])) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(expected), err
