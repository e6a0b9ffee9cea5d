"""can_bridge_node refuses a wrong configuration at the edge: each case starts the node as a
process and expects ONE line naming the key (and what is allowed), exit code 2, no traceback,
and no CAN traffic (the bus is never opened: interface ``virtual`` would accept anything)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

# (id, -p overrides or params-file text, words the one line must contain)
CASES: list[tuple[str, list[str] | str, list[str]]] = [
    ("ecu_address", ["ecu_address:=999"], ["ecu_address", "999", "-1..253"]),
    ("engine_address", ["engine_address:=254"], ["engine_address", "0..253"]),
    ("rx_period", ["rx_period_ms.HCMD1:=-10"], ["rx_period_ms.HCMD1", "[1, 10000]"]),
    ("timeout_periods_0", ["command_timeout_periods:=0.0"], ["command_timeout_periods", "[1, "]),
    ("timeout_periods_neg", ["command_timeout_periods:=-1"], ["command_timeout_periods"]),
    ("bitrate_cli", ["bitrate:=fast"], ["bitrate", "integer", "'fast'"]),
    ("mode", ["mode:=ecuu"], ["mode", "'ecuu'", "ecu, mirror"]),
    ("can_kwargs", ["can_kwargs:='{bad'"], ["can_kwargs", "JSON"]),
    ("can_kwargs_list", ["can_kwargs:='[1, 2]'"], ["can_kwargs", "JSON object"]),
    ("name", ["engine_name:=0xZZ"], ["engine_name", "64-bit", "NAME"]),
    ("interface", ["interface:=nosuch"], ["interface", "'nosuch'", "socketcan"]),
    ("diagnostics_period", ["diagnostics_period:=0.0"], ["diagnostics_period", "[0.05, 60]"]),
    ("same_address", ["transmission_address:=0"], ["transmission_address", "address 0"]),
    ("unknown_cli", ["ecu_adress:=39"], ["unknown parameter 'ecu_adress'", "ecu_address"]),
    (
        "unknown_file",
        "/**:\n  ros__parameters:\n    bitrat: 250000\n    rx_period_ms:\n      HCMD9: 10.0\n",
        ["unknown parameters", "'bitrat'", "'rx_period_ms.HCMD9'"],
    ),
    (
        "bitrate_file",
        "/**:\n  ros__parameters:\n    bitrate: fast\n",
        ["bitrate", "integer", "'fast'"],
    ),
    (
        "rx_period_file",
        "/**:\n  ros__parameters:\n    rx_period_ms:\n      HCMD1: -10\n",
        ["rx_period_ms.HCMD1", "-10"],
    ),
    (
        "yaml_syntax",
        "/**:\n  ros__parameters:\n    bitrate: [250000\n    mode: ecu\n",
        ["params", "file", "line"],
    ),
]


@pytest.mark.parametrize("overrides,expect", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_configuration_error_is_one_line_exit_2(
    workspace: Workspace,
    procs: ProcessGroup,
    tmp_path: Path,
    overrides: list[str] | str,
    expect: list[str],
) -> None:
    args = [str(workspace.executable("mwm_can_bridge", "can_bridge_node")), "--ros-args"]
    args += ["-p", "interface:=virtual", "-p", "channel:=mwm_config_test"]
    if isinstance(overrides, str):
        path = tmp_path / "bridge.yaml"
        path.write_text(overrides)
        args += ["--params-file", str(path)]
    else:
        for o in overrides:
            args += ["-p", o]
    proc = procs.spawn(args, name="can_bridge_node")
    assert proc.wait(30) == 2, proc.output
    # every parameter is checked before the node logs anything (no parameter dump, no
    # "J1939 bridge on"): the error is its only output line
    errors = proc.lines
    assert len(errors) == 1 and errors[0].startswith("can_bridge_node: "), proc.output
    for word in expect:
        assert word in errors[0], errors[0]
    assert "Traceback" not in proc.output
    assert "J1939 bridge on" not in proc.output  # refused before the bus was opened


def test_valid_configuration_starts(workspace: Workspace, procs: ProcessGroup) -> None:
    """The installed parameter file with integers where doubles are declared (-p ...:=10)."""
    share = workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge"
    args = [str(workspace.executable("mwm_can_bridge", "can_bridge_node")), "--ros-args"]
    args += ["--params-file", str(share / "config" / "can_bridge.yaml")]
    args += ["-p", "interface:=virtual", "-p", "channel:=mwm_config_ok"]
    args += ["-p", "rx_period_ms.HCMD1:=20", "-p", "command_timeout_periods:=4"]
    proc = procs.spawn(args, name="can_bridge_node")
    proc.wait_for_line("J1939 bridge on", timeout=30)
    assert "rx_period_ms.HCMD1: 20" in proc.output
    assert proc.stop() == 0
    assert "Traceback" not in proc.output
