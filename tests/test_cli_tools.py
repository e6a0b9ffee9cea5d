"""The console scripts as a new user meets them (issue 13's papercuts): every executable goes
through mwm_common.start, every option has a help text and is in its README, a reader that
leaves (`| head`) ends a tool quietly, the src/*/bin wrappers run from the source tree, and
user errors are one line with exit 2. The installed executables, as `ros2 run` starts them."""

from __future__ import annotations

import argparse
import configparser
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import pytest
from helpers.workspace import WORKSPACE

from mwm_common.cli import EXIT_BROKEN_PIPE, options_without_help

SRC = WORKSPACE.repo / "src"


def _setup_cfgs() -> dict[str, configparser.ConfigParser]:
    out = {}
    for path in sorted(SRC.glob("*/setup.cfg")):
        cfg = configparser.ConfigParser()
        cfg.read(path)
        out[path.parent.name] = cfg
    return out


def _group(cfg: configparser.ConfigParser, name: str) -> dict[str, str]:
    text = cfg.get("options.entry_points", name, fallback="")
    pairs = (line.split("=", 1) for line in text.strip().splitlines() if "=" in line)
    return {k.strip(): v.strip() for k, v in pairs}


CFGS = _setup_cfgs()
TOOLS = {  # tool name: (package, "module:function")
    name: (pkg, target)
    for pkg, cfg in CFGS.items()
    for name, target in _group(cfg, "mwm_common.tools").items()
}


def test_every_console_script_goes_through_start() -> None:
    """One place handles the reader leaving and user errors: every console script of every
    package is mwm_common.start:main, named as a node or a tool."""
    assert {"mwm-sim", "mwm-analyze", "mwm-graph", "can_hub", "mwm-hst-design"} <= set(TOOLS)
    for pkg, cfg in CFGS.items():
        nodes = _group(cfg, "mwm_common.nodes")
        tools = _group(cfg, "mwm_common.tools")
        for name, target in _group(cfg, "console_scripts").items():
            assert target == "mwm_common.start:main", f"{pkg}: {name} = {target}"
            assert (name in nodes) != (name in tools), f"{pkg}: {name} is no node or tool"
    # and the installed metadata says the same (setup.sh was run after the last edit)
    installed = {ep.name: ep.value for ep in entry_points(group="mwm_common.tools")}
    assert installed == {name: target for name, (_pkg, target) in TOOLS.items()}


