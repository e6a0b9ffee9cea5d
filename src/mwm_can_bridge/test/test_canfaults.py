"""CAN faults (j1939/canfaults.py) and sensor faults as the ECU sees them on the bus, in the
bridge core with a fake bus and explicit time: frame bytes, frame counts, the effect on the
command (an HCMD1 lost makes the bridge's own 30 ms timeout give 0 mA and the park brake)."""

from __future__ import annotations

import math

import can
import pytest

from mwm_can_bridge.j1939.bridge import BridgeConfig, J1939Bridge
from mwm_can_bridge.j1939.canfaults import CanFaults, chosen, frame_pgn
from mwm_can_bridge.j1939.codec import J1939Codec, Value
from mwm_can_bridge.j1939.ids import unpack_id
from mwm_can_bridge.j1939.mapping import Command, PlantState

RPM = 2 * math.pi / 60


class Bench:
    """A bridge in ECU mode on a fake bus: ``sent`` frames, ``commands`` published."""

    def __init__(self, codec: J1939Codec) -> None:
        self.codec = codec
        self.sent: list[can.Message] = []
        self.commands: list[Command] = []
        self.bridge = J1939Bridge(
            codec, BridgeConfig(), self._send, self.commands.append, rng=lambda: 0.0
        )
        self.t = 0.0
        self.bridge.start(0.0)
        self.run(0.3)

    def _send(self, msg: can.Message) -> bool:
        self.sent.append(msg)
        return True

    def run(self, dt: float, ecu_hcmd1_ma: float | None = None) -> None:
        """Advance ``dt`` in 1 ms steps; with ``ecu_hcmd1_ma`` an ECU sends HCMD1 (EDC A) and
        HCMD2 (park brake released) every 10 ms."""
        end = self.t + dt
        k = 0
        while self.t < end - 1e-12:
            self.t += 0.001
            k += 1
            if ecu_hcmd1_ma is not None and k % 10 == 0:
                self.rx("HCMD1", {"EdcCurrentA": ecu_hcmd1_ma, "EdcCurrentB": 0, "D8Current": 0})
                self.rx(
                    "HCMD2",
                    {
                        "BrakeTorqueFrontRq": 0,
                        "BrakeTorqueRearRq": 0,
                        "DiffLockRq": 0,
                        "ParkBrakeReleaseRq": 1,
                    },
                )
            self.bridge.poll(self.t)

    def rx(self, name: str, values: dict[str, Value]) -> None:
        dest = {"HCMD1": 0x03, "TSC1": 0x00}.get(name)
        fid, data = self.codec.encode(name, values, source=0x27, destination=dest)
        self.bridge.handle_frame(can.Message(arbitration_id=fid, data=data), self.t)

    def frames(self, name: str) -> list[can.Message]:
        pgn = self.codec.message(name).pgn
        return [m for m in self.sent if unpack_id(m.arbitration_id).pgn == pgn]

    def faults(self, text: str, **state: float) -> None:
        self.bridge.update_plant(PlantState(active_faults=text, **state), self.t)  # type: ignore[arg-type]


# --- the plain module ----------------------------------------------------------------------


def test_share_is_exact_and_evenly_spread() -> None:
    assert [k for k in range(1, 9) if chosen(k, 0.5)] == [2, 4, 6, 8]
    assert [k for k in range(1, 9) if chosen(k, 0.25)] == [4, 8]
    assert [k for k in range(1, 6) if chosen(k, 1.0)] == [1, 2, 3, 4, 5]
    assert [k for k in range(1, 6) if chosen(k, 0.0)] == []
    assert sum(chosen(k, 0.3) for k in range(1, 101)) == 30


def test_pgn_of_an_identifier_pdu1_without_destination() -> None:
    assert frame_pgn(0x0CF00400) == 0xF004  # EEC1 (PDU2) from SA 0
    assert frame_pgn(0x0CEF0327) == frame_pgn(0x0CEF0599) == 0xEF00  # HCMD1 to any address


def test_corrupted_inverts_every_data_byte_and_frozen_keeps_the_first(codec: J1939Codec) -> None:
    f = CanFaults(codec)
    f.update("can.EEC1.corrupted=1", 0.0)
    out: list[can.Message] = []
    frame = can.Message(arbitration_id=0x0CF00400, data=bytes(range(8)))
    assert f.send(frame, 0.0, lambda m: out.append(m) or True)
    assert bytes(out[0].data) == bytes([0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA, 0xF9, 0xF8])
    other = can.Message(arbitration_id=0x0CF00300, data=bytes(range(8)))  # EEC2: untouched
    assert f.receive(other, 0.0) is other
    f.update("can.61444.frozen", 1.0)  # the PGN by number: EEC1
    first = f.receive(can.Message(arbitration_id=0x0CF00400, data=b"\x11" * 8), 1.0)
    later = f.receive(can.Message(arbitration_id=0x0CF00400, data=b"\x22" * 8), 1.1)
    assert first is not None and later is not None
    assert bytes(first.data) == bytes(later.data) == b"\x11" * 8
    assert f.counts["corrupted.EEC1"] == 1 and f.counts["frozen.61444"] == 2


