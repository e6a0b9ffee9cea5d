"""The command-line tools' common shell: one-line usage errors, a reader that leaves (no ROS).

Every console script of the project is ``mwm_common.start:main`` (setup.cfg); for a tool
(``mwm-sim``, ``mwm-graph``, ``can_hub``, ...) it calls `run_tool` with the function named under
the ``mwm_common.tools`` entry points, so that these hold for every tool, from one place:

- ``mwm-sim list | head -1``: the reader left (``BrokenPipeError`` on stdout, also in the last
  flush at exit): no traceback, no "Exception ignored" line, the rest of the output is
  dropped, exit code 141 (128 + SIGPIPE, what the shell shows for any command the reader left).
  The tool's ``finally`` blocks still run (mwm-graph stops its nodes).
- a `UserError` the tool did not catch itself: ``<tool>: <what is wrong>``, one line, exit 2.
- Ctrl-C (``KeyboardInterrupt``): ``<tool>: interrupted``, exit 130, no traceback.
- `ArgumentParser`: argparse's, but a usage error is ONE line, ``<prog>: <what is wrong>
  (<prog> --help lists the options)``, exit 2, instead of the usage block and the message.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from .errors import EXIT_USER_ERROR, UserError

EXIT_BROKEN_PIPE = 141
"""The exit code when the reader of stdout left (128 + SIGPIPE, as a shell reports it)."""

EXIT_INTERRUPTED = 130


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit 2); its subparsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        print(
            f"{self.prog}: {' '.join(message.split())} ({self.prog} --help lists the options)",
            file=sys.stderr,
        )
        sys.exit(EXIT_USER_ERROR)


def _quiet_stdout() -> None:
    """The reader left: what is still buffered or written later goes to /dev/null (otherwise
    Python's final flush of stdout fails again and prints 'Exception ignored ...')."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        try:
            os.dup2(devnull, stream.fileno())
        except (OSError, ValueError, AttributeError):  # a replaced stream without a file
            pass
    os.close(devnull)


def _exit_code(exc: SystemExit) -> int:
    if exc.code is None:
        return 0
    if isinstance(exc.code, int):
        return exc.code
    print(exc.code, file=sys.stderr)  # sys.exit("message"): Python prints it and exits 1
    return 1


def run_tool(name: str, fn: Callable[[], Any]) -> int:
    """Run a command-line tool's ``main()`` (it reads ``sys.argv``); return its exit code."""
    try:
        try:
            result = fn()
            code = result if isinstance(result, int) else 0
        except SystemExit as exc:  # argparse's --help and errors, sys.exit in the tool
            code = _exit_code(exc)
        except UserError as exc:
            print(f"{name}: {' '.join(str(exc).split())}", file=sys.stderr)
            code = EXIT_USER_ERROR
        except KeyboardInterrupt:
            print(f"\n{name}: interrupted", file=sys.stderr)
            code = EXIT_INTERRUPTED
        sys.stdout.flush()  # here, not at exit: a reader that left is seen now
        sys.stderr.flush()
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    return code


def options_without_help(parser: argparse.ArgumentParser) -> list[str]:
    """The options and arguments of ``parser`` and of its subcommands that have no help text
    ('mwm-sim run --no-plots'); hidden ones (``help=argparse.SUPPRESS``) are allowed."""
    missing: list[str] = []
    for action in parser._actions:  # noqa: SLF001 - argparse has no public list of them
        if isinstance(action, argparse._HelpAction):  # noqa: SLF001
            continue
        if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
            for sub in action.choices.values():
                missing += options_without_help(sub)
            continue
        if action.help is None or not str(action.help).strip():
            name = action.option_strings[-1] if action.option_strings else action.dest
            missing.append(f"{parser.prog} {name}")
    return missing


def doc_line(doc: str | None) -> str:
    """The first line of a module docstring as plain text for ``--help``: reStructuredText
    quoting (```launch/x.py```, ```mwm-graph```) dropped."""
    line = (doc or "").strip().split("\n")[0]
    return re.sub(r"`+([^`]*)`+", r"\1", line)


def output_problem(path: str, option: str, *, folder: bool) -> str:
    """'' when ``path`` (a folder with ``folder``, else a file) can be written later, else one
    line naming ``option`` and what is wrong; checked before a tool's long work, so that it
    does not fail at the end. Probes the nearest existing folder with a temporary file (no
    trace left; ``os.access`` says yes to root even where nothing can be created)."""
    p = Path(path)
    if p.exists():
        if folder and not p.is_dir():
            return f"{option} {path}: is a file, not a folder"
        if not folder and p.is_dir():
            return f"{option} {path}: is a folder, not a file"
    parent = p if folder and p.is_dir() else p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f"{option} {path}: {parent} is a file, not a folder"
    try:
        fd, probe = tempfile.mkstemp(prefix=".mwm-probe-", dir=parent)
    except OSError as exc:
        return f"{option} {path}: cannot create files in {parent} ({exc.strerror})"
    os.close(fd)
    os.unlink(probe)
    return ""


def require_parquet(what: str) -> None:
    """UserError unless pandas can write parquet (pyarrow or fastparquet is installed); ``what``
    names the option that asked for it ('--parquet')."""
    if any(importlib.util.find_spec(m) is not None for m in ("pyarrow", "fastparquet")):
        return
    raise UserError(
        f"{what}: parquet needs pyarrow, which is not installed (install it into this "
        f"environment: {os.path.basename(sys.executable)} -m pip install pyarrow); "
        "without it the time series is written as CSV only (timeseries.csv: pandas.read_csv)"
    )
