"""`run_node`: the one entry-point shape of every node of the graph.

    def main(args: list[str] | None = None) -> int:
        return run_node("plant_node", PlantNode, args)

- `rclpy.init` failures caused by the user (a parameter file that does not parse), errors while
  the node is built (`UserError`, `ValueError`, `OSError`, rclpy's parameter exceptions such as
  `-p rate_hz:=fast` for a double) and a `UserError` raised later print ONE line,
  ``<node>: <what is wrong>``, to stderr and return exit code 2; no traceback.
- Parameters given (``-p``, ``--params-file``) but not declared by the node are refused the same
  way, naming the closest declared name (a misspelt ``-p lockstp:=true`` must not run silently).
- SIGINT / SIGTERM and Ctrl-C are a clean stop, exit code 0 and no traceback, whenever they come
  (`mwm_common.shutdown`; from the first instant when the node runs through `mwm_common.start`):
  before ``rclpy.init`` nothing is started, while the node is built it is not spun, later
  rclpy's handlers end the spin; then the node is destroyed and rclpy shut down. A second signal
  while it stops changes nothing. `SystemExit(code)` raised by a node callback ends the node with
  that code.

`counting(gaps, callback)` wraps a subscription callback so that messages lost before it (DDS
queue overflow under a flood) are counted in a `mwm_common.counters.SequenceGaps`; report
``gaps.received`` / ``gaps.lost`` in the node's diagnostics.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterator
from typing import Any

import rclpy
import yaml
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .counters import SequenceGaps
from .errors import EXIT_USER_ERROR, UserError, unknown_keys_message
from .shutdown import ignore_stop_signals, install_stop_handlers, stop_requested

# parameters every rclpy node may receive without declaring them itself
_ALWAYS_ALLOWED = re.compile(r"^(use_sim_time|start_type_description_service|qos_overrides\..*)$")


def init_error_text(exc: BaseException) -> str:
    """rcl's init error without its C source locations, e.g. "Couldn't parse params file:
    '--params-file bad.yaml'. Error: Error parsing a event near line 3"."""
    text = str(exc).replace("failed to initialize rcl: ", "")
    text = re.sub(r",? at /[^,]*?\.c:\d+", "", text)
    return " ".join(text.split())


def undeclared_parameters(node: Node) -> list[str]:
    """Names given to the node (command line or parameter file) that it did not declare."""
    overrides = getattr(node, "_parameter_overrides", {})
    return sorted(
        name
        for name in overrides
        if not node.has_parameter(name) and not _ALWAYS_ALLOWED.match(name)
    )


def check_declared(node: Node) -> None:
    """UserError naming every parameter given to ``node`` that it does not declare."""
    unknown = undeclared_parameters(node)
    if unknown:
        known = [n for n in node._parameters if not _ALWAYS_ALLOWED.match(n)]  # noqa: SLF001
        raise UserError(unknown_keys_message("parameter", unknown, known))


def params_file_errors(args: list[str] | None) -> str | None:
    """The first problem with a ``--params-file`` of ``args`` (missing, unreadable, not YAML, not a
    mapping), as one line naming the file and the line; None when all of them load. Checked before
    rclpy.init, whose own parser prints a bare C-level error line first."""
    argv = list(sys.argv if args is None else args)
    files = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]
    for path in files:
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except OSError as exc:
            return f"Couldn't parse params file {path}: {exc.strerror or exc}"
        except yaml.YAMLError as exc:
            # an unclosed bracket is found at the end of the file: name the line it opened on
            mark = getattr(exc, "context_mark", None) or getattr(exc, "problem_mark", None)
            where = f" line {mark.line + 1}:" if mark is not None else ""
            problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
            return f"Couldn't parse params file {path}:{where} not valid YAML ({problem})"
        if data is not None and not isinstance(data, dict):
            return (
                f"Couldn't parse params file {path}: must be a mapping of node names to "
                "ros__parameters"
            )
    return None


def stopping() -> bool:
    """A stop signal came, or the ROS context is down (rclpy's handlers shut it down)."""
    return stop_requested() is not None or not rclpy.ok()


def run_node(
    name: str,
    make_node: Callable[[], Node],
    args: list[str] | None = None,
    spin: Callable[[Node], None] | None = None,
    help_text: Callable[[], str] | None = None,
) -> int:
    """Initialise rclpy, build the node, spin it until shutdown; return the exit code.
    ``help_text``: printed for ``-h`` / ``--help`` (before any ``--ros-args``), exit 0."""
    return run_nodes(
        name,
        lambda: iter([make_node()]),
        args,
        lambda nodes: (spin or rclpy.spin)(nodes[0]),
        help_text,
    )


