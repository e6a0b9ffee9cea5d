"""J1939-73 DM1 / DM2 / DM11 and the DTC monitor: bytes by hand from the standard, debounce and
occurrence counts in machine time, the bridge's schedule, requests over TP, the README table."""

from __future__ import annotations

import re
from pathlib import Path

import can
import pytest

from mwm_can_bridge.j1939.bridge import BridgeConfig, J1939Bridge, Mode
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.dm import decode_dm, encode_dm
from mwm_can_bridge.j1939.dtc import (
    DTC_TABLE,
    PROPRIETARY_SPNS,
    Dtc,
    DtcMonitor,
    Lamps,
    default_facts,
    dtc_series,
    markdown_table,
)
from mwm_can_bridge.j1939.tp import TpConfig, Transport
from mwm_common.messages import MachineState
from mwm_common.schema import extract_block

PKG = Path(__file__).resolve().parents[1]


def h(text: str) -> bytes:
    return bytes.fromhex(text)


# -- layouts ---------------------------------------------------------------------------------


def test_dm1_bytes_by_hand(codec: J1939Codec) -> None:
    # no fault: lamps off (00 each), flash 11 (do not flash), DTC 00 00 00 00, FF FF
    assert encode_dm(codec, "DM1", Lamps(), []) == h("00 FF 00 00 00 00 FF FF")
    # SPN 190 = 0x0000BE, FMI 0, OC 1, CM 0; red stop lamp = byte 1 bits 5-6 = 01 -> 0x10
    one = encode_dm(codec, "DM1", Lamps(rsl=True), [Dtc(190, 0, 1)])
    assert one == h("10 FF BE 00 00 01 FF FF")
    # SPN 520192 = 0x7F000: bytes 3-4 00 F0, byte 5 = FMI 5 | (0x7 << 5) = 0xE5; amber = 0x04
    assert encode_dm(codec, "DM1", Lamps(awl=True), [Dtc(520192, 5, 3)]) == h(
        "04 FF 00 F0 E5 03 FF FF"
    )
    two = encode_dm(codec, "DM1", Lamps(rsl=True, awl=True), [Dtc(190, 0, 1), Dtc(520192, 5, 3)])
    assert two == h("14 FF BE 00 00 01 00 F0 E5 03")  # 2 + 4 x 2 bytes: sent by TP
    # MIL bits 7-8, protect lamp bits 1-2; SPN 84 FMI 12 OC 126
    assert encode_dm(codec, "DM2", Lamps(mil=True, pl=True), [Dtc(84, 12, 126)]) == h(
        "41 FF 54 00 0C 7E FF FF"
    )


def test_dm_decode_by_hand(codec: J1939Codec) -> None:
    assert decode_dm(codec, "DM1", h("00 FF 00 00 00 00 FF FF")) == (Lamps(), [])
    lamps, dtcs = decode_dm(codec, "DM1", h("14 FF BE 00 00 01 00 F0 E5 03"))
    assert lamps == Lamps(rsl=True, awl=True)
    assert dtcs == [Dtc(190, 0, 1), Dtc(520192, 5, 3)]
    _, one = decode_dm(codec, "DM2", h("00 FF 54 00 0C 7E FF FF"))
    assert one == [Dtc(84, 12, 126)]
    with pytest.raises(ValueError):
        encode_dm(codec, "DM1", Lamps(), [Dtc(1 << 19, 0, 1)])


# -- monitor ---------------------------------------------------------------------------------


def st(t: float, faults: str = "", **kw: object) -> MachineState:
    base: dict[str, object] = {
        "sim_time": t,
        "engine_speed": 157.08,  # 1500 1/min
        "pressure_a": 25e5,
        "pressure_b": 25e5,
        "active_faults": faults,
    }
    base.update(kw)
    return MachineState(**base)  # type: ignore[arg-type]


def run(mon: DtcMonitor, t0: float, t1: float, dt: float = 0.01, **kw: object) -> None:
    n = round((t1 - t0) / dt)
    for i in range(n + 1):
        mon.update(st(t0 + i * dt, **kw))  # type: ignore[arg-type]


