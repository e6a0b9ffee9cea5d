"""J1939-81 address claim, Requests (PGN 59904), receive robustness, timeouts and mappings of
the bridge core, all in-process with a fake transmit function and explicit time."""

from __future__ import annotations

import math
import time

import can
import pytest

from mwm_can_bridge.j1939.address_claim import (
    CLAIM_WAIT_S,
    AddressClaimer,
    ClaimState,
    Name,
)
from mwm_can_bridge.j1939.bridge import BridgeConfig, J1939Bridge, Mode
from mwm_can_bridge.j1939.codec import ERROR, NA, J1939Codec, Value
from mwm_can_bridge.j1939.ids import unpack_id
from mwm_can_bridge.j1939.mapping import Command, OperatorState, PlantState
from mwm_can_bridge.j1939.scheduler import TxScheduler

# --- NAME ------------------------------------------------------------------------------------


def test_name_layout() -> None:
    n = Name(
        identity_number=0x1FFFFF,
        manufacturer_code=0x7FF,
        ecu_instance=7,
        function_instance=31,
        function=0xFF,
        vehicle_system=0x7F,
        vehicle_system_instance=0xF,
        industry_group=7,
        arbitrary_address_capable=True,
    )
    assert n.value == 0xFFFEFFFFFFFFFFFF  # all ones except the reserved bit 48
    assert Name.from_value(n.value) == n
    assert Name(identity_number=1).value == 1
    assert Name(manufacturer_code=1).value == 1 << 21
    assert Name(function=0x82).value == 0x82 << 40
    assert Name(industry_group=2).value == 2 << 60
    assert Name(arbitrary_address_capable=True).value == 1 << 63
    assert Name.parse("0x8000000000000001") == Name(identity_number=1, arbitrary_address_capable=1)
    with pytest.raises(ValueError):
        Name(function=256)


def test_name_via_dbc_matches_layout(codec: J1939Codec) -> None:
    n = Name(identity_number=0x12345, manufacturer_code=0x155, function=0x82, industry_group=2)
    _, data = codec.encode("AC", n.to_signals())
    assert int.from_bytes(data, "little") == n.value
    d = codec.decode(0x18EEFF00, data)
    assert Name.from_signals(d.values) == n


# --- address claim state machine ----------------------------------------------------------------


def claimer(name: int, addr: int = 0x00, aac: bool = False) -> AddressClaimer:
    return AddressClaimer(
        Name(identity_number=name, arbitrary_address_capable=aac), addr, rng=lambda: 0.5
    )


def test_claim_and_wait_250ms() -> None:
    c = claimer(10)
    acts = c.start(0.0)
    assert [(a.source, a.at) for a in acts] == [(0x00, 0.0)]
    assert not c.can_transmit(0.1)
    assert c.can_transmit(CLAIM_WAIT_S)
    assert c.state is ClaimState.CLAIMED


def test_contention_lower_name_wins_we_defend() -> None:
    c = claimer(10)
    c.start(0.0)
    c.can_transmit(1.0)
    acts = c.on_address_claimed(0x00, Name(identity_number=20).value, 1.0)
    assert [a.source for a in acts] == [0x00]  # re-claim (defend)
    assert c.state is ClaimState.CLAIMED and c.contentions_won == 1


def test_contention_lost_not_arbitrary_capable_cannot_claim() -> None:
    c = claimer(30)
    c.start(0.0)
    acts = c.on_address_claimed(0x00, Name(identity_number=20).value, 0.1)
    assert c.state is ClaimState.CANNOT_CLAIM
    assert len(acts) == 1 and acts[0].source == 254
    assert 0.1 <= acts[0].at <= 0.1 + 0.153  # pseudo-random delay 0..153 ms
    assert not c.can_transmit(5.0)
    assert not c.owns(0x00)
    # a global request for Address Claimed is answered with Cannot Claim
    acts = c.on_request(0xFF, 6.0)
    assert acts[0].source == 254
    assert c.on_request(0x00, 6.0) == []


def test_contention_lost_arbitrary_capable_picks_free_address() -> None:
    c = claimer(30, 0x80, aac=True)
    c.start(0.0)
    c.on_address_claimed(0x81, Name(identity_number=5).value, 0.05)  # 0x81 taken
    acts = c.on_address_claimed(0x80, Name(identity_number=20).value, 0.1)
    assert c.state is ClaimState.CLAIMING
    assert c.address == 0x82 and [a.source for a in acts] == [0x82]
    assert c.can_transmit(0.1 + CLAIM_WAIT_S)