def run_nodes(
    name: str,
    make_nodes: Callable[[], Iterator[Node]],
    args: list[str] | None = None,
    spin: Callable[[list[Node]], None] | None = None,
    help_text: Callable[[], str] | None = None,
    *,
    ros_signals: bool = True,
) -> int:
    """`run_node` for several nodes in one process (``mwm_bringup.compose``): ``make_nodes``
    yields them one by one (each checked for undeclared parameters as it comes; those built
    are destroyed whatever happens), ``spin`` spins the list. ``ros_signals=False``: rclpy
    installs no signal handlers; a stop signal is only booked (`stopping` tells it) and
    ``spin`` must return on it (no callback then runs on a context already shut down)."""
    if help_text is not None and wants_help(args):
        print(help_text(), end="")
        return 0
    install_stop_handlers()  # before rclpy.init: a SIGTERM now must not end the process (143)
    problem = params_file_errors(args)
    if problem is not None:
        print(f"{name}: {problem}", file=sys.stderr)
        return EXIT_USER_ERROR
    if stop_requested() is not None:
        return 0  # stopped while Python was importing: nothing started yet
    try:
        if ros_signals:
            rclpy.init(args=args)
        else:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # RCLError: e.g. a parameter file that does not parse
        print(f"{name}: {init_error_text(exc)}", file=sys.stderr)
        return EXIT_USER_ERROR
    nodes: list[Node] = []
    code = 0
    try:
        # made now: rclpy.spin() / spin_once() would make it on first use, and fail noisily
        # (in Executor.__del__) if a signal had shut the context down just before
        rclpy.get_global_executor()
        try:
            if not stopping():
                for node in make_nodes():
                    nodes.append(node)
                    check_declared(node)
                    if stopping():
                        break
        except (ValueError, OSError, ParameterException) as exc:
            if stopping():  # the context went down under the constructor: not the user's
                raise ExternalShutdownException() from exc
            # while the node is built these are the user's: a bad value, a missing file
            raise UserError(one_line(exc)) from exc
        if nodes and not stopping():
            (spin or (lambda ns: rclpy.spin(ns[0])))(nodes)
    except UserError as exc:
        print(f"{name}: {one_line(exc)}", file=sys.stderr)
        code = EXIT_USER_ERROR
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # RCLError from the constructor, spin or a callback (a publisher's or timer's context
        # is invalid) when a signal shut the context down meanwhile: a clean stop
        if not stopping():
            raise
    finally:
        for node in reversed(nodes):
            try:
                node.destroy_node()
            except (KeyboardInterrupt, ExternalShutdownException, RuntimeError):
                pass
        rclpy.try_shutdown()
        ignore_stop_signals()
    return code


def wants_help(args: list[str] | None) -> bool:
    """``-h`` or ``--help`` among the arguments before ``--ros-args``."""
    argv = list(sys.argv[1:] if args is None else args)
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    return "-h" in argv or "--help" in argv


def one_line(exc: BaseException) -> str:
    """The exception's message on one line."""
    return " ".join(str(exc).split()) or type(exc).__name__


_MESSAGE_INFO = [True]  # False: one-argument callbacks (set_message_info)


def set_message_info(on: bool) -> None:
    """Whether `counting` makes two-argument callbacks (message info: sequence numbers, the
    default) or one-argument ones, for an executor that passes no message info (rclpy 7.1's
    EventsExecutor fails on a two-argument callback): then only the received messages are
    counted, never a loss. Set before the nodes are built."""
    _MESSAGE_INFO[0] = bool(on)


def counting(
    gaps: SequenceGaps,
    callback: Callable[[Any], None],
    publishers: Callable[[], int] = lambda: 1,
) -> Callable[..., None]:
    """A two-argument subscription callback that books each message's publication sequence number
    in ``gaps`` (messages lost in DDS queues under a flood) and then calls ``callback(msg)``.
    ``publishers``: the topic's publisher count (e.g. ``lambda: sub.get_publisher_count()``)."""

    def on_message(msg: Any, info: Any) -> None:
        seq = info.get("publication_sequence_number") if isinstance(info, dict) else None
        gaps.add(seq, publishers())
        callback(msg)

    def on_message_only(msg: Any) -> None:
        gaps.add(None, publishers())
        callback(msg)

    return on_message if _MESSAGE_INFO[0] else on_message_only