def test_overspeed_debounce_occurrences_and_previously_active() -> None:
    assert default_facts().overspeed_rpm == 2800.0  # plant engine.overspeed_rpm
    mon = DtcMonitor()
    over = 300.0  # rad/s = 2865 1/min > 2800
    run(mon, 0.0, 0.09, engine_speed=over)
    assert mon.active("engine") == []  # 90 ms < 100 ms debounce
    run(mon, 0.10, 0.10, engine_speed=over)
    assert mon.active("engine") == [Dtc(190, 0, 1)] and mon.lamps("engine") == Lamps(rsl=True)
    run(mon, 0.11, 1.10, engine_speed=200.0)  # below: inactive only after 1 s
    assert mon.active("engine") == [Dtc(190, 0, 1)]
    run(mon, 1.11, 1.12, engine_speed=200.0)
    assert mon.active("engine") == [] and mon.previously_active("engine") == [Dtc(190, 0, 1)]
    run(mon, 2.0, 2.2, engine_speed=over)  # second occurrence
    assert mon.active("engine") == [Dtc(190, 0, 2)] and mon.previously_active("engine") == []
    assert mon.text() == "engine:190.0"
    # 293 rad/s = 2798 1/min: not over 2800
    mon2 = DtcMonitor()
    run(mon2, 0.0, 1.0, engine_speed=293.0)
    assert mon2.active("engine") == []


def test_sensor_faults_give_fmi_12_and_2_and_hide_the_overspeed() -> None:
    mon = DtcMonitor()
    run(mon, 0.0, 0.6, faults="engine_speed.not_available", engine_speed=300.0)
    assert mon.active("engine") == [Dtc(190, 12, 1)]  # no reading: no overspeed either
    mon = DtcMonitor()
    run(mon, 0.0, 0.6, faults="wheel_speed.dropout=0.5;pressure_b.not_available")
    assert mon.active("engine") == [Dtc(84, 2, 1)]
    assert mon.active("transmission") == [Dtc(520196, 12, 1)]
    mon = DtcMonitor()
    run(mon, 0.0, 2.0, faults="engine_speed.offset=10;pressure_a.gain=1.1")
    assert mon.text() == ""  # plausible readings: not detectable


def test_coils_on_the_transmission_or_the_hst_controller_in_mirror_mode() -> None:
    mon = DtcMonitor()
    run(mon, 0.0, 0.19, faults="edc_a.open;d8.short")
    assert mon.text() == ""
    run(mon, 0.20, 0.20, faults="edc_a.open;d8.short")
    assert mon.active("transmission") == [Dtc(520192, 5, 1), Dtc(520194, 6, 1)]
    assert mon.lamps("transmission") == Lamps(rsl=True, awl=True)
    mir = DtcMonitor(mirror=True)
    run(mir, 0.0, 0.6, faults="edc_b.short;pressure_a.not_available")
    assert mir.active("ecu") == [Dtc(520195, 12, 1), Dtc(520193, 6, 1)]
    assert mir.active("transmission") == [Dtc(520195, 12, 1)]  # the sensor, not the coil


def test_charge_pressure_low_and_relief_open_too_long() -> None:
    mon = DtcMonitor()  # 60 % of 25 bar = 15 bar, 1 s
    run(mon, 0.0, 2.0, pressure_a=15.5e5, pressure_b=300e5)
    assert mon.active("transmission") == []
    run(mon, 2.01, 2.99, pressure_a=14.5e5, pressure_b=300e5)
    assert mon.active("transmission") == []
    run(mon, 3.0, 3.01, pressure_a=14.5e5, pressure_b=300e5)
    assert mon.active("transmission") == [Dtc(520199, 1, 1)]
    stopped = DtcMonitor()  # engine stopped: no charge pump, no DTC
    run(stopped, 0.0, 2.0, engine_speed=0.0, pressure_a=0.0, pressure_b=0.0)
    assert stopped.text() == ""
    rel = DtcMonitor()
    run(rel, 0.0, 1.9, relief_valve_open=True)
    run(rel, 1.91, 3.0, relief_valve_open=False)
    assert rel.text() == ""  # 1.9 s open: not too long
    run(rel, 4.0, 6.0, relief_valve_open=True)
    assert rel.active("transmission") == [Dtc(520200, 16, 1)]