class _Parsed(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        self.parser = parser


def tool_parser(name: str, monkeypatch: pytest.MonkeyPatch) -> argparse.ArgumentParser:
    """The argparse parser a tool's main builds (caught when it starts parsing)."""
    from importlib import import_module

    module, func = TOOLS[name][1].split(":")
    fn: Callable[..., Any] = getattr(import_module(module), func)

    def catch(self: argparse.ArgumentParser, *_a: Any, **_k: Any) -> Any:
        raise _Parsed(self)

    with monkeypatch.context() as m:
        m.setattr(argparse.ArgumentParser, "parse_known_args", catch)
        m.setattr(sys, "argv", [name])
        with pytest.raises(_Parsed) as got:
            fn()
    return got.value.parser


@pytest.mark.parametrize("name", sorted(TOOLS))
def test_every_option_has_help(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    parser = tool_parser(name, monkeypatch)
    assert options_without_help(parser) == []


NODE_SCHEMAS = {  # a node's --help lists the parameters of its schema
    "plant_node": "mwm_plant.node_params",
    "controller_node": "mwm_hst_controller.control.params",
    "can_bridge_node": "mwm_can_bridge.params",
    "driver_node": "mwm_cycles.driver_params",
    "recorder_node": "mwm_bringup.recorder_params",
    "desk_node": "mwm_desk.params",
    "foxglove_node": "mwm_foxglove.params",
}
# node processes without parameters of their own: the nodes they hold have theirs
NO_SCHEMA = {"composition"}


def test_every_node_parameter_has_help() -> None:
    from importlib import import_module

    nodes = {name for cfg in CFGS.values() for name in _group(cfg, "mwm_common.nodes")}
    assert nodes == set(NODE_SCHEMAS) | NO_SCHEMA
    for node, module in NODE_SCHEMAS.items():
        schema = import_module(module).SCHEMA
        assert schema.node_name == node
        assert [p.key for p in schema.params if not p.doc.strip()] == [], node


def _options(parser: argparse.ArgumentParser) -> list[str]:
    out = []
    for action in parser._actions:  # noqa: SLF001
        if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
            for sub in action.choices.values():
                out += _options(sub)
        elif action.help != argparse.SUPPRESS and action.option_strings:
            out += [o for o in action.option_strings if o.startswith("--") and o != "--help"]
    return out


def _in_code(option: str, text: str) -> bool:
    """``option`` inside inline code of ``text`` (`--can-channel C`, `--a/--can-channel`)."""
    return re.search(rf"`[^`\n]*(?<![\w-]){re.escape(option)}(?![\w-])[^`\n]*`", text) is not None


README_OF = {"mwm_bringup": "src/mwm_bringup/README.md"}


@pytest.mark.parametrize("name", sorted(n for n, (p, _t) in TOOLS.items() if p in README_OF))
def test_the_bringup_readme_lists_every_option(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """src/mwm_bringup/README.md has a section per console script with all its options."""
    text = (WORKSPACE.repo / README_OF[TOOLS[name][0]]).read_text(encoding="utf-8")
    sections = re.split(r"^## ", text, flags=re.M)
    section = next((s for s in sections if s.startswith(name)), "")
    assert section, f"no section '## {name}'"
    missing = [o for o in _options(tool_parser(name, monkeypatch)) if not _in_code(o, section)]
    assert missing == [], f"## {name} does not document {missing}"


def _start_all(
    commands: list[list[str]], env: dict[str, str] | None = None
) -> list[subprocess.Popen[str]]:
    return [
        subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        for cmd in commands
    ]


def test_a_reader_that_leaves_ends_a_tool_quietly() -> None:
    """`mwm-sim list | head -0`, `mwm-hst-design --help | head -0` and a node's: the reader is gone
    before the command writes; no traceback, exit 141 (as SIGPIPE in a shell). Every other
    console script goes the same way (mwm_common.start, test above). With PYTHONUNBUFFERED=1
    every print reaches the pipe at once, so `mwm-sim list` runs that way too (argparse's
    --help would swallow the error itself there and exit 0)."""
    buffered = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    sim = str(WORKSPACE.executable("mwm_cycles", "mwm-sim"))
    runs = [
        ([sim, "list"], buffered),
        ([sim, "list"], {**buffered, "PYTHONUNBUFFERED": "1"}),
        ([str(WORKSPACE.executable("mwm_plant", "mwm-hst-design")), "--help"], buffered),
        ([str(WORKSPACE.executable("mwm_bringup", "recorder_node")), "--help"], buffered),
    ]
    procs = []
    for cmd, env in runs:
        (p,) = _start_all([cmd], env)
        assert p.stdout is not None
        p.stdout.close()  # at once: Python has not even started in the child
        procs.append(p)
    for (cmd, env), p in zip(runs, procs, strict=True):
        assert p.stderr is not None
        err = p.stderr.read()
        assert (p.wait(timeout=60), err) == (EXIT_BROKEN_PIPE, ""), (
            cmd,
            env.get("PYTHONUNBUFFERED"),
        )


WRAPPER = """#!/bin/sh
# {name}: on PATH as install/{pkg}/bin/{name} after `source ros2_ws/install/setup.bash`, it runs
# the console script `ros2 run {pkg} {name}` starts (install/{pkg}/lib/{pkg}/{name}).
# Run from the source tree (src/{pkg}/bin/{name}) it runs the same from the workspace's build
# through ros2_ws/ros2run, which sources the workspace and says so when it is not built yet.
here="$(dirname "$0")"
if [ -x "$here/../lib/{pkg}/{name}" ]; then
    exec "$here/../lib/{pkg}/{name}" "$@"
fi
exec "$here/../../../ros2_ws/ros2run" {pkg} {name} "$@"
"""


def test_bin_wrappers_run_from_the_source_tree(tmp_path: Path) -> None:
    """src/PKG/bin/NAME works as it is (through ros2_ws/ros2run); without a built workspace it
    says what to run. Every wrapper is the same script for its package and name."""
    wrappers = sorted(SRC.glob("*/bin/*"))
    assert {w.name for w in wrappers} >= {"mwm-sim", "mwm-graph", "mwm-analyze"}
    for w in wrappers:
        pkg = w.parent.parent.name
        assert w.read_text() == WRAPPER.format(pkg=pkg, name=w.name), w
        assert os.access(w, os.X_OK) and w.name in TOOLS and TOOLS[w.name][0] == pkg, w
    res = subprocess.run(
        [str(SRC / "mwm_bringup" / "bin" / "mwm-graph"), "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0 and res.stdout.startswith("usage: mwm-graph"), res.stderr
    # a copy of the tree without ros2_ws/install, in a shell that did not source it
    (tmp_path / "ros2_ws").mkdir()
    shutil.copy(WORKSPACE.ws / "ros2run", tmp_path / "ros2_ws")
    (tmp_path / "src" / "mwm_cycles" / "bin").mkdir(parents=True)
    shutil.copy(SRC / "mwm_cycles" / "bin" / "mwm-sim", tmp_path / "src" / "mwm_cycles" / "bin")
    env = {k: v for k, v in os.environ.items() if k != "COLCON_PREFIX_PATH"}
    res = subprocess.run(
        [str(tmp_path / "src" / "mwm_cycles" / "bin" / "mwm-sim"), "list"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert res.returncode == 1 and res.stdout == ""
    assert res.stderr == "ros2run: the workspace is not built: run 'bash ros2_ws/setup.sh'\n"


# --- the CAN hub --------------------------------------------------------------------------------


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _wait(cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return cond()


@contextmanager
def _hub(*args: str) -> Iterator[tuple[subprocess.Popen[str], str]]:
    p = subprocess.Popen(
        [str(WORKSPACE.executable("mwm_can_bridge", "can_hub")), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout is not None
        yield p, p.stdout.readline()
    finally:
        if p.poll() is None:
            p.kill()
        p.wait(10)


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_can_hub_leaves_no_child_holding_the_port(how: signal.Signals) -> None:
    """SIGTERM: the hub stops its can_remote child, exit 0; SIGKILL (nothing can be done in
    the hub itself): the child dies with it. Either way the port is free again."""
    from mwm_can_bridge.hub import free_port

    port = free_port()
    with _hub("--port", str(port)) as (p, ready):
        assert ready.startswith(f"CAN hub ready: ws://127.0.0.1:{port}/"), ready
        children = _children(p.pid)
        assert len(children) == 1 and not _port_free(port)
        p.send_signal(how)
        code = p.wait(10)
        assert code == (0 if how == signal.SIGTERM else -signal.SIGKILL)
        assert _wait(lambda: not _alive(children[0])), "the hub's child is still running"
        assert _wait(lambda: _port_free(port))


def test_can_hub_port_in_use_is_one_line() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with _hub("--port", str(port)) as (p, _line):
            assert p.stderr is not None
            err = p.stderr.read()
            assert p.wait(10) == 2
    assert err == (
        f"can_hub: --port {port}: cannot listen on 127.0.0.1:{port} (Address already in use); "
        "choose another port or leave --port out for a free one\n"
    )


def test_hub_module_help() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "mwm_can_bridge.hub", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0 and res.stdout.startswith("usage: can_hub") and res.stderr == ""


# --- user errors and reports, in process (main() is what the console script runs) -------------


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _record(folder: Path, n: int = 200) -> Path:
    """A closed rosbag2 folder of n machine states at 100 Hz (fuel 1e-6 m3 per state)."""
    from rclpy.serialization import serialize_message

    from mwm_bringup.bagio import typestore
    from mwm_bringup.bagwriter import BagWriter
    from mwm_interfaces.msg import MachineState

    now = [0.0]
    w = BagWriter(folder, typestore(), flush_period_s=0.5, clock=lambda: now[0])
    topic = w.add_topic("/machine_state", "mwm_interfaces/msg/MachineState")
    w.start()
    for k in range(n):
        now[0] = k * 0.01
        m = MachineState()
        m.sim_time = k * 0.01
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 10_000_000, 1_000_000_000)
        m.fuel_used = k * 1e-6
        w.write(topic, k * 10_000_000, serialize_message(m))
    w.close()
    return folder


def test_analyze_reads_the_mcap_file_itself(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`mwm-analyze bag.mcap`: the file alone (moved out of its folder, no metadata.yaml) is a
    recording; anything else is one line naming it, exit 2."""
    import json

    from mwm_bringup.analysis import main as analyze

    bag = _record(tmp_path / "rec")
    alone = tmp_path / "alone"
    alone.mkdir()
    mcap = alone / "bag.mcap"
    shutil.move(str(next(bag.glob("*.mcap"))), mcap)
    assert analyze([str(mcap), "--json", "--no-plots"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["fuel_l"] == pytest.approx(199 * 1e-6 * 1e3)  # 199 steps of 1e-6 m3
    assert (alone / "analysis" / "timeseries.csv").is_file()
    text = tmp_path / "notes.txt"
    text.write_text("not a recording\n")
    empty = tmp_path / "empty"
    empty.mkdir()
    reads = "; mwm-analyze reads a rosbag2 folder (metadata.yaml + .mcap) or an .mcap file"
    for target, problem in (
        (text, "not an MCAP file (it starts with b'not a re')" + reads),
        (tmp_path / "nothing", "no such file or folder" + reads),
        (empty, "not a rosbag2 folder (no metadata.yaml, no .mcap)"),
        (bag, "metadata.yaml names missing files"),  # its MCAP was moved away above
    ):
        assert analyze([str(target), "--no-plots"]) == 2
        line = _one_line(capsys.readouterr().err)
        assert line.startswith(f"mwm-analyze: {target}") and problem in line, line


def _has_parquet() -> bool:
    import importlib.util

    return any(importlib.util.find_spec(m) for m in ("pyarrow", "fastparquet"))


def test_parquet_is_written_or_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--parquet writes timeseries.parquet where pyarrow is installed; without it one line
    says how to get it and that CSV works, before any work is done (exit 2)."""
    from mwm_bringup.analysis import main as analyze
    from mwm_common.cli import run_tool
    from mwm_cycles.cycles.cli import main as sim

    bag = _record(tmp_path / "rec", n=20)
    out = tmp_path / "sim"
    code_a = run_tool("mwm-analyze", lambda: analyze([str(bag), "--parquet", "--no-plots"]))
    code_s = sim(["run", "kick_down", "--parquet", "--no-plots", "--out", str(out), "--json"])
    if _has_parquet():
        assert (code_a, code_s) == (0, 0)
        assert (bag / "analysis" / "timeseries.parquet").is_file()
        assert (out / "timeseries.parquet").is_file()
        return
    err = capsys.readouterr().err.strip().splitlines()
    assert (code_a, code_s) == (2, 2) and len(err) == 2, err
    for line, who in zip(err, ("mwm-analyze", "mwm-sim"), strict=True):
        assert line.startswith(f"{who}: --parquet: parquet needs pyarrow")
        assert "pip install pyarrow" in line and "CSV" in line
    assert not (bag / "analysis").exists() and not out.exists()  # refused before any work


LINE = re.compile(r"^  (.+?)\s{2,}(.+?)  \[(\w+)\]$", re.M)
"""mwm-hst-design's line: '  <name in words>  <value> <unit>  [<key>]'."""


def test_hst_design_prints_words_units_and_its_inputs(capsys: pytest.CaptureFixture[str]) -> None:
    from mwm_plant.physics.design import main as design

    assert design(["--grade-pct", "25", "--vmax-kmh", "35", "--payload-kg", "500"]) == 0
    out = capsys.readouterr().out
    # the demands echoed, as given
    assert "--grade-pct 25 --vmax-kmh 35 --adhesion 0.6 --payload-kg 500" in out
    rows = {k: (what, value) for what, value, k in LINE.findall(out)}
    assert rows["grade_pct"] == ("grade ability demand delta", "25 %")
    assert rows["v_max_kmh"] == ("maximum vehicle speed demand v_max", "35 km/h")
    assert rows["r_hst"][0] == "(3.5) HST ratio range per gear R_HST"
    assert rows["r_gm"][0] == "(3.4) ratio range of gearbox and HST together R_GM"
    # (3.5) with Z = 2 gears: R_HST = sqrt(R_GM), as printed
    assert float(rows["r_hst"][1]) == pytest.approx(float(rows["r_gm"][1]) ** 0.5, rel=1e-3)
    assert rows["tractive_force_n"][1].endswith(" N")
    # the loaded mass is the plant's body mass + the payload
    mass = float(rows["mass_kg"][1].split()[0])
    assert design(["--json"]) == 0
    import json

    assert mass == pytest.approx(json.loads(capsys.readouterr().out)["input"]["mass_kg"] + 500)
    assert design(["--vmax-kmh", "0"]) == 2
    assert _one_line(capsys.readouterr().err) == (
        "mwm-hst-design: --vmax-kmh: 0.0 is out of range in [1, 200]"
    )


# --- user errors caught before any node starts or any long work (issue 13) --------------------

MCAP_MAGIC = b"\x89MCAP0\r\n"  # the first bytes of every MCAP file


@pytest.fixture
def no_long_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """A tripwire: starting the graph or running a test fails the test (the checks come first)."""
    import mwm_bringup.run
    import mwm_bringup.testbench

    def started(*_a: Any, **_k: Any) -> Any:
        raise AssertionError("the long work started before the arguments were checked")

    monkeypatch.setattr(mwm_bringup.run, "run_graph", started)
    monkeypatch.setattr(mwm_bringup.testbench, "run_test", started)


def _user_errors(tmp_path: Path) -> list[tuple[str, Callable[[], int], str]]:
    from mwm_bringup.analysis import main as analyze
    from mwm_bringup.faultcli import main as fault
    from mwm_bringup.run import main as graph
    from mwm_bringup.testbench import main as mwm_test
    from mwm_cycles.cycles.cli import main as sim
    from mwm_cycles.cycles.explain import main as explain
    from mwm_cycles.cycles.plotcli import main as plot

    mcap = tmp_path / "bag_0.mcap"
    mcap.write_bytes(MCAP_MAGIC + bytes(range(256)))
    afile = tmp_path / "notes.txt"
    afile.write_text("a file\n")
    under_file = str(afile / "x")  # a folder that cannot be created: its parent is a file
    ns_rule = "must be '/' and names of letters, digits and '_' (not starting with a digit)"
    binary = "not a scenario: a scenario is a YAML text file (mwm-sim list), this file is binary"
    return [
        ("mwm-graph", lambda: graph(["--namespace", "bad ns"]), f"--namespace 'bad ns': {ns_rule}"),
        ("mwm-fault", lambda: fault(["inject", "edc_a.open", "--namespace", "bad ns"]), ns_rule),
        (
            "mwm-graph",
            lambda: graph(["--namespace", "m2"]),
            "must start with '/': did you mean '/m2'?",
        ),
        ("mwm-graph", lambda: graph(["--namespace", "/m2/"]), "trailing '/': did you mean '/m2'?"),
        ("mwm-graph", lambda: graph(["--duration", "-3"]), "--duration must be >= 0 s"),
        ("mwm-graph", lambda: graph(["--timeout", "-1"]), "--timeout must be > 0 s, got -1"),
        ("mwm-graph", lambda: graph(["--analyze"]), "--analyze needs --record DIR"),
        (
            "mwm-graph",
            lambda: graph(["--record", under_file]),
            f"--record {under_file}: {afile} is a file",
        ),
        ("mwm-test", lambda: mwm_test([str(mcap), "--offline"]), f"{mcap}:0: {binary}"),
        (
            "mwm-test",
            lambda: mwm_test(["--offline", "--junit", "/proc/x/j.xml"]),
            "--junit /proc/x/j.xml: cannot create files in /proc",
        ),
        (
            "mwm-test",
            lambda: mwm_test(["--offline", "--report", under_file]),
            f"--report {under_file}: {afile} is a file",
        ),
        (
            "mwm-test",
            lambda: mwm_test(["--offline", "--junit", str(tmp_path)]),
            f"--junit {tmp_path}: is a folder, not a file",
        ),
        (
            "mwm-analyze",
            lambda: analyze([str(mcap), "--out", under_file]),
            f"--out {under_file}: {afile} is a file",
        ),
        ("mwm-sim", lambda: sim(["run", str(mcap)]), f"{mcap}:0: {binary}"),
        (
            "mwm-sim",
            lambda: sim(["run", "--out", str(afile)]),
            f"--out {afile}: is a file, not a folder",
        ),
        (
            "explain",
            lambda: explain([str(mcap)]),
            f"{mcap}: not a run summary: a summary is a JSON text file",
        ),
        (
            "mwm-sim sweep",
            lambda: sim(["sweep", "mode_b", "--param", "a=1", "--workers", "-1"]),
            "argument --workers: must be >= 0 (0: the CPU count), got -1",
        ),
        (
            "mwm-sim compare",
            lambda: sim(["compare", "--workers", "-2"]),
            "argument --workers: must be >= 0 (0: the CPU count), got -2",
        ),
        (
            "mwm-plot",
            lambda: plot(["overlay", str(mcap), str(mcap)]),
            f"{mcap}: is a file; RUN is a result folder",
        ),
        (
            "mwm-fault",
            lambda: fault(["inject", "leakage.factor=-1"]),
            "fault 'leakage.factor': value -1 out of range [0, 1000]",
        ),
    ]


def test_user_errors_are_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_long_work: None
) -> None:
    """Each user error a new user met: one line '<tool>: <what is wrong>' naming the option or
    file and what is allowed, exit 2, no traceback, and nothing started (the tripwire)."""
    from mwm_common.cli import run_tool

    for tool, call, problem in _user_errors(tmp_path):
        code = run_tool(tool, call)
        line = _one_line(capsys.readouterr().err)
        assert code == 2 and line.startswith(f"{tool}: ") and problem in line, (tool, line)
        # the dimensionless unit '1' is not printed (tests/test_fault_cli.py: '%' is)
        assert not line.endswith("] 1"), line


def test_namespaces_worker_counts_and_outputs_that_are_accepted(tmp_path: Path) -> None:
    from mwm_bringup.graph import GraphConfig, namespace_problem, remappings
    from mwm_common.cli import output_problem

    # a new folder two levels down, a new file: fine, and the probe leaves nothing behind
    assert output_problem(str(tmp_path / "a" / "b"), "--out", folder=True) == ""
    assert output_problem(str(tmp_path / "j.xml"), "--junit", folder=False) == ""
    assert list(tmp_path.iterdir()) == []
    from mwm_cycles.cycles.cli import build_parser
    from mwm_cycles.cycles.study import executor

    for ns in ("", "/", "/m2", "/site_1/m2", "/_x"):
        assert namespace_problem(ns) == "", ns
    for ns in ("m2", "/2m", "//m2", "/m-2", "/m2/", "/a b", "/ä"):
        assert namespace_problem(ns).startswith(f"namespace {ns!r}: "), ns
    assert remappings(GraphConfig(namespace="/m2").namespace) == [("/clock", "/m2/clock")]
    with pytest.raises(ValueError, match="must start with '/'"):
        GraphConfig(namespace="m2")  # the launch file's path: the same check
    # --workers 0 is the CPU count, as --help says (a pool of that many processes)
    args = build_parser().parse_args(["compare", "--workers", "0"])
    assert args.workers == 0
    with executor(None, args.workers) as ex:
        assert ex._max_workers == (os.cpu_count() or 1)  # type: ignore[attr-defined]


def test_help_descriptions_are_plain_text(monkeypatch: pytest.MonkeyPatch) -> None:
    """--help shows the module docstring's first line without reStructuredText quoting."""
    for name in sorted(TOOLS):
        description = tool_parser(name, monkeypatch).description or ""
        assert "``" not in description and ":mod:" not in description, (name, description)
    graph = tool_parser("mwm-graph", monkeypatch).description
    assert graph == "mwm-graph: start the node graph of launch/mwm_graph.launch.py as processes."
