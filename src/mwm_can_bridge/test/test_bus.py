"""Bus tests: the resilient bus wrapper with a fake backend, and the bridge over real python-can
buses, structured like python-can's back-to-back tests: one test class parametrised over the
bus configurations available here (the python-can-remote hub always; SocketCAN vcan0 only where
the kernel has it, skipped otherwise)."""

from __future__ import annotations

import errno
import json
import logging
import os
import shutil
import socket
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
from mwm_can_bridge.j1939.bus import (
    ResilientBus,
    make_bus_factory,
    netdev_up,
    set_receive_buffer,
    socket_drops,
)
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
    assert rb.send(can.Message(arbitration_id=1))  # traffic: the connection is proven
    bus = rb._bus
    assert isinstance(bus, FakeBus)
    bus.fail_send.append(can.CanOperationError("Failed to transmit: Network is down", 100))
    t_lost = t[0]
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
    # first retry 0.1 s after the loss, then 0.2, 0.4, capped at 0.4
    gaps = [round(b - a, 3) for a, b in zip([t_lost, *attempts[1:]], attempts[1:], strict=False)]
    assert gaps == [0.1, 0.2, 0.4, 0.4]
    assert rb.counters["connect_failures"] == 3 and rb.counters["connects"] == 2
    # receive error = bus lost as well
    bus = rb._bus
    assert isinstance(bus, FakeBus)
    bus.recv_error = OSError("socket closed")
    assert rb.recv(0.01) is None and not rb.is_up


def test_transmit_buffer_full_is_a_full_queue() -> None:
    """python-can's socketcan send raises CanOperationError('Transmit buffer full') without an
    errno when the socket's send buffer is full: a full queue, never a lost bus."""
    log: list[str] = []
    t = [0.0]
    fails: list[BaseException] = []
    buses: list[FakeBus] = []

    def factory() -> Any:
        buses.append(FakeBus(log, fails))
        return buses[-1]

    claims: list[int] = []
    rb = ResilientBus(
        factory,
        tx_retries=2,
        clock=lambda: t[0],
        sleep=lambda s: t.__setitem__(0, t[0] + s),
        on_connect=lambda: claims.append(1),
    )
    assert rb.connect()
    full = can.CanOperationError("Transmit buffer full")
    assert full.error_code is None  # what python-can 4.x raises: no errno to go by
    fails.extend([full, full, full])
    assert not rb.send(can.Message(arbitration_id=1))  # 1 try + 2 retries, dropped
    assert rb.counters["tx_retries_full"] == 2 and rb.counters["tx_dropped_full"] == 1
    # while it stays full (a drop within FULL_HOLD_S) the next frames get one try each
    fails.extend([full, full])
    assert not rb.send(can.Message(arbitration_id=1))
    assert not rb.send(can.Message(arbitration_id=1))
    assert rb.counters["tx_retries_full"] == 2 and rb.counters["tx_dropped_full"] == 3
    assert rb.status(t[0])[0] == 1  # WARN: frames dropped within the last second
    t[0] += 0.011  # past the hold: retries again
    fails.append(full)
    assert rb.send(can.Message(arbitration_id=1))
    assert rb.counters["tx_retries_full"] == 3
    assert rb.is_up and len(buses) == 1 and claims == [1]  # no new socket, no new claim
    assert rb.counters["bus_lost"] == 0 and "shutdown" not in log
    t[0] += 1.1
    assert rb.status(t[0])[:2] == (0, "up")


class SockBus(FakeBus):
    """A fake backend with a real kernel socket under it (UDP here: the host has no AF_CAN),
    like python-can's SocketcanBus (``bus.socket``, ``bus.channel``)."""

    def __init__(self, log: list[str], fail_send: list[BaseException], channel: str) -> None:
        super().__init__(log, fail_send)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.channel = channel

    def shutdown(self) -> None:
        super().shutdown()
        self.socket.close()


def _flags(root: str, dev: str, up: bool) -> None:
    os.makedirs(os.path.join(root, dev), exist_ok=True)
    with open(os.path.join(root, dev, "flags"), "w") as f:
        f.write("0xc1\n" if up else "0x80\n")  # vcan up: UP|RUNNING|NOARP; down: NOARP