def test_dm11_clear_forgets_and_a_holding_condition_returns() -> None:
    mon = DtcMonitor()
    run(mon, 0.0, 0.5, faults="edc_a.open")
    run(mon, 0.51, 2.0)  # edc_a inactive: previously active, OC 1
    run(mon, 2.01, 3.0, faults="d8.open")  # d8 active
    assert mon.previously_active("transmission") == [Dtc(520192, 5, 1)]
    assert mon.clear("transmission")
    assert mon.previously_active("transmission") == [] and mon.active("transmission") == []
    run(mon, 3.01, 3.21, faults="d8.open")
    assert mon.active("transmission") == [Dtc(520194, 5, 1)]  # back after 0.2 s, OC 1
    assert not DtcMonitor().clear("engine")


def test_offline_series() -> None:
    states = [st(i * 0.1, "edc_a.open" if i < 5 else "") for i in range(25)]
    col = dtc_series(states)
    assert col[1] == "" and col[2] == "transmission:520192.5"  # on at 0.2 s
    assert col[14] == "transmission:520192.5" and col[15] == ""  # off 1 s after 0.5 s


def test_table_is_consistent_and_the_readme_and_dbc_follow_it(codec: J1939Codec) -> None:
    keys = [(d.ca, d.spn, d.fmi) for d in DTC_TABLE]
    assert len(keys) == len(set(keys))
    props = sorted({d.spn for d in DTC_TABLE if d.spn >= 520192})
    assert all(s in PROPRIETARY_SPNS for s in props)
    assert {d.spn for d in DTC_TABLE} - set(props) == {84, 190}  # the standard's SPNs
    readme = (PKG / "README.md").read_text()
    assert extract_block(readme, "DTC table") == markdown_table()
    comment = codec.message("DM1").message.signals[8].comment or ""
    lo, hi = re.search(r"(\d{6})\.\.(\d{6})", comment).groups()  # type: ignore[union-attr]
    assert (int(lo), int(hi)) == (props[0], props[-1])


# -- the bridge ------------------------------------------------------------------------------


class Bench:
    """The bridge core with a fake bus and an ECU-side transport at 0x27."""

    def __init__(self, codec: J1939Codec, **cfg: object) -> None:
        self.codec = codec
        self.sent: list[tuple[float, can.Message]] = []
        self.t = 0.0
        self.bridge = J1939Bridge(codec, BridgeConfig(**cfg), self._send, rng=lambda: 0.0)  # type: ignore[arg-type]
        self.got: list[tuple[int, int, int, bytes]] = []
        self.ecu_cts = True
        self.ecu = Transport(self._ecu_send, lambda *m: self.got.append(m), lambda a: a == 0x27)
        self.ecu.cfg = TpConfig()
        self.faults = ""
        self.bridge.start(0.0)

    def _send(self, m: can.Message) -> bool:
        self.sent.append((self.t, m))
        fid = m.arbitration_id
        if (fid >> 16) & 0xFF in (0xEC, 0xEB):
            da = (fid >> 8) & 0xFF
            if da == 0xFF or (da == 0x27 and self.ecu_cts):
                self.ecu.handle((fid >> 8) & 0x3FF00, fid & 0xFF, da, bytes(m.data), self.t)
        return True

    def _ecu_send(self, kind: str, fid: int, data: bytes) -> bool:
        self.bridge.handle_frame(can.Message(arbitration_id=fid, data=data), self.t)
        return True

    def run(self, dt: float, step: float = 0.001) -> None:
        end = self.t + dt
        while self.t < end - 1e-12:
            self.t += step
            if round(self.t / step) % 10 == 0:
                self.bridge.update_plant(st(self.t, self.faults), self.t)
            self.bridge.poll(self.t)
            self.ecu.poll(self.t)

    def request(self, pgn: int, dest: int) -> None:
        fid, data = self.codec.encode("RQST", {"RequestedPGN": pgn}, source=0x27, destination=dest)
        self.bridge.handle_frame(can.Message(arbitration_id=fid, data=data), self.t)

    def frames(self, pf_ps_sa: int, since: float = -1.0) -> list[tuple[float, bytes]]:
        return [
            (t, bytes(m.data))
            for t, m in self.sent
            if m.arbitration_id & 0xFFFFFF == pf_ps_sa and t > since
        ]