def test_unknown_pgn_name_is_reported_not_raised(codec: J1939Codec) -> None:
    f = CanFaults(codec)
    f.update("can.NOSUCH.lost=1", 0.0)
    assert "NOSUCH" in f.diag_values()["problem"]


# --- in the bridge -------------------------------------------------------------------------


def test_lost_share_of_sent_frames(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.faults("can.EEC1.lost=0.5")
    n0 = len(b.frames("EEC1"))
    b.run(1.0)  # EEC1 every 10 ms: 100 due, every second one lost
    assert len(b.frames("EEC1")) - n0 == pytest.approx(50, abs=1)
    assert b.bridge.canfaults.counts["lost.EEC1"] == pytest.approx(50, abs=1)
    b.faults("")
    n1 = len(b.frames("EEC1"))
    b.run(0.5)
    assert len(b.frames("EEC1")) - n1 == pytest.approx(50, abs=1)  # all of them again


def test_hcmd1_lost_on_receive_times_out_to_the_safe_command(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.faults("")
    b.run(0.2, ecu_hcmd1_ma=500.0)
    last = b.commands[-1]
    assert last.pump_current_a == pytest.approx(0.5) and last.park_brake_release
    b.faults("can.HCMD1.lost=1")
    t_fault = b.t
    b.run(0.2, ecu_hcmd1_ma=500.0)  # the ECU goes on sending; the bridge receives none
    safe = [c for c in b.commands if c.pump_current_a == 0.0]
    assert safe and not safe[-1].park_brake_release  # 0 mA, park brake applied
    assert b.bridge.rxcmd["HCMD1"].timeouts == 1
    assert b.bridge.canfaults.counts["lost.HCMD1"] == 20
    # the timeout is the bridge's own: 3 periods of 10 ms after the last HCMD1 received
    assert b.bridge.rxcmd["HCMD1"].last == pytest.approx(t_fault, abs=0.011)
    assert b.commands[-1].pump_current_a == 0.0


def test_delayed_received_command_arrives_late(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.faults("can.HCMD1.delayed=0.05")
    n0 = len(b.commands)
    b.rx("HCMD1", {"EdcCurrentA": 400, "EdcCurrentB": 0, "D8Current": 0})
    b.run(0.045)
    assert all(c.pump_current_a == 0.0 for c in b.commands[n0:])  # not yet
    b.run(0.010)
    assert any(c.pump_current_a == pytest.approx(0.4) for c in b.commands[n0:])


def test_bus_off_silences_the_bridge_then_it_claims_again(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.faults("can.bus_off")
    n0 = len(b.sent)
    b.run(0.5)
    assert len(b.sent) == n0  # nothing sent while bus-off
    b.rx("HCMD1", {"EdcCurrentA": 400, "EdcCurrentB": 0, "D8Current": 0})
    assert b.bridge.rxcmd["HCMD1"].last is None  # nor received
    b.faults("")
    b.run(0.3)
    claims = b.frames("AC")[-3:]
    assert sorted(m.arbitration_id & 0xFF for m in claims) == [0x00, 0x03, 0x05]
    assert b.bridge.canfaults.counts["bus_off_events"] == 1
    assert b.bridge.events["bus_off_rejoins"] == 1
    assert len(b.frames("EEC1")) > 0 and b.frames("EEC1")[-1] is not None


# --- sensor faults on the bus --------------------------------------------------------------


def test_sensor_faults_as_the_ecu_sees_them(codec: J1939Codec) -> None:
    b = Bench(codec)
    state = dict(engine_speed=1500 * RPM, pressure_a=20.0e6, sim_time=1.0)
    b.faults("", **state)
    b.run(0.05)
    eec1 = bytes(b.frames("EEC1")[-1].data)
    assert eec1[3:5] == (12000).to_bytes(2, "little")  # 1500 rpm / 0.125
    # 200 rpm high: 1700 rpm = raw 13600 = 0x3520
    b.faults("engine_speed.offset=20.943951023931955", **state)
    b.run(0.05)
    assert bytes(b.frames("EEC1")[-1].data)[3:5] == bytes([0x20, 0x35])
    # not available: 0xFFFF; dropout (every reading lost): the error indicator 0xFEFF
    b.faults("engine_speed.not_available;pressure_a.dropout=1", **state)
    b.run(0.05)
    assert bytes(b.frames("EEC1")[-1].data)[3:5] == b"\xff\xff"
    assert bytes(b.frames("HSTS1")[-1].data)[0:2] == b"\xff\xfe"
    d = codec.decode(b.frames("HSTS1")[-1].arbitration_id, b.frames("HSTS1")[-1].data)
    assert d.status["LoopPressureA"].value == "error"
    assert d.value("LoopPressureB") == 0.0  # the other sensor reads true (0 Pa)