def test_link_down_backs_off_and_logs_once(tmp_path: Any, caplog: pytest.LogCaptureFixture) -> None:
    """SocketCAN binds to an interface that is down and fails only on send: without the link
    state and a backoff kept until traffic flows, the bridge reconnected ~9 times a second and
    logged every loss (issue 16). Link down for 10 s: a handful of attempts with growing gaps,
    no socket opened while down, one line at the loss and one at the recovery, which follows
    the link coming up at once."""
    root = str(tmp_path)
    _flags(root, "vcan0", True)
    log: list[str] = []
    t = [0.0]
    opened: list[float] = []
    down = can.CanOperationError("Failed to transmit: Network is down", errno.ENETDOWN)

    def factory() -> Any:
        opened.append(t[0])
        return SockBus(log, [], "vcan0")

    rb = ResilientBus(
        factory,
        backoff_initial=0.1,
        backoff_max=5.0,
        clock=lambda: t[0],
        sleep=lambda s: t.__setitem__(0, t[0] + s),
        sysfs_net=root,
        socket_families=(socket.AF_INET,),
    )
    caplog.set_level(logging.DEBUG, logger="mwm_can_bridge.j1939.bus")
    assert rb.connect() and rb.netdev == "vcan0"
    assert rb.send(can.Message(arbitration_id=1))
    _flags(root, "vcan0", False)
    bus = rb._bus
    assert isinstance(bus, SockBus)
    bus.fail_send.append(down)
    assert not rb.send(can.Message(arbitration_id=1))  # ENETDOWN: lost
    t_down = t[0]
    tries: list[float] = []
    while t[0] < t_down + 10.0:
        n = rb.counters["link_down"]
        rb.recv(0.05)
        if rb.counters["link_down"] > n:
            tries.append(round(t[0] - t_down, 3))
    assert tries == [0.1, 0.3, 0.7, 1.5, 3.1, 6.3]  # 0.1 s doubling, nothing else tried
    assert len(opened) == 1  # no socket opened while the link is down
    assert rb.status(t[0])[:2] == (2, "link vcan0 down, waiting for it")
    _flags(root, "vcan0", True)
    t_up = t[0]
    while not rb.is_up and t[0] < t_up + 1.0:
        rb.recv(0.05)
    assert rb.is_up and t[0] - t_up <= 0.05  # the next poll: not the 5 s backoff
    assert rb.send(can.Message(arbitration_id=1))
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    infos = [r.getMessage() for r in caplog.records if r.levelno == logging.INFO]
    assert len(warnings) == 1 and warnings[0].startswith("CAN bus lost (Failed to transmit")
    back = [m for m in infos if m.startswith("CAN bus back after")]
    assert back == ["CAN bus back after 10.0 s (7 reconnect attempts): fake"]
    assert rb.counters["bus_lost"] == 1 and rb.counters["connects"] == 2
    # the interface removed (ip link del) and added again: the same, no 5 s wait after it
    shutil.rmtree(os.path.join(root, "vcan0"))
    bus = rb._bus
    assert isinstance(bus, SockBus)
    bus.recv_error = OSError(errno.ENODEV, "No such device")
    assert rb.recv(0.05) is None and not rb.is_up
    t_del = t[0]
    while t[0] < t_del + 10.0:
        rb.recv(0.05)
    assert not rb.is_up and len(opened) == 2  # no socket while it does not exist
    assert rb.status(t[0])[1] == "link vcan0 missing, waiting for it"
    _flags(root, "vcan0", True)
    t_add = t[0]
    rb.recv(0.05)
    rb.recv(0.05)
    assert rb.is_up and t[0] - t_add <= 0.05 and len(opened) == 3
    rb.shutdown()


def test_bus_failing_at_once_backs_off() -> None:
    """A bus that opens but fails on the first send (no link state to read, e.g. a backend
    without sysfs) backs off as well: the backoff resets only once traffic flowed."""
    t = [0.0]
    log: list[str] = []
    down = can.CanOperationError("Failed to transmit: Network is down", errno.ENETDOWN)

    def factory() -> Any:
        return FakeBus(log, [down])

    rb = ResilientBus(factory, clock=lambda: t[0], sleep=lambda s: t.__setitem__(0, t[0] + s))
    assert rb.connect()
    while t[0] < 10.0:
        rb.send(can.Message(arbitration_id=1))  # the timer thread sends every 10 ms
        rb.recv(0.01)
    assert rb.counters["connects"] == 7  # 0, 0.1, 0.3, 0.7, 1.5, 3.1, 6.3 s (was ~90)
    assert rb.counters["bus_lost"] == 7


