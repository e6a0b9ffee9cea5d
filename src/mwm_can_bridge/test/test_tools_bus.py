"""The example ECU (examples/ecu_example.py) on a real python-can-remote hub when its loop falls
behind: a bus whose send takes 15 ms (three frames due every 10-20 ms: 45 ms per pass) for the
first 0.7 s of the drive, then a normal one. The ECU must keep reading (its reported engine
speed follows a peer that changes it every 100 ms), count the periods it skipped, and not send
the missed periods in a burst once it is fast again. Before the fix it stopped reading while
late (its speeds froze) and sent every missed period back to back afterwards."""

from __future__ import annotations

import importlib.util
import json
import sys
import threading
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import can
import pytest

from mwm_can_bridge.hub import CanHub
from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.codec import J1939Codec

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "ecu_example.py"
SEND_DELAY = 0.015  # s per frame while slow
SLOW_FOR = 0.7  # s from the first HCMD1
DRIVE = 1.2  # s: the profile forward:1.2
RPM_STEP, RPM_EVERY = 8.0, 0.1  # the peer's engine speed: +8 rpm every 0.1 s


def load_example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("ecu_example", EXAMPLE)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["ecu_example"] = mod
    spec.loader.exec_module(mod)
    return mod


class SlowSendBus:
    """A real bus whose ``send`` takes SEND_DELAY longer for SLOW_FOR s from the first HCMD1;
    records when each HCMD1 left (monotonic)."""

    def __init__(self, bus: can.BusABC, hcmd1_pf: int) -> None:
        self.bus = bus
        self.hcmd1_pf = hcmd1_pf
        self.hcmd1_sent: list[float] = []
        self.channel_info = f"slow {bus.channel_info}"

    @property
    def slow_end(self) -> float:
        return self.hcmd1_sent[0] + SLOW_FOR if self.hcmd1_sent else float("inf")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if time.monotonic() < self.slow_end:
            time.sleep(SEND_DELAY)
        self.bus.send(msg)
        if (msg.arbitration_id >> 16) & 0xFF == self.hcmd1_pf:
            self.hcmd1_sent.append(time.monotonic())

    def recv(self, timeout: float | None = None) -> can.Message | None:
        return self.bus.recv(timeout)

    def shutdown(self) -> None:
        self.bus.shutdown()


class Engine:
    """The peer: EEC1 from 0x00 every 10 ms, its engine speed 800 rpm + RPM_STEP every
    RPM_EVERY s; counts the HCMD1 frames that reach it."""

    def __init__(self, url: str, codec: J1939Codec) -> None:
        self.bus = can.Bus(interface="remote", channel=url)
        self.codec = codec
        self.hcmd1_pf = (codec.message("HCMD1").pgn >> 8) & 0xFF
        self.sent: list[tuple[float, float]] = []  # (monotonic, rpm)
        self.hcmd1_received = 0
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=f, daemon=True) for f in (self.tx, self.rx)]
        self.t0 = time.monotonic()
        for t in self.threads:
            t.start()

    def rpm_at(self, t: float) -> float:
        return 800.0 + RPM_STEP * int((t - self.t0) / RPM_EVERY)

    def tx(self) -> None:
        while not self.stop.is_set():
            now = time.monotonic()
            rpm = self.rpm_at(now)
            fid, data = self.codec.encode("EEC1", {"EngineSpeed": rpm}, source=0x00)
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
            self.sent.append((now, rpm))
            time.sleep(0.01)

    def rx(self) -> None:
        while not self.stop.is_set():
            m = self.bus.recv(0.05)
            if m is not None and (m.arbitration_id >> 16) & 0xFF == self.hcmd1_pf:
                self.hcmd1_received += 1

    def sent_before(self, t: float) -> float:
        """The speed of the last EEC1 sent before ``t``."""
        return max((rpm for ts, rpm in self.sent if ts <= t), default=float("nan"))

    def close(self) -> None:
        self.stop.set()
        for t in self.threads:
            t.join(2)
        self.bus.shutdown()


def wait_for(cond: Any, timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return bool(cond())


def test_advance_skips_missed_periods() -> None:
    """The schedule: served on time -> next period; 35 ms late on a 10 ms grid -> three
    periods skipped and the next one 5 ms ahead (never in the past, never a burst)."""
    advance = load_example().advance
    assert advance(1.0, 0.010, 1.0) == (pytest.approx(1.010), 0)
    due, missed = advance(1.0, 0.010, 1.035)
    assert (due, missed) == (pytest.approx(1.040), 3)
    due, missed = advance(1.0, 0.020, 1.040)  # exactly on a later slot: that one is past too
    assert due > 1.040 and (due, missed) == (pytest.approx(1.060), 2)


def test_ecu_keeps_reading_and_does_not_burst_when_late(
    codec: J1939Codec, capsys: pytest.CaptureFixture[str]
) -> None:
    ecu_mod = load_example()
    with CanHub() as hub:
        engine = Engine(hub.url, codec)
        slow = SlowSendBus(can.Bus(interface="remote", channel=hub.url), engine.hcmd1_pf)
        try:
            args = ecu_mod.parse_args(
                ["--dbc", find_default_dbc(), "--profile", f"forward:{DRIVE}"]
            )
            ecu = ecu_mod.Ecu(args, bus=slow)
            assert ecu.run() == 0
            sent = list(slow.hcmd1_sent)
            # every HCMD1 sent reached the peer through the hub
            assert wait_for(lambda: engine.hcmd1_received == len(sent)), (
                engine.hcmd1_received,
                len(sent),
            )
        finally:
            engine.close()
    out = capsys.readouterr().out
    lines = [json.loads(ln) for ln in out.splitlines() if ln.startswith("{")]
    states = [ln for ln in lines if ln["kind"] == "state"]
    slow_end = sent[0] + SLOW_FOR
    late = [s for s in states if 0.2 <= s["t"] and ecu.t0 + s["t"] < slow_end - 0.05]
    assert len(late) >= 3, states
    # while late the speeds are fresh: at least the speed the peer sent 0.25 s before the line
    # (the lines come from 45 ms passes, the hub adds its delay), and they change
    for s in late:
        t_abs = ecu.t0 + s["t"]
        assert s["engine_rpm"] is not None and s["engine_rpm"] >= engine.sent_before(
            t_abs - 0.25
        ), (s, engine.sent_before(t_abs - 0.25))
    assert len({s["engine_rpm"] for s in late}) >= 3, late
    # 45 ms per pass: about 3.5 of the 10 ms and 1.25 of the 20 ms periods skipped per pass
    assert late[-1]["late_periods"] >= 0.5 * (late[-1]["t"] / 0.010), late[-1]
    # the slow part sent about one HCMD1 per 45 ms pass, not one per 10 ms period
    n_slow = sum(1 for t in sent if t < slow_end)
    assert 8 <= n_slow <= SLOW_FOR / 0.030 + 1, n_slow
    # once fast again: one HCMD1 per 10 ms period at most (a burst of the ~45 missed periods
    # would put 70 or more here), and it does send
    window = 0.3
    n_after = sum(1 for t in sent if slow_end <= t < slow_end + window)
    assert 15 <= n_after <= window / 0.010 + 2, n_after
    # and the last line, after the slow part, still follows the peer
    assert states[-1]["engine_rpm"] >= engine.sent_before(ecu.t0 + states[-1]["t"] - 0.25)