def test_claims_of_other_addresses_and_own_echo_ignored() -> None:
    c = claimer(10)
    c.start(0.0)
    assert c.on_address_claimed(0x03, Name(identity_number=1).value, 0.1) == []
    assert c.on_address_claimed(0x00, c.name.value, 0.1) == []
    assert c.on_address_claimed(254, Name(identity_number=1).value, 0.1) == []
    assert c.state is ClaimState.CLAIMING


def test_request_for_address_claimed() -> None:
    c = claimer(10)
    assert c.on_request(0xFF, 0.0) == []  # not started
    c.start(0.0)
    assert [a.source for a in c.on_request(0xFF, 1.0)] == [0]
    assert [a.source for a in c.on_request(0x00, 1.0)] == [0]
    assert c.on_request(0x03, 1.0) == []


# --- scheduler -------------------------------------------------------------------------------


def test_scheduler_periods_and_resync() -> None:
    s = TxScheduler(stagger=0.0)
    s.add("A", "n", 0.010)
    s.add("B", "n", 0.100)
    s.start(0.0)
    sent = {"A": 0, "B": 0}
    t = 0.0
    while t < 1.0 - 1e-9:
        for e in s.due(t):
            sent[e.key] += 1
        t += 0.001
    assert sent == {"A": 100, "B": 10}
    assert not s.due(5.0) or s.entries["A"].late == 1  # fell behind: resync, no burst
    assert len(s.due(5.0)) == 0


# --- bridge core -----------------------------------------------------------------------------


class Harness:
    """Bridge with a fake bus: ``sent`` frames, ``commands`` published, explicit time."""

    def __init__(self, codec: J1939Codec, **cfg: object) -> None:
        # the engine speeds these tests are written for (the defaults are the plant's 850 and
        # 2400 1/min: 89.01 and 251.33 rad/s)
        cfg = {"idle_speed": 89.0, "max_speed": 251.3, **cfg}
        self.codec = codec
        self.sent: list[can.Message] = []
        self.commands: list[Command] = []
        self.ok = True
        self.bridge = J1939Bridge(
            codec, BridgeConfig(**cfg), self._send, self.commands.append, rng=lambda: 0.0
        )  # type: ignore[arg-type]
        self.t = 0.0
        self.bridge.start(0.0)
        self.run(0.3)

    def _send(self, msg: can.Message) -> bool:
        if self.ok:
            self.sent.append(msg)
        return self.ok

    def run(self, dt: float, step: float = 0.001) -> None:
        end = self.t + dt
        while self.t < end - 1e-12:
            self.t += step
            self.bridge.poll(self.t)

    def rx(
        self, name: str, values: dict[str, Value], source: int = 0x27, dest: int | None = None
    ) -> None:
        fid, data = self.codec.encode(name, values, source=source, destination=dest)
        self.rx_raw(fid, data)

    def rx_raw(self, fid: int, data: bytes, extended: bool = True) -> None:
        msg = can.Message(arbitration_id=fid, data=data, is_extended_id=extended)
        self.bridge.handle_frame(msg, self.t)

    def frames(self, name: str) -> list[can.Message]:
        pgn = self.codec.message(name).pgn
        return [m for m in self.sent if unpack_id(m.arbitration_id).pgn == pgn]

    def last(self, name: str) -> dict[str, float | None]:
        m = self.frames(name)[-1]
        return self.codec.decode(m.arbitration_id, m.data).values


def test_startup_claims_then_periodic_rates(codec: J1939Codec) -> None:
    h = Harness(codec)
    claims = h.frames("AC")
    assert sorted(m.arbitration_id & 0xFF for m in claims) == [0x00, 0x03, 0x05]
    assert all(m.arbitration_id >> 8 == 0x18EEFF for m in claims)
    n0 = {k: len(h.frames(k)) for k in ("EEC1", "ETC1", "EEC2", "CCVS1", "HSTS1")}
    h.run(1.0)
    n = {k: len(h.frames(k)) - n0[k] for k in n0}
    expected = {"EEC1": 100, "ETC1": 100, "EEC2": 20, "CCVS1": 10, "HSTS1": 50}
    for k, v in expected.items():
        assert abs(n[k] - v) <= 1, (k, n[k])
    assert not h.frames("OPI1")  # no operator input known yet
    assert not h.frames("TSC1")  # ECU mode: no command frames from the bridge
    for m in h.frames("EEC1"):
        assert m.arbitration_id == 0x0CF00400
    for m in h.frames("ETC1"):
        assert m.arbitration_id == 0x0CF00203