def test_socket_drops_counts_what_the_kernel_dropped() -> None:
    """sk_drops read with SO_MEMINFO on a real kernel socket: a UDP socket with a small
    receive buffer, 2000 datagrams sent, none read; received + dropped = sent."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert set_receive_buffer(rx, 4096) >= 4096  # the kernel doubles it
        rx.bind(("127.0.0.1", 0))
        assert socket_drops(rx) == 0
        for _ in range(2000):
            tx.sendto(b"x" * 16, rx.getsockname())
        rx.setblocking(False)
        got = 0
        while True:
            try:
                rx.recv(64)
            except BlockingIOError:
                break
            got += 1
        dropped = socket_drops(rx)
        assert dropped is not None and dropped > 0
        assert got + dropped == 2000
    finally:
        rx.close()
        tx.close()
    assert socket_drops(rx) is None  # closed: nothing to tell


def test_kernel_drops_summed_over_reconnections(tmp_path: Any) -> None:
    root = str(tmp_path)
    _flags(root, "vcan0", True)
    t = [0.0]
    log: list[str] = []
    buses: list[SockBus] = []

    def factory() -> Any:
        buses.append(SockBus(log, [], "vcan0"))
        return buses[-1]

    rb = ResilientBus(
        factory,
        rx_buffer_bytes=4096,
        clock=lambda: t[0],
        sleep=lambda s: t.__setitem__(0, t[0] + s),
        sysfs_net=root,
        socket_families=(socket.AF_INET,),
    )
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:

        def flood(n: int) -> None:
            for _ in range(n):
                tx.sendto(b"x" * 16, buses[-1].socket.getsockname())

        assert rb.connect() and rb.rx_buffer_effective is not None
        assert rb.kernel_rx_dropped() == 0 and rb.status(t[0])[0] == 0
        flood(1000)
        first = rb.kernel_rx_dropped()
        assert first is not None and first > 0
        level, text, vals = rb.status(t[0])
        assert level == 1 and "kernel dropped" in text
        assert vals["rx_kernel_dropped"] == str(first) and vals["link"] == "up"
        assert int(vals["rx_buffer_bytes"]) == rb.rx_buffer_effective
        buses[-1].recv_error = OSError("socket closed")
        rb.recv(0.01)  # lost: the closed socket's drops are kept
        t[0] += 1.0
        assert rb.recv(0.01) is None and rb.is_up and len(buses) == 2
        assert rb.kernel_rx_dropped() == first
        flood(1000)
        second = rb.kernel_rx_dropped()
        assert second is not None and second > first
        t[0] += 1.1
        assert rb.status(t[0])[0] == 0  # no new drop within the last second
    finally:
        tx.close()
        rb.shutdown()


def test_hub_bus_has_no_kernel_counters() -> None:
    rb = ResilientBus(lambda: FakeBus([], []))  # type: ignore[arg-type, return-value]
    assert rb.connect()
    _, _, vals = rb.status(0.0)
    assert vals["rx_kernel_dropped"] == "n/a" and vals["link"] == "n/a"
    assert netdev_up("lo") is True and netdev_up("no-such-if0") is None
    assert netdev_up("../lo") is None


def _emulated() -> bool:
    """Inside a software-emulated guest (QEMU TCG, about 11x slower than this machine: the
    vcan0 runs of shared/tools/vcanvm), where behaviour is judged, not timing."""
    try:
        with open("/proc/cpuinfo") as f:  # TCG's CPU models: "QEMU TCG CPU", "QEMU Virtual CPU"
            return any(ln.startswith("model name") and "QEMU" in ln for ln in f)
    except OSError:
        return False


SLOWDOWN = 12.0 if _emulated() else 1.0  # timing bounds and waits x this


# --- bus configurations ----------------------------------------------------------------------


def _vcan_missing() -> str:
    """Why SocketCAN vcan0 cannot be used here ('' when it can)."""
    try:
        bus = can.Bus(interface="socketcan", channel="vcan0")
    except Exception as exc:  # no AF_CAN in the kernel, no vcan0 interface, ...
        return f"SocketCAN vcan0 not available on this machine ({exc})"
    bus.shutdown()
    return ""


@pytest.fixture(scope="module")
def hub() -> Iterator[CanHub]:
    h = CanHub().start(timeout=10.0 * SLOWDOWN)
    try:
        yield h
    finally:
        h.stop()


BUS_CONFIGS = ["remote", "socketcan"]


@pytest.fixture(params=BUS_CONFIGS)
def bus_config(request: pytest.FixtureRequest, hub: CanHub) -> dict[str, str]:
    if request.param == "remote":
        return hub.bus_kwargs()
    missing = _vcan_missing()
    if missing:
        pytest.skip(missing)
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
                # kernel counters only for a kernel CAN socket (the hub's is a TCP one)
                vals = b.bus.status(time.monotonic())[2]
                if bus_config["interface"] == "remote":
                    assert vals["rx_kernel_dropped"] == vals["link"] == "n/a"
                else:
                    assert vals["rx_kernel_dropped"] == "0" and vals["link"] == "up"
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
                timeout=30 * SLOWDOWN,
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
            # 3 missed 10 ms periods, + 0.1 s scheduling slack (x 12 in an emulated guest)
            assert 0.025 < t_safe - t_last < 0.030 + 0.1 * SLOWDOWN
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
                own.start(timeout=10.0 * SLOWDOWN)
                assert wait_for(lambda: b.bus.is_up, 5.0 * SLOWDOWN)
                assert b.bus.counters["connects"] >= 2
                peer = can.Bus(**cfg)
                try:
                    m = recv_until(peer, lambda m: m.arbitration_id == 0x0CF00400, 3.0)
                    assert m is not None  # transmitting again, node not restarted
                finally:
                    peer.shutdown()


# --- what a kernel bus does that the hub does not (vcan0: run in ../shared/tools/vcanvm) ------


def _ip(*args: str) -> None:
    subprocess.run(list(args), check=True, capture_output=True, timeout=10)


@pytest.fixture
def vcan0_admin() -> Iterator[str]:
    """vcan0, and the right to take it down and to shape it (root, ip, tc); restored after."""
    missing = _vcan_missing()
    if missing:
        pytest.skip(missing)
    if os.geteuid() != 0 or not all(shutil.which(x) for x in ("ip", "tc")):
        pytest.skip("taking vcan0 down / adding a qdisc needs root and iproute2 (ip, tc)")
    try:
        yield "vcan0"
    finally:
        subprocess.run(["ip", "link", "add", "dev", "vcan0", "type", "vcan"], capture_output=True)
        subprocess.run(["tc", "qdisc", "del", "dev", "vcan0", "root"], capture_output=True)
        subprocess.run(["ip", "link", "set", "vcan0", "up"], capture_output=True)


class TestKernelBus:
    CONFIG = {"interface": "socketcan", "channel": "vcan0"}

    def test_link_down_backs_off(self, vcan0_admin: str, caplog: pytest.LogCaptureFixture) -> None:
        """ip link set vcan0 down for 10 s: a handful of attempts with growing backoff, one
        line at the loss, one at the recovery; the engine transmits again after `up`."""
        caplog.set_level(logging.DEBUG, logger="mwm_can_bridge.j1939.bus")
        with BridgeOnBus(self.CONFIG) as b:
            b.bus.backoff_initial = b.bus._backoff = 0.1
            b.bus.backoff_max = 5.0
            assert wait_for(lambda: b.bridge.tx["EEC1"] > 5)
            c0 = dict(b.bus.counters)
            _ip("ip", "link", "set", "vcan0", "down")
            assert wait_for(lambda: not b.bus.is_up, 3.0)
            t_down = time.monotonic()
            assert not wait_for(lambda: b.bus.is_up, 10.0)  # stays down for 10 s
            attempts = (
                b.bus.counters["connects"]
                - c0["connects"]
                + b.bus.counters["connect_failures"]
                - c0["connect_failures"]
            )
            assert 3 <= attempts <= 7, b.bus.counters  # 0.1 s doubling: ~6 in 10 s
            assert b.bus.counters["link_down"] - c0["link_down"] == attempts
            assert b.bus.counters["bus_lost"] - c0["bus_lost"] == 1
            level, text, vals = b.bus.status(time.monotonic())
            assert level == 2 and text == "link vcan0 down, waiting for it"
            assert vals["link"] == "down"
            _ip("ip", "link", "set", "vcan0", "up")
            t_up = time.monotonic()
            assert wait_for(lambda: b.bus.is_up, 2.0 * SLOWDOWN)
            n = b.bridge.tx["EEC1"]
            assert wait_for(lambda: b.bridge.tx["EEC1"] > n + 5)
            assert time.monotonic() - t_up < 3.0 * SLOWDOWN and t_up - t_down >= 10.0
        records = [r for r in caplog.records if r.name.endswith("j1939.bus")]
        msgs = [r.getMessage() for r in records if r.levelno >= logging.INFO]
        lost = [m for m in msgs if m.startswith("CAN bus lost")]
        back = [m for m in msgs if m.startswith("CAN bus back after")]
        assert len(lost) == 1 and len(back) == 1, msgs
        assert not [m for m in msgs if m.startswith("CAN bus connect failed")], msgs
        # the attempts (DEBUG lines only) came at growing intervals
        tries = [r.created for r in records if r.getMessage().startswith("CAN bus connect failed")]
        gaps = [b - a for a, b in zip(tries, tries[1:], strict=False)]
        assert len(gaps) >= 2 and all(g2 > 1.3 * g1 for g1, g2 in zip(gaps, gaps[1:], strict=False))

    def test_interface_removed_and_added_again(self, vcan0_admin: str) -> None:
        """ip link del vcan0 for 8 s, then add it again: no socket while it is gone, and the
        bridge transmits again right after the re-add (not after a backoff of seconds)."""
        with BridgeOnBus(self.CONFIG) as b:
            b.bus.backoff_initial = b.bus._backoff = 0.1
            b.bus.backoff_max = 5.0
            assert wait_for(lambda: b.bridge.tx["EEC1"] > 5)
            connects = b.bus.counters["connects"]
            _ip("ip", "link", "del", "vcan0")
            assert wait_for(lambda: not b.bus.is_up, 3.0)
            assert not wait_for(lambda: b.bus.is_up, 8.0)
            assert b.bus.counters["connects"] == connects
            assert b.bus.status(time.monotonic())[1] == "link vcan0 missing, waiting for it"
            _ip("ip", "link", "add", "dev", "vcan0", "type", "vcan")
            _ip("ip", "link", "set", "vcan0", "up")
            t_add = time.monotonic()
            n = b.bridge.tx["EEC1"]
            assert wait_for(lambda: b.bridge.tx["EEC1"] > n, 5.0 * SLOWDOWN)
            first_eec1 = time.monotonic() - t_add
            assert first_eec1 < 1.0 * SLOWDOWN, first_eec1
            assert b.bus.counters["connects"] == connects + 1

    def test_full_send_buffer_keeps_the_socket(self, vcan0_admin: str) -> None:
        """A qdisc draining slower than the bridge sends, with room for 1 MB: the socket's
        send buffer fills (python-can: 'Transmit buffer full', no errno). Frames are dropped
        and counted; the socket is never re-created nor the addresses claimed again."""
        with BridgeOnBus(self.CONFIG) as b:
            assert wait_for(lambda: b.bridge.tx["EEC1"] > 5)
            claims0 = {n: c.summary()["claims_sent"] for n, c in b.bridge.claimers.items()}
            # 1 kbit/s: about 8 frames/s of 16-byte CAN skbs leave the queue, the bridge sends
            # hundreds (even in an emulated guest); 1 MB of queue: the send buffer fills first
            tbf = "tc qdisc add dev vcan0 root tbf rate 1kbit burst 1600 limit 1mb"
            _ip(*tbf.split())
            assert wait_for(lambda: b.bus.counters["tx_dropped_full"] > 20, 20.0), b.bus.counters
            assert b.bus.status(time.monotonic())[0] == 1  # WARN while it drops
            assert "Transmit buffer full" in b.bus.last_error
            assert b.bus.counters["connects"] == 1 and b.bus.counters["bus_lost"] == 0
            assert b.bus.counters["tx_errors"] == 0
            claims = {n: c.summary()["claims_sent"] for n, c in b.bridge.claimers.items()}
            assert claims == claims0
            _ip("tc", "qdisc", "del", "dev", "vcan0", "root")
            n = b.bus.counters["tx_ok"]
            assert wait_for(lambda: b.bus.counters["tx_ok"] > n + 50, 10.0)
            assert b.bus.counters["connects"] == 1

    def test_kernel_receive_drops_reported(self, vcan0_admin: str) -> None:
        """A reader that does not keep up: the kernel drops frames once the socket's
        receive buffer is full; received + dropped = sent, and the diagnostic says so."""
        rb = ResilientBus(make_bus_factory(**self.CONFIG), rx_buffer_bytes=4096)
        peer = can.Bus(**self.CONFIG)
        try:
            assert rb.connect() and rb.rx_buffer_effective is not None
            assert rb.kernel_rx_dropped() == 0
            sent = 0
            for i in range(600):
                peer.send(can.Message(arbitration_id=0x18FF0000 | i, data=bytes(8)))
                sent += 1
            got = 0
            while rb.recv(0.2) is not None:
                got += 1
            dropped = rb.kernel_rx_dropped()
            assert dropped is not None and dropped > 0
            assert got + dropped == sent
            level, text, vals = rb.status(time.monotonic())
            assert level == 1 and vals["rx_kernel_dropped"] == str(dropped)
            assert int(vals["rx_buffer_bytes"]) == rb.rx_buffer_effective < 212992
        finally:
            peer.shutdown()
            rb.shutdown()
