"""Bus tests: the resilient bus wrapper with a fake backend, and the bridge over real python-can
buses, structured like python-can's back-to-back tests: one test class parametrised over the
bus configurations available here (the python-can-remote hub always; SocketCAN vcan0 only where
the kernel has it, skipped otherwise)."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import can
import pytest

from mwm_can_bridge.hub import CanHub
from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.address_claim import ClaimState
from mwm_can_bridge.j1939.bridge import BridgeConfig, J1939Bridge
from mwm_can_bridge.j1939.bus import ResilientBus, make_bus_factory
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.ids import unpack_id
from mwm_can_bridge.j1939.mapping import Command, PlantState
from mwm_can_bridge.j1939.runner import BridgeRunner

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "ecu_example.py")


# --- ResilientBus with a fake backend ----------------------------------------------------------


class FakeBus:
    def __init__(self, log: list[str], fail_send: list[BaseException]) -> None:
        self.log = log
        self.fail_send = fail_send
        self.recv_error: BaseException | None = None
        self.channel_info = "fake"

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.fail_send:
            raise self.fail_send.pop(0)
        self.log.append("sent")

    def recv(self, timeout: float | None = None) -> can.Message | None:
        if self.recv_error is not None:
            raise self.recv_error
        return None

    def shutdown(self) -> None:
        self.log.append("shutdown")


def _enobufs() -> can.CanOperationError:
    return can.CanOperationError("Failed to transmit: No buffer space available", errno.ENOBUFS)


def test_enobufs_retried_then_dropped() -> None:
    log: list[str] = []
    fails: list[BaseException] = [_enobufs()]
    buses: list[FakeBus] = []

    def factory() -> Any:
        buses.append(FakeBus(log, fails))
        return buses[-1]

    rb = ResilientBus(factory, tx_retries=2, sleep=lambda s: None)
    assert rb.connect()
    assert rb.send(can.Message(arbitration_id=1))  # one ENOBUFS, then ok
    assert rb.counters["tx_retries_full"] == 1 and rb.counters["tx_ok"] == 1
    fails.extend([_enobufs(), _enobufs(), _enobufs()])
    assert not rb.send(can.Message(arbitration_id=1))  # still full after 2 retries: dropped
    assert rb.counters["tx_dropped_full"] == 1
    assert rb.is_up and len(buses) == 1  # a full queue is not a lost bus


def test_bus_loss_reconnect_with_backoff() -> None:
    log: list[str] = []
    t = [0.0]
    attempts: list[float] = []
    state = {"fail": 0}

    def factory() -> Any:
        attempts.append(t[0])
        if state["fail"] > 0:
            state["fail"] -= 1
            raise OSError(errno.ENODEV, "No such device")
        return FakeBus(log, [])

    connects: list[int] = []
    rb = ResilientBus(
        factory,
        backoff_initial=0.1,
        backoff_max=0.4,
        clock=lambda: t[0],
        sleep=lambda s: t.__setitem__(0, t[0] + s),
        on_connect=lambda: connects.append(1),
    )
    assert rb.connect() and connects == [1]
    bus = rb._bus
    assert isinstance(bus, FakeBus)
    bus.fail_send.append(can.CanOperationError("Failed to transmit: Network is down", 100))
    assert not rb.send(can.Message(arbitration_id=1))
    assert not rb.is_up and rb.counters["bus_lost"] == 1 and "shutdown" in log
    assert not rb.send(can.Message(arbitration_id=1))
    assert rb.counters["tx_dropped_down"] == 1
    state["fail"] = 3
    for _ in range(40):
        rb.recv(0.05)
        if rb.is_up:
            break
    assert rb.is_up and connects == [1, 1]
    gaps = [round(b - a, 3) for a, b in zip(attempts[1:], attempts[2:], strict=False)]
    assert gaps == [0.1, 0.2, 0.4]  # exponential backoff, capped
    # receive error = bus lost as well
    bus = rb._bus
    assert isinstance(bus, FakeBus)
    bus.recv_error = OSError("socket closed")
    assert rb.recv(0.01) is None and not rb.is_up


# --- bus configurations ----------------------------------------------------------------------


def _vcan_available() -> bool:
    try:
        bus = can.Bus(interface="socketcan", channel="vcan0")
    except Exception:
        return False
    bus.shutdown()
    return True


@pytest.fixture(scope="module")
def hub() -> Iterator[CanHub]:
    with CanHub() as h:
        yield h


BUS_CONFIGS = ["remote", "socketcan"]


@pytest.fixture(params=BUS_CONFIGS)
def bus_config(request: pytest.FixtureRequest, hub: CanHub) -> dict[str, str]:
    if request.param == "remote":
        return hub.bus_kwargs()
    if not _vcan_available():
        pytest.skip("SocketCAN vcan0 not available on this machine")
    return {"interface": "socketcan", "channel": "vcan0"}


class BridgeOnBus:
    """A bridge with runner threads on a real bus, fed a constant plant state."""

    def __init__(self, config: dict[str, str], **cfg: Any) -> None:
        self.codec = J1939Codec(find_default_dbc())
        self.commands: list[tuple[float, Command]] = []
        self.bus = ResilientBus(make_bus_factory(**config), backoff_initial=0.05, backoff_max=0.2)
        self.bridge = J1939Bridge(
            self.codec,
            BridgeConfig(**cfg),
            self.bus.send,
            lambda c: self.commands.append((time.monotonic(), c)),
        )
        self.runner = BridgeRunner(self.bridge, self.bus)
        self._stop = threading.Event()
        self.state = PlantState(engine_speed=157.08, velocity=2.0)
        self._feeder = threading.Thread(target=self._feed, daemon=True)

    def _feed(self) -> None:
        while not self._stop.is_set():
            self.bridge.update_plant(self.state, time.monotonic())
            time.sleep(0.01)

    def __enter__(self) -> BridgeOnBus:
        self.runner.start()
        self._feeder.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self.runner.stop()


def wait_for(pred: Callable[[], bool], timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


def recv_until(bus: can.BusABC, pred: Callable[[can.Message], bool], timeout: float = 3.0) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = bus.recv(0.1)
        if m is not None and pred(m):
            return m
    return None


class TestBridgeOnBus:
    def test_frames_both_ways(self, bus_config: dict[str, str]) -> None:
        peer = can.Bus(**bus_config)
        try:
            with BridgeOnBus(bus_config) as b:
                m = recv_until(peer, lambda m: m.arbitration_id == 0x0CF00400)
                assert m is not None and m.is_extended_id and len(m.data) == 8
                v = b.codec.decode(m.arbitration_id, m.data).values
                assert v["EngineSpeed"] == pytest.approx(1500.0, abs=0.2)
                fid, data = b.codec.encode(
                    "HCMD1",
                    {"EdcCurrentA": 0.0, "EdcCurrentB": 650.0, "D8Current": 500.0},
                    source=0x27,
                    destination=0x03,
                )
                peer.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                assert wait_for(lambda: any(c.pump_current_b > 0.6 for _, c in b.commands))
                peer.send(can.Message(arbitration_id=0x0CEF0327, data=b"\x01\x02"))  # bad DLC
                peer.send(can.Message(arbitration_id=0x18FEE511, data=bytes(8)))  # unknown PGN
                assert wait_for(lambda: b.bridge.dispatcher.errors["bad_dlc"] == 1)
                assert wait_for(lambda: b.bridge.dispatcher.errors["unknown_pgn"] == 1)
        finally:
            peer.shutdown()

    def test_request_for_address_claimed(self, bus_config: dict[str, str]) -> None:
        peer = can.Bus(**bus_config)
        try:
            with BridgeOnBus(bus_config) as b:
                assert wait_for(lambda: b.bridge.tx["EEC1"] > 0)
                fid, data = b.codec.encode("RQST", {"RequestedPGN": 0xEE00}, source=0x27)
                peer.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                seen: set[int] = set()
                end = time.monotonic() + 2.0
                while time.monotonic() < end and len(seen) < 3:
                    m = peer.recv(0.1)
                    if m is not None and unpack_id(m.arbitration_id).pgn == 0xEE00:
                        seen.add(m.arbitration_id & 0xFF)
                assert seen == {0x00, 0x03, 0x05}
        finally:
            peer.shutdown()

    def test_invalid_identifier_does_not_take_the_engine_address(
        self, bus_config: dict[str, str]
    ) -> None:
        """0xC4EE0400 (bits above bit 28 set) masked to 29 bit would be an Address Claimed with
        NAME 0 from SA 0x00, beating the engine's NAME: it must be counted and ignored (on
        vcan0 checked in the QEMU guest of shared/tools/vcanvm)."""
        peer = can.Bus(**bus_config)
        try:
            with BridgeOnBus(bus_config) as b:
                assert wait_for(lambda: b.bridge.tx["EEC1"] > 0)
                bad = can.Message(arbitration_id=0xC4EE0400, data=bytes(8), is_extended_id=True)
                peer.send(bad)
                # the hub carries the 32-bit value as it is (bad_id); SocketCAN reads bits 29-31
                # as its ERR/RTR/EFF flags, so on vcan0 the same send arrives as a remote frame
                key = "remote_frame" if bus_config["interface"] == "socketcan" else "bad_id"
                assert wait_for(lambda: b.bridge.dispatcher.errors[key] == 1)
                fid, data = b.codec.encode("RQST", {"RequestedPGN": 0xEE00}, source=0x27)
                peer.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                m = recv_until(peer, lambda m: (m.arbitration_id >> 8) == 0x18EEFF)
                assert m is not None and m.arbitration_id & 0xFF != 0xFE  # not "cannot claim"
                assert b.bridge.claim_states()["engine"] is ClaimState.CLAIMED
                n = b.bridge.tx["EEC1"]
                assert wait_for(lambda: b.bridge.tx["EEC1"] > n + 10)  # the engine goes on
        finally:
            peer.shutdown()

    def test_example_ecu_drives_and_timeout_neutralises(self, bus_config: dict[str, str]) -> None:
        with BridgeOnBus(bus_config) as b:
            proc = subprocess.run(
                [sys.executable, EXAMPLE, "--interface", bus_config["interface"]]
                + ["--channel", bus_config["channel"], "--dbc", find_default_dbc()]
                + ["--profile", "forward:0.6,reverse:0.6,stop:0.4,forward:0.3"],
                capture_output=True,
                text=True,
                timeout=30,
            )
            t_exit = time.monotonic()
            assert proc.returncode == 0, proc.stderr
            lines = [json.loads(ln) for ln in proc.stdout.splitlines() if ln.startswith("{")]
            assert lines and lines[-1]["engine_rpm"] == pytest.approx(1500.0, abs=0.2)
            assert lines[-1]["speed_kmh"] == pytest.approx(7.2, abs=0.01)
            cmds = [c for _, c in b.commands]
            assert any(c.pump_current_a == pytest.approx(0.75) for c in cmds)
            assert any(c.pump_current_b == pytest.approx(0.75) for c in cmds)
            assert any(c.brake_torque_front == pytest.approx(3000.0) for c in cmds)
            assert any(
                c.engine_speed_request == pytest.approx(1800 * 0.10471975512, rel=1e-4)
                for c in cmds
            )
            # after the ECU stopped: safe state (0 mA) within the timeout (+ scheduling slack)
            assert wait_for(lambda: b.bridge.rxcmd["HCMD1"].timed_out, 1.0)
            # the ECU exits while commanding forward: first 0 mA command after the last 750 mA
            t_last = max(t for t, c in b.commands if c.pump_current_a > 0.7)
            t_safe = min(t for t, c in b.commands if t > t_last and c.pump_current_a == 0.0)
            assert t_last < t_exit
            assert 0.025 < t_safe - t_last < 0.030 + 0.1  # 3 missed 10 ms periods
            assert b.bridge.rxcmd["HCMD1"].timeouts >= 1

    def test_survives_bus_loss(self, bus_config: dict[str, str], hub: CanHub) -> None:
        if bus_config["interface"] != "remote":
            pytest.skip("bus loss is simulated by restarting the hub")
        with CanHub() as own:  # a hub of its own, restarted on the same port
            cfg = own.bus_kwargs()
            with BridgeOnBus(cfg) as b:
                assert wait_for(lambda: b.bridge.tx["EEC1"] > 5)
                own.stop()
                assert wait_for(lambda: not b.bus.is_up, 3.0)
                own.start()
                assert wait_for(lambda: b.bus.is_up, 5.0)
                assert b.bus.counters["connects"] >= 2
                peer = can.Bus(**cfg)
                try:
                    m = recv_until(peer, lambda m: m.arbitration_id == 0x0CF00400, 3.0)
                    assert m is not None  # transmitting again, node not restarted
                finally:
                    peer.shutdown()
