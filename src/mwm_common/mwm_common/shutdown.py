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

import signal
import threading
from types import FrameType

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)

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


def ignore_stop_signals() -> None:
    """The node has stopped: from now on SIGINT and SIGTERM are ignored. Otherwise Python's
    finalisation would put the default actions back, and a late signal (the second Ctrl-C under
    ``ros2 launch``) would end the process with -2 / -15 instead of its exit code."""
    if threading.current_thread() is threading.main_thread():
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


def restore_default_signals() -> None:
    """Python's own SIGINT (``KeyboardInterrupt``) and SIGTERM (the process ends) again: for a
    command-line tool, which `mwm_common.start` also starts."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def stop_requested() -> int | None:
    """The first stop signal received since the handlers were installed, or None."""
    return _requested[0] if _requested else None