def test_plant_mapping_si_to_j1939(codec: J1939Codec) -> None:
    h = Harness(codec)
    st = PlantState(
        engine_speed=1500 * 2 * math.pi / 60,
        engine_torque=172.5,
        fuel_rack=0.4,
        fuel_rate=12.5 / 3.6e6,
        velocity=-20 / 3.6,
        front_brake_torque=100.0,
        gear=0,
        gear_target=2,
        motor_speed=-3000 * 2 * math.pi / 60,
        gearbox_output_speed=-100.0,
        pressure_a=25.0e6,
        pressure_b=2.0e6,
        pump_displacement_ratio=-0.5,
        motor_displacement_ratio=0.75,
        pump_flow=-60.0 / 60000,
        relief_valve_open=True,
    )
    h.bridge.update_plant(st, h.t)
    h.bridge.update_operator(OperatorState(accelerator_pedal=0.5, direction=-1), h.t)
    h.run(0.2)
    eec1 = h.last("EEC1")
    assert eec1["EngineSpeed"] == 1500.0
    assert eec1["ActualEngPercentTorque"] == 50.0
    assert eec1["DriversDemandEngPercentTorque"] == 40.0
    assert eec1["SrcAddrOfControllingDevForEngCtrl"] == 0
    assert h.last("EEC2")["AccelPedalPos1"] == 50.0
    assert h.last("EEC2")["EngPercentLoadAtCurrentSpeed"] == 40.0
    assert h.last("LFE1")["EngFuelRate"] == pytest.approx(12.5)
    ccvs = h.last("CCVS1")
    assert ccvs["WheelBasedVehicleSpeed"] == pytest.approx(20.0, abs=1 / 256)
    assert ccvs["BrakeSwitch"] == 1
    assert ccvs["ParkingBrakeSwitch"] == 0
    # SPN 70 at byte 1 bits 3-4: 01 while the plant reports the park brake applied
    h.bridge.update_plant(PlantState(park_brake_applied=True), h.t)
    h.run(0.11)
    assert h.last("CCVS1")["ParkingBrakeSwitch"] == 1
    assert (h.frames("CCVS1")[-1].data[0] >> 2) & 0b11 == 0b01
    h.bridge.update_plant(st, h.t)
    h.run(0.11)
    etc1 = h.last("ETC1")
    assert etc1["TransDrivelineEngaged"] == 0 and etc1["TransShiftInProcess"] == 1
    assert etc1["TransInputShaftSpeed"] == pytest.approx(3000.0)
    assert etc1["TransOutputShaftSpeed"] == pytest.approx(100 * 60 / (2 * math.pi), abs=0.07)
    etc2 = h.last("ETC2")
    assert etc2["TransSelectedGear"] == 2 and etc2["TransCurrentGear"] == 0
    assert etc2["TransActualGearRatio"] == pytest.approx(3000 * 2 * math.pi / 60 / 100, abs=1e-3)
    hst1 = h.last("HSTS1")
    assert hst1["LoopPressureA"] == 25000 and hst1["LoopPressureB"] == 2000
    assert hst1["PumpDisplacementRatio"] == -50.0 and hst1["MotorDisplacementRatio"] == 75.0
    hst2 = h.last("HSTS2")
    assert hst2["MotorSpeed"] == -3000.0
    assert hst2["DirectionalVehicleSpeed"] == pytest.approx(-20.0, abs=1 / 256)
    assert hst2["PumpFlow"] == pytest.approx(-60.0)
    assert hst2["ReliefValveOpen"] == 1
    opi = h.last("OPI1")
    assert opi["AcceleratorPedalPos"] == 50.0 and opi["TravelDirection"] == 2
    assert h.frames("OPI1")[-1].arbitration_id == 0x0CFF2005