def test_no_fault_dm1_every_second_from_engine_and_transmission(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.run(3.3)
    for sa in (0x00, 0x03):
        f = b.frames(0xFECA00 | sa)
        assert [round(t, 3) for t, _ in f] == [0.25, 1.25, 2.25, 3.25]  # after the claim
        assert all(d == h("00 FF 00 00 00 00 FF FF") for _, d in f)
    assert not b.frames(0xFECA05)  # the cab has no DTCs
    dm1 = [m for _, m in b.sent if m.arbitration_id >> 8 & 0xFFFF == 0xFECA]
    assert all(m.arbitration_id >> 26 == 6 for m in dm1)  # priority 6


def test_two_faults_dm1_by_bam_on_change_then_every_second(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.run(0.5)
    b.faults = "pressure_a.not_available;edc_a.open"
    b.run(2.2)
    # edc_a.open after 0.2 s: one DTC, single frame at once (on change)
    single = b.frames(0xFECA03, since=0.5)
    assert single[0] == (pytest.approx(0.71, abs=0.011), h("10 FF 00 F0 E5 01 FF FF"))
    # pressure A (FMI 12) after 0.5 s: 2 DTCs, 10 bytes by BAM from 0x03
    bams = [(t, d) for t, d in b.frames(0xECFF03) if d[0] == 0x20]
    assert bams[0] == (pytest.approx(1.01, abs=0.011), h("20 0A 00 02 FF CA FE 00"))
    dts = b.frames(0xEBFF03)
    assert dts[0][1] == h("01 14 FF 03 F0 EC 01 00") and dts[1][1] == h("02 F0 E5 01 FF FF FF FF")
    assert dts[0][0] - bams[0][0] == pytest.approx(0.05, abs=0.0011)
    assert (0xFECA, 0x03, 0xFF, h("14 FF 03 F0 EC 01 00 F0 E5 01")) in b.got
    assert round(bams[1][0] - bams[0][0], 3) == 1.0  # then every 1 s
    assert b.frames(0xFECA00, since=0.5)[0][1] == h("00 FF 00 00 00 00 FF FF")  # engine: none


def test_on_change_dm1_at_most_every_100ms(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.run(0.5)
    b.faults = "edc_a.open"
    b.run(0.23)  # active at 0.71: DM1 at once
    b.request(65235, 0x03)  # DM11 at 0.73: a change 20 ms after that DM1
    b.run(0.4)  # edc_a.open still holds: active again 0.2 s later
    got = b.frames(0xFECA03, since=0.5)
    assert [round(t, 3) for t, _ in got] == [0.71, 0.81, 0.94]
    assert [d[2:6] for _, d in got] == [h("00 F0 E5 01"), h("00 00 00 00"), h("00 F0 E5 01")]


def test_dm2_by_rts_cts_dm11_ack_and_counters(codec: J1939Codec) -> None:
    b = Bench(codec)
    b.faults = "pressure_b.dropout=1;d8.short"
    b.run(1.0)
    b.faults = ""
    b.run(1.5)  # both inactive: previously active
    b.request(65227, 0x03)  # DM2 to the transmission
    rts = b.frames(0xEC2703)
    assert rts[0][1] == h("10 0A 00 02 FF CB FE 00")  # RTS 10 bytes, 2 packets, PGN 65227
    b.run(0.01)
    assert (65227, 0x03, 0x27, h("00 FF 04 F0 E2 01 02 F0 E6 01")) in b.got
    b.request(65227, 0xFF)  # global: BAM
    assert b.frames(0xECFF03)[-1][1] == h("20 0A 00 02 FF CB FE 00")
    b.request(65227, 0x00)  # engine: nothing previously active, single frame
    assert b.frames(0xFECB00)[-1][1] == h("00 FF 00 00 00 00 FF FF")
    b.run(0.2)
    b.request(65235, 0x03)  # DM11 to the transmission: ACK
    ack = b.frames(0xE8FF03)
    assert ack[-1][1] == h("00 FF FF FF 27 D3 FE 00")
    b.request(65227, 0x03)
    assert b.frames(0xFECB03)[-1][1] == h("00 FF 00 00 00 00 FF FF")
    b.request(65227, 0x05)  # the cab has no DTCs: NACK
    assert b.frames(0xE8FF05)[-1][1] == h("01 FF FF FF 27 CB FE 00")
    # an ECU that never sends its CTS: T3, abort, counted in the diagnostics
    b.faults = "pressure_b.dropout=1;d8.short"
    b.run(1.0)
    b.faults = ""
    b.run(1.5)
    b.ecu_cts = False
    b.request(65227, 0x03)
    b.run(1.3)
    assert b.frames(0xEC2703)[-1][1] == h("FF 03 FF FF FF CB FE 00")
    errs = next(i for i in b.bridge.diagnostics(b.t) if i.name == "rx errors").values
    assert errs["event.tp_timeout_t3"] == "1" and errs["event.tp_abort_sent"] == "1"


def test_mirror_mode_hst_controller_reports_its_coils(codec: J1939Codec) -> None:
    b = Bench(codec, mode=Mode.MIRROR)
    b.faults = "edc_b.open"
    b.run(1.0)
    assert b.frames(0xFECA27)[-1][1] == h("10 FF 01 F0 E5 01 FF FF")  # 520193 FMI 5, RSL
    assert b.frames(0xFECA03)[-1][1] == h("00 FF 00 00 00 00 FF FF")


# every DTC of the table, from its plant condition to the DM1 on the bus: (source address, SPN,
# FMI) written by hand from the README table
EFFECTS: list[tuple[str, dict[str, object], tuple[int, int, int]]] = [
    ("", {"engine_speed": 300.0}, (0x00, 190, 0)),  # 2865 1/min > 2800: overspeed
    ("engine_speed.dropout=1", {}, (0x00, 190, 2)),
    ("engine_speed.not_available", {}, (0x00, 190, 12)),
    ("wheel_speed.dropout=0.5", {}, (0x00, 84, 2)),
    ("wheel_speed.not_available", {}, (0x00, 84, 12)),
    ("pressure_a.dropout=1", {}, (0x03, 520195, 2)),
    ("pressure_a.not_available", {}, (0x03, 520195, 12)),
    ("pressure_b.dropout=1", {}, (0x03, 520196, 2)),
    ("pressure_b.not_available", {}, (0x03, 520196, 12)),
    ("pump_displacement.dropout=1", {}, (0x03, 520197, 2)),
    ("pump_displacement.not_available", {}, (0x03, 520197, 12)),
    ("motor_displacement.dropout=1", {}, (0x03, 520198, 2)),
    ("motor_displacement.not_available", {}, (0x03, 520198, 12)),
    ("edc_a.open", {}, (0x03, 520192, 5)),
    ("edc_a.short", {}, (0x03, 520192, 6)),
    ("edc_b.open", {}, (0x03, 520193, 5)),
    ("edc_b.short", {}, (0x03, 520193, 6)),
    ("d8.open", {}, (0x03, 520194, 5)),
    ("d8.short", {}, (0x03, 520194, 6)),
    ("", {"pressure_a": 10e5}, (0x03, 520199, 1)),  # 10 bar < 15 bar with the engine running
    ("", {"relief_valve_open": True}, (0x03, 520200, 16)),
]


def test_every_table_entry_has_a_bus_test() -> None:
    sa = {"engine": 0x00, "transmission": 0x03}
    assert sorted(e[2] for e in EFFECTS) == sorted((sa[d.ca], d.spn, d.fmi) for d in DTC_TABLE)


@pytest.mark.parametrize(("faults", "state", "dtc"), EFFECTS, ids=[str(e[2]) for e in EFFECTS])
def test_each_fault_reaches_the_bus(
    codec: J1939Codec, faults: str, state: dict[str, object], dtc: tuple[int, int, int]
) -> None:
    sa, spn, fmi = dtc
    b = Bench(codec)
    b.faults = faults
    orig = b.bridge.update_plant

    def update(s: MachineState, now: float) -> None:
        orig(st(s.sim_time, s.active_faults, **state), now)  # type: ignore[arg-type]

    b.bridge.update_plant = update  # type: ignore[method-assign]
    b.run(2.6, step=0.002)  # longest on debounce 2 s + the 0.25 s claim
    seen = [
        d
        for t, d in b.frames(0xFECA00 | sa)
        if d[2:6] == (spn & 0xFFFF).to_bytes(2, "little") + bytes([fmi | (spn >> 16) << 5, 1])
    ]
    assert seen, [(t, d.hex()) for t, d in b.frames(0xFECA00 | sa)][-3:]
    other = 0x03 if sa == 0x00 else 0x00
    assert b.frames(0xFECA00 | other)[-1][1] == h("00 FF 00 00 00 00 FF FF")  # only that CA
