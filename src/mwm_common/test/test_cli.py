"""mwm_common.cli: what every command-line tool does when its reader leaves, on a user error, a
usage error and Ctrl-C (in a child process: the real stdout pipe and the real exit)."""

from __future__ import annotations

import argparse
import subprocess
import sys
import textwrap

import pytest

from mwm_common.cli import (
    EXIT_BROKEN_PIPE,
    ArgumentParser,
    options_without_help,
    require_parquet,
    run_tool,
)
from mwm_common.errors import UserError


def _tool(body: str, *args: str, close_stdout: bool = False) -> tuple[int, str, str]:
    """Run ``def main(): <body>`` through run_tool in a child; its exit code, stdout, stderr.
    ``close_stdout``: the reader leaves before the tool writes (``| head`` that is done)."""
    code = "import sys\nfrom mwm_common.cli import ArgumentParser, run_tool\n"
    code += "from mwm_common.errors import UserError\n"
    code += "def main():\n" + textwrap.indent(textwrap.dedent(body), "    ") + "\n"
    code += "sys.exit(run_tool('tool', main))\n"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stderr is not None
    if close_stdout:
        proc.stdout.close()  # before the child has even started Python
        err = proc.stderr.read()
        return proc.wait(timeout=60), "", err
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out, err


def test_the_reader_leaves_quietly() -> None:
    # more than a pipe buffer, written line by line, then the exit code the tool returns
    code, _, err = _tool("for i in range(100000):\n    print(i)\nreturn 0", close_stdout=True)
    assert (code, err) == (EXIT_BROKEN_PIPE, "")
    # a short output fails only in the final flush, which run_tool does itself
    code, _, err = _tool("print('one line')\nreturn 0", close_stdout=True)
    assert (code, err) == (EXIT_BROKEN_PIPE, "")


def test_finally_blocks_run_when_the_reader_leaves() -> None:
    body = """
    try:
        for i in range(100000):
            print(i)
    finally:
        print('cleaned up', file=sys.stderr)
    """
    code, _, err = _tool(body, close_stdout=True)
    # the cleanup ran (its line was written before stderr was silenced)
    assert code == EXIT_BROKEN_PIPE and err == "cleaned up\n"


def test_exit_codes_and_one_line_errors() -> None:
    assert _tool("print('ok')\nreturn 3")[:2] == (3, "ok\n")
    code, out, err = _tool("raise UserError('rate_hz: 0 is out of range [1, 1000]')")
    assert (code, out, err) == (2, "", "tool: rate_hz: 0 is out of range [1, 1000]\n")
    code, _, err = _tool("raise KeyboardInterrupt")
    assert code == 130 and err.strip() == "tool: interrupted" and "Traceback" not in err
    assert _tool("sys.exit(4)")[0] == 4
    assert _tool("return None")[0] == 0


def test_usage_error_is_one_line() -> None:
    body = """
    ap = ArgumentParser(prog='tool')
    sub = ap.add_subparsers(dest='cmd', required=True)
    run = sub.add_parser('run', help='run it')
    run.add_argument('--mode', choices=['normal', 'optimal'], help='drive mode')
    ap.parse_args()
    """
    code, out, err = _tool(body, "run", "--mode", "fast")
    assert (code, out) == (2, "")
    assert err == (
        "tool run: argument --mode: invalid choice: 'fast' (choose from normal, optimal) "
        "(tool run --help lists the options)\n"
    ) or err == (  # Python < 3.12 quotes the choices
        "tool run: argument --mode: invalid choice: 'fast' (choose from 'normal', 'optimal') "
        "(tool run --help lists the options)\n"
    )
    code, out, err = _tool(body, "--help")
    assert code == 0 and "run it" in out and err == ""


def test_options_without_help_finds_them_in_subcommands() -> None:
    ap = ArgumentParser(prog="tool")
    ap.add_argument("--good", help="has one")
    ap.add_argument("--hidden", help=argparse.SUPPRESS)
    sub = ap.add_subparsers(dest="cmd")
    p = sub.add_parser("run")
    p.add_argument("scenario")
    p.add_argument("--json", action="store_true", help="")
    assert options_without_help(ap) == ["tool run scenario", "tool run --json"]


def test_require_parquet_names_the_way_out(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    with pytest.raises(UserError) as err:
        require_parquet("--parquet")
    text = str(err.value)
    assert text.startswith("--parquet: parquet needs pyarrow")
    assert "-m pip install pyarrow" in text and "CSV" in text and "\n" not in text


def test_run_tool_in_process_returns_the_code() -> None:
    assert run_tool("tool", lambda: 5) == 5