def test_stale_state_sends_not_available(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.bridge.update_plant(PlantState(engine_speed=100.0), h.t)
    h.run(0.1)
    assert h.last("EEC1")["EngineSpeed"] is not None
    h.run(0.6)  # > state_timeout 0.5 s
    m = h.frames("EEC1")[-1]
    assert m.data[3:5] == b"\xff\xff"


def _currents(h: Harness, a: float, b: float, d8: float, source: int = 0x27) -> None:
    h.rx("HCMD1", {"EdcCurrentA": a, "EdcCurrentB": b, "D8Current": d8}, source, 0x03)


def test_ecu_commands_to_actuator_command(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.rx("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800.0}, dest=0x00)
    h.rx("TC1", {"TransRqedGear": 2}, dest=0x03)
    h.rx("HCMD2", {"BrakeTorqueFrontRq": 1000, "BrakeTorqueRearRq": 500, "DiffLockRq": 1})
    _currents(h, 600.0, 0.0, 450.0)
    cmd = h.commands[-1]
    assert cmd.pump_current_a == pytest.approx(0.6) and cmd.pump_current_b == 0.0
    assert cmd.motor_current == pytest.approx(0.45)
    assert cmd.engine_speed_request == pytest.approx(1800 * 2 * math.pi / 60)
    assert cmd.gear_request == 2
    assert (cmd.brake_torque_front, cmd.brake_torque_rear, cmd.diff_lock) == (1000, 500, True)
    # EEC1 reports the TSC1 sender as controlling device
    h.bridge.update_plant(PlantState(), h.t)
    h.rx("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800.0}, dest=0x00)
    h.run(0.012)
    assert h.last("EEC1")["SrcAddrOfControllingDevForEngCtrl"] == 0x27


def test_na_currents_are_zero_error_rejects_out_of_range_saturated(codec: J1939Codec) -> None:
    h = Harness(codec)
    _currents(h, 600.0, 0.0, 450.0)
    h.rx("HCMD1", {"EdcCurrentA": NA, "EdcCurrentB": NA, "D8Current": 400.0}, dest=0x03)
    cmd = h.commands[-1]
    assert (cmd.pump_current_a, cmd.pump_current_b) == (0.0, 0.0)
    assert cmd.motor_current == pytest.approx(0.4)
    assert h.bridge.events["HCMD1_na_channels"] == 2
    # an error indicator (0xFExx) or a reserved/indicator value (0xFBxx): the frame is rejected,
    # the previous command (EDC A 0, D8 400 mA) holds, and no command is published for it
    _currents(h, 600.0, 0.0, 450.0)
    n = len(h.commands)
    h.rx("HCMD1", {"EdcCurrentA": 100.0, "EdcCurrentB": ERROR, "D8Current": 400.0}, dest=0x03)
    h.rx_raw(0x0CEF0327, (0xFB00).to_bytes(2, "little") + bytes(4) + b"\xff\xff")
    assert len(h.commands) == n
    assert h.bridge.events["HCMD1_rejected_error"] == 2
    assert h.bridge.currents == (pytest.approx(0.6), 0.0, pytest.approx(0.45))
    # a current above its limit saturates to it (as a solenoid driver would), the rest of the
    # frame is kept; the frame is not rejected
    raw = (9300).to_bytes(2, "little") + bytes(2) + (4000).to_bytes(2, "little") + b"\xff\xff"
    h.rx_raw(0x0CEF0327, raw)  # EDC A 930 mA > 920, EDC B 0, D8 400 mA
    cmd = h.commands[-1]
    assert cmd.pump_current_a == pytest.approx(0.920) and cmd.pump_current_b == 0.0
    assert cmd.motor_current == pytest.approx(0.400)
    raw = bytes(2) + (0xFAFF).to_bytes(2, "little") + (7510).to_bytes(2, "little") + b"\xff\xff"
    h.rx_raw(0x0CEF0327, raw)  # EDC B 6425.5 mA (top of the data range), D8 751 mA > 750
    cmd = h.commands[-1]
    assert (cmd.pump_current_a, cmd.pump_current_b) == (0.0, pytest.approx(0.920))
    assert cmd.motor_current == pytest.approx(0.750)
    assert h.bridge.clamped["HCMD1.EdcCurrentA"] == 1
    assert h.bridge.clamped["HCMD1.EdcCurrentB"] == 1
    assert h.bridge.clamped["HCMD1.D8Current"] == 1
    assert h.bridge.events["HCMD1_rejected_out_of_range"] == 0
    diag = {d.name: d for d in h.bridge.diagnostics(h.t)}
    assert diag["command timeout"].level == 1, diag["command timeout"]
    assert "saturated" in diag["command timeout"].message
    assert diag["rx errors"].values["clamped.HCMD1.D8Current"] == "1"


def test_tsc1_speed_saturates_to_the_governor_range(codec: J1939Codec) -> None:
    h = Harness(codec)
    for rpm, expect in ((3000.0, 251.3), (500.0, 89.0), (1800.0, 1800.0 * math.pi / 30.0)):
        h.rx("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": rpm}, dest=0)
        _currents(h, 0.0, 0.0, 0.0)
        assert h.commands[-1].engine_speed_request == pytest.approx(expect), rpm
    assert h.bridge.clamped["TSC1.EngRqedSpeed_SpeedLimit"] == 2
    assert h.bridge.rxcmd["TSC1"].last == h.t  # accepted, it refreshes the timeout


def _hcmd2(h: Harness, front: Value, rear: Value, park: Value, lock: Value = 0) -> None:
    h.rx(
        "HCMD2",
        {
            "BrakeTorqueFrontRq": front,
            "BrakeTorqueRearRq": rear,
            "DiffLockRq": lock,
            "ParkBrakeReleaseRq": park,
        },
    )


def test_hcmd2_park_brake_release_coding(codec: J1939Codec) -> None:
    h = Harness(codec)
    # byte 5 bits 3-4 (DBC start bit 34): 01 = release; diff lock 00 in bits 1-2
    fid, data = codec.encode(
        "HCMD2",
        {"BrakeTorqueFrontRq": 0, "BrakeTorqueRearRq": 0, "DiffLockRq": 0, "ParkBrakeReleaseRq": 1},
        source=0x27,
    )
    assert fid == 0x0CFF3027 and data[4] == 0b11110100
    _currents(h, 0.0, 0.0, 0.0)
    assert h.commands[-1].park_brake_release is False  # no HCMD2 yet: applied
    for code, release in ((1, True), (0, False), (2, False), (3, True)):
        raw = bytearray(data)
        raw[4] = 0xF0 | (code << 2)  # diff lock 00, park brake code
        h.rx_raw(0x0CFF3027, bytes(raw))
        _currents(h, 0.0, 0.0, 0.0)
        assert h.commands[-1].park_brake_release is release, code
    _hcmd2(h, 0, 0, NA)  # an ECU that does not know the signal: all ones, released
    _currents(h, 0.0, 0.0, 0.0)
    assert h.commands[-1].park_brake_release is True


def test_hcmd2_brakes_pass_through_and_unreadable_brakes_hold(codec: J1939Codec) -> None:
    h = Harness(codec)
    # emergency stop: 0 mA and 25 kN m on both axles (above any plant limit): passed on, the
    # plant saturates it to its maximum brake torque
    _hcmd2(h, 25000, 25000, 0)
    _currents(h, 0.0, 0.0, 0.0)
    cmd = h.commands[-1]
    assert (cmd.brake_torque_front, cmd.brake_torque_rear) == (25000.0, 25000.0)
    assert cmd.park_brake_release is False
    # a brake request that cannot be read: the frame is rejected, the last request holds
    h.run(0.02)
    _hcmd2(h, NA, 3000, 1)
    _hcmd2(h, 3000, ERROR, 1)
    _currents(h, 0.0, 0.0, 0.0)
    cmd = h.commands[-1]
    assert (cmd.brake_torque_front, cmd.brake_torque_rear) == (25000.0, 25000.0)
    assert cmd.park_brake_release is False
    assert h.bridge.events["HCMD2_rejected_brake_na_or_error"] == 2
    diag = {d.name: d for d in h.bridge.diagnostics(h.t)}
    assert diag["command timeout"].level == 1 and "rejected" in diag["command timeout"].message


def test_every_safe_command_applies_the_park_brake(codec: J1939Codec) -> None:
    h = Harness(codec)
    for _ in range(10):  # driving: HCMD1 every 10 ms, HCMD2 (release) every 20 ms
        _currents(h, 700.0, 0.0, 400.0)
        _hcmd2(h, 0, 0, 1)
        h.run(0.010)
    assert h.commands[-1].park_brake_release is True
    assert {d.name: d for d in h.bridge.diagnostics(h.t)}["command timeout"].values[
        "park_brake"
    ] == "released"
    # HCMD2 (last request: 1500 N m per axle) stops, HCMD1 goes on: after the 60 ms HCMD2
    # timeout the park brake is applied and the service brakes keep the last request
    _hcmd2(h, 1500, 1500, 1)
    for _ in range(8):
        _currents(h, 700.0, 0.0, 400.0)
        h.run(0.010)
    assert h.bridge.rxcmd["HCMD2"].timed_out
    cmd = h.commands[-1]
    assert cmd.pump_current_a == pytest.approx(0.7) and cmd.park_brake_release is False
    assert (cmd.brake_torque_front, cmd.brake_torque_rear) == (1500.0, 1500.0)
    # HCMD2 back, then the ECU falls silent: HCMD1 timeout -> safe command, park brake applied
    _hcmd2(h, 0, 0, 1)
    _currents(h, 700.0, 0.0, 400.0)
    assert h.commands[-1].park_brake_release is True
    n = len(h.commands)
    h.run(0.2)
    safe = h.commands[n:]
    assert len(safe) >= 15  # every 10 ms after the 30 ms timeout
    for cmd in safe:
        assert (cmd.pump_current_a, cmd.pump_current_b, cmd.motor_current) == (0.0, 0.0, 0.0)
        assert cmd.park_brake_release is False
    assert (
        "park brake applied"
        in {d.name: d for d in h.bridge.diagnostics(h.t)}["command timeout"].message
    )


def test_invalid_identifier_is_ignored_not_masked(codec: J1939Codec) -> None:
    h = Harness(codec)
    n_ac = len(h.frames("AC"))
    # 0xC4EE0400 masked to 29 bit is 0x04EE0400: Address Claimed from SA 0x00 with NAME 0,
    # which would beat the emulated engine's NAME
    h.rx_raw(0xC4EE0400, bytes(8))
    h.rx_raw(0x800, bytes(8), extended=False)  # 11-bit ID out of range
    h.run(0.3)
    assert h.bridge.dispatcher.errors["bad_id"] == 2
    assert h.bridge.dispatcher.rx["AC"] == 0
    assert {d.name: d for d in h.bridge.diagnostics(h.t)}["address claim"].level == 0
    assert set(h.bridge.claim_states().values()) == {ClaimState.CLAIMED}
    assert len(h.frames("AC")) == n_ac
    assert h.bridge.events["address_conflict"] == 0
    # the same claim with a valid identifier does take the address (J1939-81): the test can fail
    h.rx_raw(0x04EE0400, bytes(8))
    h.run(0.3)
    assert h.bridge.claim_states()["engine"] is ClaimState.CANNOT_CLAIM


def test_mirror_mode_sends_the_park_brake_release(codec: J1939Codec) -> None:
    h = Harness(codec, mode=Mode.MIRROR)
    for release, code in ((True, 1), (False, 0)):
        h.bridge.update_command(Command(park_brake_release=release), h.t)
        h.run(0.03)
        assert h.last("HCMD2")["ParkBrakeReleaseRq"] == code


def test_command_timeout_safe_state_and_recovery(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.bridge.update_operator(OperatorState(accelerator_pedal=0.0), h.t)
    for _ in range(10):
        h.rx("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 2000.0}, dest=0)
        _currents(h, 700.0, 0.0, 400.0)
        h.run(0.010)
    assert h.commands[-1].pump_current_a == pytest.approx(0.7)
    h.bridge.update_operator(OperatorState(accelerator_pedal=0.0), h.t)
    n = len(h.commands)
    h.run(0.015)  # 25 ms since the last HCMD1 < 3 periods: still current
    assert h.bridge.rxcmd["HCMD1"].timeouts == 0
    h.run(0.010)  # > 30 ms without HCMD1
    assert h.bridge.rxcmd["HCMD1"].timeouts == 1
    safe = h.commands[-1]
    assert len(h.commands) > n
    assert (safe.pump_current_a, safe.pump_current_b, safe.motor_current) == (0.0, 0.0, 0.0)
    assert safe.engine_speed_request == pytest.approx(89.0)  # TSC1 timed out too: idle
    diag = {d.name: d for d in h.bridge.diagnostics(h.t)}
    assert diag["command timeout"].level == 2
    assert "HCMD1" in diag["command timeout"].message
    # safe command repeated every HCMD1 period while timed out
    n = len(h.commands)
    h.run(0.1)
    assert 8 <= len(h.commands) - n <= 11
    # recovery
    _currents(h, 500.0, 0.0, 400.0)
    assert h.commands[-1].pump_current_a == pytest.approx(0.5)
    assert {d.name: d for d in h.bridge.diagnostics(h.t)}["command timeout"].level in (0, 1)


def test_tsc1_no_override_hands_back_to_operator(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.bridge.update_operator(OperatorState(accelerator_pedal=0.5), h.t)
    h.rx("TSC1", {"EngOverrideCtrlMode": 0, "EngRqedSpeed_SpeedLimit": 2000.0}, dest=0)
    _currents(h, 0.0, 0.0, 0.0)
    assert h.commands[-1].engine_speed_request == pytest.approx(89.0 + 0.5 * (251.3 - 89.0))
    h.rx("TSC1", {"EngOverrideCtrlMode": 2, "EngRqedSpeed_SpeedLimit": 2000.0}, dest=0)
    assert h.bridge.events["TSC1_unsupported_mode"] == 1


def test_robustness_counted_and_ignored(codec: J1939Codec) -> None:
    h = Harness(codec)
    n = len(h.commands)
    h.rx_raw(0x18FECA00, bytes(8))  # DM1: unknown PGN
    h.rx_raw(0x0CEF0327, bytes(5))  # HCMD1 with DLC 5
    h.rx_raw(0x123, bytes(8), extended=False)  # 11-bit
    h.rx_raw(0x0CEF0344, bytes(8))  # HCMD1 from SA 0x44, not the ECU
    h.rx_raw(0x0CEF0427, bytes(8))  # HCMD1 to DA 0x04, not our transmission
    h.rx_raw(0x0C000127, bytes(8))  # TSC1 to engine #2
    h.bridge.handle_frame(can.Message(is_error_frame=True), h.t)
    h.bridge.handle_frame(can.Message(arbitration_id=0x0CEF0327, is_remote_frame=True), h.t)
    for k in range(50):  # garbage
        h.rx_raw((k * 2654435761) & 0x1FFFFFFF, bytes((k * j) & 0xFF for j in range(k % 9)))
    e = h.bridge.dispatcher.errors
    assert e["unknown_pgn"] >= 1 and e["bad_dlc"] >= 1 and e["not_j1939"] == 1
    assert e["wrong_source"] >= 1 and e["not_for_us"] >= 2
    assert e["error_frame"] == 1 and e["remote_frame"] == 1
    assert e["handler_error"] == 0
    assert len(h.commands) == n
    h.run(0.05)  # still transmitting
    diag = {d.name: d for d in h.bridge.diagnostics(h.t)}
    assert diag["rx errors"].level == 1


def test_any_source_when_ecu_address_minus_one(codec: J1939Codec) -> None:
    h = Harness(codec, ecu_address=-1)
    _currents(h, 400.0, 0.0, 0.0, source=0x44)
    assert h.commands[-1].pump_current_a == pytest.approx(0.4)


def test_requests_answered_and_nacked(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.bridge.update_plant(PlantState(engine_speed=100.0), h.t)
    n_eec1, n_ac = len(h.frames("EEC1")), len(h.frames("AC"))
    h.rx("RQST", {"RequestedPGN": 0xF004}, dest=0x00)  # EEC1 from the engine
    assert len(h.frames("EEC1")) == n_eec1 + 1
    h.rx("RQST", {"RequestedPGN": 0xF004}, dest=0xFF)  # global: engine answers
    assert len(h.frames("EEC1")) == n_eec1 + 2
    h.rx("RQST", {"RequestedPGN": 0xEE00}, dest=0xFF)  # address claimed: every CA
    assert len(h.frames("AC")) == n_ac + 3
    h.rx("RQST", {"RequestedPGN": 0xEE00}, dest=0x03)
    assert h.frames("AC")[-1].arbitration_id & 0xFF == 0x03
    h.rx("RQST", {"RequestedPGN": 0xFEE5}, dest=0x00)  # engine hours (not sent): NACK
    ack = h.frames("ACKM")
    assert len(ack) == 1 and ack[0].arbitration_id == 0x18E8FF00
    v = codec.decode(ack[0].arbitration_id, ack[0].data).values
    assert (v["AckControl"], v["AckAddress"], v["AckPGN"]) == (1, 0x27, 0xFEE5)
    h.rx("RQST", {"RequestedPGN": 0xFEE5}, dest=0xFF)  # global: no NACK
    assert len(h.frames("ACKM")) == 1
    h.rx("RQST", {"RequestedPGN": 0xF004}, dest=0x10)  # to somebody else: ignored
    assert len(h.frames("EEC1")) == n_eec1 + 2


def test_bridge_loses_address_and_goes_silent(codec: J1939Codec) -> None:
    h = Harness(codec)
    winner = Name(identity_number=1).value  # lower than the bridge's engine NAME
    h.rx("AC", Name.from_value(winner).to_signals(), source=0x00, dest=0xFF)
    h.run(0.2)
    st = h.bridge.claim_states()
    assert st["engine"] is ClaimState.CANNOT_CLAIM and st["transmission"] is ClaimState.CLAIMED
    assert h.frames("AC")[-1].arbitration_id == 0x18EEFFFE  # cannot claim from 254
    n = len(h.frames("EEC1"))
    h.run(0.1)
    assert len(h.frames("EEC1")) == n  # no more engine traffic
    # TSC1 to DA 0 now belongs to the real engine: not ours
    h.rx("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 900.0}, dest=0)
    assert h.bridge.dispatcher.errors["not_for_us"] == 1
    diag = {d.name: d for d in h.bridge.diagnostics(h.t)}
    assert diag["address claim"].level == 2
    # a contender with a higher NAME: the bridge defends
    loser = Name(identity_number=0x1FFFFF, function=200).value
    n_ac = len(h.frames("AC"))
    h.rx("AC", Name.from_value(loser).to_signals(), source=0x03, dest=0xFF)
    assert len(h.frames("AC")) == n_ac + 1 and h.frames("AC")[-1].arbitration_id & 0xFF == 3


def test_transmit_failure_counted(codec: J1939Codec) -> None:
    h = Harness(codec)
    h.ok = False
    h.run(0.05)
    assert h.bridge.tx_failed["EEC1"] >= 4
    h.ok = True
    h.run(0.05)
    assert h.frames("EEC1")


def test_mirror_mode_puts_controller_commands_on_the_bus(codec: J1939Codec) -> None:
    h = Harness(codec, mode=Mode.MIRROR)
    claims = sorted(m.arbitration_id & 0xFF for m in h.frames("AC"))
    assert claims == [0x00, 0x03, 0x05, 0x27]
    cmd = Command(
        pump_current_a=0.7,
        motor_current=0.4,
        engine_speed_request=1800 * 2 * math.pi / 60,
        gear_request=2,
        brake_torque_front=250.0,
        diff_lock=True,
    )
    h.bridge.update_command(cmd, h.t)
    tsc1, hcmd1 = h.frames("TSC1")[-1], h.frames("HCMD1")[-1]
    assert tsc1.arbitration_id == 0x0C000027 and hcmd1.arbitration_id == 0x0CEF0327
    assert tsc1.data[1:3] == bytes([0x40, 0x38]) and tsc1.data[0] & 3 == 1
    v = codec.decode(hcmd1.arbitration_id, hcmd1.data).values
    assert (v["EdcCurrentA"], v["EdcCurrentB"], v["D8Current"]) == (700.0, 0.0, 400.0)
    h.run(0.06)
    assert h.frames("TC1")[-1].arbitration_id == 0x0C010327
    assert h.last("TC1")["TransRqedGear"] == 2
    assert h.last("HCMD2")["BrakeTorqueFrontRq"] == 250 and h.last("HCMD2")["DiffLockRq"] == 1
    assert not h.commands  # mirror mode never publishes actuator_command
    # controller silent -> the mirrored ECU goes silent too
    h.run(0.1)
    n = len(h.frames("HCMD2"))
    h.run(0.1)
    assert len(h.frames("HCMD2")) == n


# --- receive queue under a flood ---------------------------------------------------------------


def _m(fid: int, data: bytes = bytes(8)) -> can.Message:
    return can.Message(arbitration_id=fid, data=data, is_extended_id=True)


def test_coalesce_keeps_the_newest_frame_per_identifier() -> None:
    from mwm_can_bridge.j1939.runner import coalesce

    h1a, h1b = _m(0x0CEF0327, b"\x01" * 8), _m(0x0CEF0327, b"\x02" * 8)
    junk = _m(0x18FECA11)
    ac_x, ac_y, ac_x2 = (
        _m(0x18EEFF44, b"\x10" * 8),
        _m(0x18EEFF44, b"\x20" * 8),
        _m(0x18EEFF44, b"\x10" * 8),
    )
    out = coalesce([h1a, junk, h1b, ac_x, ac_y, ac_x2])
    assert out == [junk, h1b, ac_y, ac_x2]  # claims of different NAMEs on one ID all kept
    assert coalesce([h1a]) == [h1a]


def test_rx_queue_drops_oldest_and_reports_overload() -> None:
    from mwm_can_bridge.j1939.runner import RxQueue

    q = RxQueue(size=4, wall=lambda: 100.0)
    for k in range(6):
        q.put(_m(0x18FF0000 + k))
    q.put(_m(0x18FF0005))  # same ID as the newest: superseded when taken
    batch = q.take(0.0)
    assert [m.arbitration_id & 0xFF for m in batch] == [3, 4, 5]
    assert (q.dropped_full, q.superseded, q.dropped, q.depth_max) == (3, 1, 4, 4)
    m = _m(0x18FF0001)
    m.timestamp = 99.75
    q.note_age(m)
    item = q.diag_item(time.monotonic())
    assert item.level == 1 and "overloaded" in item.message
    assert item.values["rx_dropped_backlog"] == "4" and item.values["rx_backlog_age_ms"] == "250.0"
    q.last_drop = time.monotonic() - 5.0
    item = q.diag_item(time.monotonic())
    assert item.level == 0 and item.values["rx_backlog_age_ms"] == "0.0"
    assert item.values["rx_backlog_age_max_ms"] == "250.0"
