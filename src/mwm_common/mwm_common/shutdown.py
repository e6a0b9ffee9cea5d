"""SIGINT and SIGTERM as a request to stop, from a node's first instant to its last (no ROS).

Without this a node dies of a SIGTERM that comes before rclpy installs its handlers (exit 143:
Python imports and rclpy.init take 0.5-2 s), and a SIGINT raises ``KeyboardInterrupt`` wherever
the main thread happens to be: in an import, in a callback, inside ``destroy_node()`` while a
second SIGINT arrives (Ctrl-C under ``ros2 launch``). With `install_stop_handlers` a signal only
books the request; `run_node` checks it before ``rclpy.init``, before the node is built and
before the spin. ``rclpy.init`` installs rclpy's handlers over these: they shut the ROS context
down (which ends the spin) and then call these; ``rclpy.shutdown`` puts these back.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable
from types import FrameType

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)
# what stops a tool that must clean up (mwm-graph and its nodes): a closed terminal too
TOOL_STOP_SIGNALS: tuple[signal.Signals, ...] = (*STOP_SIGNALS, signal.SIGHUP)

_requested: list[int] = []  # the signals received, in order


def _book(signum: int, _frame: FrameType | None) -> None:
    _requested.append(signum)


def install_stop_handlers() -> bool:
    """From now on SIGINT and SIGTERM request a stop (`stop_requested`) and do nothing else.
    Only the main thread can install signal handlers: elsewhere this does nothing and returns
    False."""
    if threading.current_thread() is not threading.main_thread():
        return False
    for sig in STOP_SIGNALS:
        signal.signal(sig, _book)
    return True


def ignore_stop_signals(signals: tuple[signal.Signals, ...] = STOP_SIGNALS) -> None:
    """The node has stopped: from now on SIGINT and SIGTERM (``signals``) are ignored. Otherwise
    Python's finalisation would put the default actions back, and a late signal (the second
    Ctrl-C under ``ros2 launch``) would end the process with -2 / -15 instead of its exit code."""
    if threading.current_thread() is threading.main_thread():
        for sig in signals:
            signal.signal(sig, signal.SIG_IGN)


def restore_default_signals(signals: tuple[signal.Signals, ...] = STOP_SIGNALS) -> None:
    """Python's own SIGINT (``KeyboardInterrupt``) and SIGTERM (the process ends; also any other
    of ``signals``) again: for a command-line tool, which `mwm_common.start` also starts."""
    if threading.current_thread() is threading.main_thread():
        for sig in signals:
            handler = signal.default_int_handler if sig == signal.SIGINT else signal.SIG_DFL
            signal.signal(sig, handler)


def _interrupt(_signum: int, _frame: FrameType | None) -> None:
    ignore_stop_signals(TOOL_STOP_SIGNALS)  # one interrupt: the clean-up it starts runs to its end
    raise KeyboardInterrupt


def interrupt_on_stop_signals() -> None:
    """For a tool that must clean up (mwm-graph stopping its nodes): SIGINT, SIGTERM and SIGHUP
    raise ``KeyboardInterrupt`` in the main thread as Ctrl-C does, once; later ones are ignored
    until `restore_default_signals` (``TOOL_STOP_SIGNALS``)."""
    if threading.current_thread() is threading.main_thread():
        for sig in TOOL_STOP_SIGNALS:
            signal.signal(sig, _interrupt)


def stop_requested() -> int | None:
    """The first stop signal received since the handlers were installed, or None."""
    return _requested[0] if _requested else None


def term_with_parent() -> Callable[[], None] | None:
    """Linux: a function for ``Popen(preexec_fn=...)`` after which the child gets SIGTERM when
    this process dies, however it dies (SIGKILL too), so that no child outlives it (the setting
    stays across exec). Resolved here, in the parent: between fork and exec the child only
    calls it. None where there is no prctl."""
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return None
    parent = os.getpid()

    def preexec() -> None:  # pragma: no cover - runs in the child
        prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG (linux/prctl.h)
        if os.getppid() != parent:  # the parent died before prctl took effect
            os.kill(os.getpid(), signal.SIGTERM)

    return preexec
