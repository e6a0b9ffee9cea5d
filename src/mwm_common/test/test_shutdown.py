"""mwm_common.shutdown / mwm_common.start: a stop signal is booked, not raised, not fatal."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import pytest

from mwm_common import shutdown


@pytest.fixture
def restored_handlers() -> Iterator[None]:
    saved = {sig: signal.getsignal(sig) for sig in shutdown.TOOL_STOP_SIGNALS}
    booked = list(shutdown._requested)  # noqa: SLF001
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)
        shutdown._requested[:] = booked  # noqa: SLF001


@pytest.mark.usefixtures("restored_handlers")
def test_signals_are_booked_in_order() -> None:
    shutdown._requested.clear()  # noqa: SLF001
    assert shutdown.install_stop_handlers()
    assert shutdown.stop_requested() is None
    os.kill(os.getpid(), signal.SIGTERM)  # would end the process (143) without the handler
    os.kill(os.getpid(), signal.SIGINT)  # would raise KeyboardInterrupt
    assert shutdown.stop_requested() == signal.SIGTERM
    assert shutdown._requested == [signal.SIGTERM, signal.SIGINT]  # noqa: SLF001


@pytest.mark.usefixtures("restored_handlers")
def test_after_the_stop_signals_are_ignored() -> None:
    """Ignored, not handled: Python's finalisation puts the default action back for signals it
    handles (a late SIGINT would end the process with -2), not for ignored ones."""
    shutdown.install_stop_handlers()
    shutdown.ignore_stop_signals()
    assert [signal.getsignal(s) for s in shutdown.STOP_SIGNALS] == [signal.SIG_IGN] * 2


@pytest.mark.usefixtures("restored_handlers")
def test_a_tool_is_interrupted_once_then_stops_in_peace() -> None:
    """mwm-graph's stop: the first of SIGINT/SIGTERM/SIGHUP raises KeyboardInterrupt, the ones
    during the clean-up are ignored, and afterwards Python's defaults are back."""
    shutdown.interrupt_on_stop_signals()
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGHUP)  # would end the process without the handler
    os.kill(os.getpid(), signal.SIGTERM)  # during the clean-up: ignored, nothing raised
    os.kill(os.getpid(), signal.SIGINT)
    shutdown.restore_default_signals(shutdown.TOOL_STOP_SIGNALS)
    assert [signal.getsignal(s) for s in shutdown.TOOL_STOP_SIGNALS] == [
        signal.default_int_handler,
        signal.SIG_DFL,
        signal.SIG_DFL,
    ]


@pytest.mark.usefixtures("restored_handlers")
def test_handlers_only_from_the_main_thread() -> None:
    import threading

    result: list[bool] = []
    t = threading.Thread(target=lambda: result.append(shutdown.install_stop_handlers()))
    t.start()
    t.join()
    assert result == [False]


def test_sigterm_during_a_slow_import_is_no_death() -> None:
    """A process that installs the handlers and then is SIGTERMed while busy exits normally."""
    code = textwrap.dedent(
        """
        import os, signal, sys
        from mwm_common.shutdown import install_stop_handlers, stop_requested
        install_stop_handlers()
        os.kill(os.getpid(), signal.SIGTERM)
        sum(range(10**6))  # still running: the signal was only booked
        print("stopped by", stop_requested())
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"stopped by {int(signal.SIGTERM)}"


def test_start_refuses_an_unknown_executable_name() -> None:
    code = "import sys; from mwm_common.start import main; sys.argv[0] = 'no_such_node'; "
    code += "sys.exit(main())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip() == (
        "no_such_node: not a node executable (no mwm_common.nodes entry point) nor a tool "
        "(no mwm_common.tools entry point)"
    )
