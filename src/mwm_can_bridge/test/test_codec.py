"""Codec tests: frame IDs and bytes computed by hand from J1939-21/-71, NA/error, round trips."""

from __future__ import annotations

import math
import os

import pytest

from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.codec import (
    ERROR,
    NA,
    BadDlc,
    J1939Codec,
    NotJ1939,
    Status,
    UnknownPgn,
)
from mwm_can_bridge.j1939.ids import pack_id, pgn_of, unpack_id

# --- identifiers (J1939-21: priority << 26 | PGN << 8 | SA; PDU1: PS = destination) -----------


def test_ids_by_hand(codec: J1939Codec) -> None:
    # EEC1 PGN 61444 = 0xF004, priority 3, SA 0: (3 << 26) | (0xF004 << 8) | 0 = 0x0CF00400
    assert codec.encode("EEC1", {}, source=0x00)[0] == 0x0CF00400
    # TSC1 PGN 0 to DA 0 from SA 0x27, priority 3: 0x0C000027
    assert codec.encode("TSC1", {}, source=0x27, destination=0x00)[0] == 0x0C000027
    # CCVS1 PGN 65265 = 0xFEF1, priority 6: (6 << 26) | 0xFEF100 = 0x18FEF100
    assert codec.encode("CCVS1", {})[0] == 0x18FEF100
    assert codec.encode("LFE1", {})[0] == 0x18FEF200
    assert codec.encode("EEC2", {})[0] == 0x0CF00300
    assert codec.encode("ETC1", {}, source=3)[0] == 0x0CF00203
    assert codec.encode("ETC2", {}, source=3)[0] == 0x18F00503
    # TC1 PGN 256 to DA 3: PF 0x01 PS 0x03
    assert codec.encode("TC1", {}, source=0x27, destination=3)[0] == 0x0C010327
    # PropA PGN 61184 = 0xEF00 to DA 3
    assert codec.encode("HCMD1", {}, source=0x27, destination=3)[0] == 0x0CEF0327
    # Request to global from 0x27, priority 6: 0x18EAFF27
    assert codec.encode("RQST", {}, source=0x27, destination=0xFF)[0] == 0x18EAFF27
    assert codec.encode("AC", {}, source=0x00)[0] == 0x18EEFF00


def test_id_helpers() -> None:
    assert pgn_of(0x0C000027) == 0
    assert pgn_of(0x18EAFF27) == 0xEA00
    assert pgn_of(0x18FEF100) == 0xFEF1
    i = unpack_id(0x0CEF0327)
    assert (i.priority, i.pgn, i.source, i.destination) == (3, 0xEF00, 0x27, 3)
    assert unpack_id(0x18FEF100).destination is None
    assert pack_id(0xFEF1, 0x00, priority=6) == 0x18FEF100
    with pytest.raises(ValueError):
        pack_id(0xFEF1, 0, destination=3)  # PDU2 has no destination
    with pytest.raises(ValueError):
        pack_id(0xF004, 256)


def test_pgns_are_the_standard_ones(codec: J1939Codec) -> None:
    expected = {
        "EEC1": 61444,
        "EEC2": 61443,
        "LFE1": 65266,
        "CCVS1": 65265,
        "ETC1": 61442,
        "ETC2": 61445,
        "TSC1": 0,
        "TC1": 256,
        "RQST": 59904,
        "AC": 60928,
        "ACKM": 59392,
        "HCMD1": 61184,
    }
    for name, pgn in expected.items():
        assert codec.message(name).pgn == pgn, name
    for name in ("HSTS1", "HSTS2", "OPI1", "HCMD2"):
        assert 0xFF00 <= codec.message(name).pgn <= 0xFFFF  # Proprietary B


# --- bytes by hand ---------------------------------------------------------------------------


def test_eec1_engine_speed_bytes(codec: J1939Codec) -> None:
    # SPN 190: 0.125 rpm/bit, bytes 4-5 (1-based) -> 1500 rpm = 12000 = 0x2EE0, little endian
    _, data = codec.encode("EEC1", {"EngineSpeed": 1500.0})
    assert data[3] == 0xE0 and data[4] == 0x2E
    # everything else not available (0xFF; 4-bit fields 0xF)
    assert data == bytes([0xFF, 0xFF, 0xFF, 0xE0, 0x2E, 0xFF, 0xFF, 0xFF])
    # actual torque SPN 513 byte 3: 1 %/bit, -125 offset: 50 % -> 175 = 0xAF
    _, data = codec.encode("EEC1", {"ActualEngPercentTorque": 50.0})
    assert data[2] == 0xAF
    # -125 % -> 0
    assert codec.encode("EEC1", {"ActualEngPercentTorque": -125.0})[1][2] == 0x00


def test_lfe1_ccvs1_tsc1_bytes(codec: J1939Codec) -> None:
    # SPN 183: 0.05 L/h per bit, bytes 1-2: 12.5 L/h = 250 = 0x00FA
    _, data = codec.encode("LFE1", {"EngFuelRate": 12.5})
    assert data[0:2] == bytes([0xFA, 0x00])
    # SPN 84: 1/256 km/h per bit, bytes 2-3: 20 km/h = 5120 = 0x1400
    _, data = codec.encode("CCVS1", {"WheelBasedVehicleSpeed": 20.0})
    assert data[1:3] == bytes([0x00, 0x14])
    # SPN 597 brake switch: byte 4 bits 5-6 (start bit 28): on = 01
    _, data = codec.encode("CCVS1", {"BrakeSwitch": 1})
    assert (data[3] >> 4) & 0x3 == 0b01
    # SPN 898: 0.125 rpm/bit, bytes 2-3: 1800 rpm = 14400 = 0x3840; SPN 695 bits 1-2 = 01
    _, data = codec.encode("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800.0})
    assert data[1:3] == bytes([0x40, 0x38])
    assert data[0] & 0x3 == 0b01
    # SPN 524/523 gears: offset -125: gear 2 -> 127, neutral -> 125
    _, data = codec.encode("ETC2", {"TransSelectedGear": 2, "TransCurrentGear": 0})
    assert data[0] == 127 and data[3] == 125
    # SPN 91 accelerator pedal: 0.4 %/bit, byte 2: 50 % -> 125
    assert codec.encode("EEC2", {"AccelPedalPos1": 50.0})[1][1] == 125
    # HCMD1: 0.1 mA/bit: 820 mA -> 8200 = 0x2008
    _, data = codec.encode("HCMD1", {"EdcCurrentA": 820.0, "EdcCurrentB": 0.0, "D8Current": 594})
    assert data[0:2] == bytes([0x08, 0x20]) and data[2:4] == b"\x00\x00"
    assert data[4:6] == (5940).to_bytes(2, "little")
    # Request: 3 bytes, PGN little endian
    assert codec.encode("RQST", {"RequestedPGN": 0xFEF1})[1] == bytes([0xF1, 0xFE, 0x00])


def test_not_available_and_error_encodings(codec: J1939Codec) -> None:
    _, data = codec.encode("EEC1", {"EngineSpeed": NA})
    assert data[3:5] == b"\xff\xff"
    _, data = codec.encode("EEC1", {"EngineSpeed": ERROR, "ActualEngPercentTorque": ERROR})
    assert data[3:5] == bytes([0xFF, 0xFE])  # 0xFEFF: error indicator (MSB 0xFE)
    assert data[2] == 0xFE
    _, data = codec.encode("EEC1", {"EngineSpeed": math.nan})
    assert data[4] == 0xFE
    _, data = codec.encode("CCVS1", {"BrakeSwitch": ERROR})
    assert (data[3] >> 4) & 0x3 == 0b10
    with pytest.raises(ValueError):
        codec.encode("EEC1", {"SrcAddrOfControllingDevForEngCtrl": ERROR})  # plain data field


def test_decode_na_error_indicator(codec: J1939Codec) -> None:
    fid = 0x0CF00400
    d = codec.decode(fid, bytes([0xFF] * 8))
    assert d.status["EngineSpeed"] is Status.NOT_AVAILABLE and d.value("EngineSpeed") is None
    d = codec.decode(fid, bytes([0xFF, 0xFF, 0xFF, 0x00, 0xFE, 0xFF, 0xFF, 0xFF]))
    assert d.status["EngineSpeed"] is Status.ERROR
    d = codec.decode(fid, bytes([0xFF, 0xFF, 0xFF, 0x00, 0xFB, 0xFF, 0xFF, 0xFF]))
    assert d.status["EngineSpeed"] is Status.INDICATOR
    d = codec.decode(fid, bytes([0xFF, 0xFF, 0xFF, 0xFF, 0xFA, 0xFF, 0xFF, 0xFF]))
    assert d.status["EngineSpeed"] is Status.VALID
    assert d.value("EngineSpeed") == pytest.approx(8031.875)
    # 2-bit state: 10 = error, 11 = NA
    d = codec.decode(0x18FEF100, bytes([0xFF, 0, 0, 0b11101111, 0xFF, 0xFF, 0xFF, 0xFF]))
    assert d.status["BrakeSwitch"] is Status.ERROR
    # TSC1 override mode uses all 4 codes: 3 is data, not "not available"
    d = codec.decode(0x0C000027, bytes([0xFF] * 8))
    assert d.status["EngOverrideCtrlMode"] is Status.VALID and d.value("EngOverrideCtrlMode") == 3


def test_range_checks(codec: J1939Codec) -> None:
    clamped: list[str] = []
    _, data = codec.encode("CCVS1", {"WheelBasedVehicleSpeed": 300.0}, clamped=clamped)
    assert clamped == ["WheelBasedVehicleSpeed"]
    assert data[1:3] == bytes([0xFF, 0xFA])  # 250.996 km/h = 0xFAFF, never into 0xFB..
    clamped.clear()
    _, data = codec.encode("EEC1", {"ActualEngPercentTorque": -200.0}, clamped=clamped)
    assert data[2] == 0 and clamped == ["ActualEngPercentTorque"]
    # received EDC current above its 920 mA limit: OUT_OF_RANGE
    raw = (9300).to_bytes(2, "little") + b"\x00\x00\x00\x00\xff\xff"
    d = codec.decode(0x0CEF0327, raw)
    assert d.status["EdcCurrentA"] is Status.OUT_OF_RANGE


def test_decode_errors(codec: J1939Codec) -> None:
    with pytest.raises(UnknownPgn):
        codec.decode(0x18FEE500, bytes(8))  # engine hours: not in the DBC
    with pytest.raises(BadDlc):
        codec.decode(0x0CF00400, bytes(7))
    with pytest.raises(NotJ1939):
        codec.decode(0x123, bytes(8), is_extended=False)
    d = codec.decode(0x18EA0027, bytes([0x04, 0xF0, 0x00, 0xFF, 0xFF]))  # padded Request
    assert d.raw["RequestedPGN"] == 0xF004 and d.destination == 0


def _samples(lo: float, hi: float) -> list[float]:
    return [lo, hi, lo + (hi - lo) * 0.37, lo + (hi - lo) * 0.5]


def test_round_trip_every_signal(codec: J1939Codec) -> None:
    """Every signal of every message: min, max and two interior values survive encode/decode
    within half a bit; not available survives as not available."""
    for name, spec in codec.messages.items():
        if spec.message.is_multiplexed():
            continue  # TP.CM: packed by tp.py, its DBC layout is checked in test_tp.py
        dest = None if spec.default_destination is None else 0x03
        for sname, sig in spec.signals.items():
            for v in _samples(sig.minimum, sig.maximum):
                fid, data = codec.encode(name, {sname: v}, source=0x27, destination=dest)
                d = codec.decode(fid, data)
                assert d.name == name
                assert d.status[sname] is Status.VALID, (name, sname, v)
                assert d.values[sname] == pytest.approx(v, abs=sig.scale / 2 + 1e-9), (name, sname)
                for other, st in d.status.items():
                    if other != sname and codec.message(name).signals[other].j1939_rule:
                        assert st is Status.NOT_AVAILABLE, (name, other)
            if sig.j1939_rule:
                fid, data = codec.encode(name, {sname: ERROR}, source=0x27, destination=dest)
                assert codec.decode(fid, data).status[sname] is Status.ERROR


def test_dbc_metadata(codec: J1939Codec) -> None:
    assert codec.message("EEC1").signals["EngineSpeed"].spn == 190
    assert codec.message("EEC2").signals["AccelPedalPos1"].spn == 91
    assert codec.message("LFE1").signals["EngFuelRate"].spn == 183
    assert codec.message("CCVS1").signals["WheelBasedVehicleSpeed"].spn == 84
    assert codec.message("TSC1").signals["EngRqedSpeed_SpeedLimit"].spn == 898
    assert codec.message("TSC1").signals["EngOverrideCtrlMode"].spn == 695
    assert codec.message("EEC1").cycle_time_ms == 10
    assert codec.message("HCMD1").cycle_time_ms == 10


REFERENCE = os.path.join(
    os.path.dirname(__file__), "..", "..", "..", "..", "shared", "reference",
    "sae_j1939_reference.dbc",
)  # fmt: skip


@pytest.mark.skipif(not os.path.isfile(REFERENCE), reason="reference DBC not present")
def test_cross_check_with_reference_dbc(codec: J1939Codec, tmp_path: object) -> None:
    """Standard signals have the reference database's start bit, length, scale and offset
    (matched by SPN where the reference gives the same message)."""
    import cantools

    text = open(REFERENCE, encoding="latin-1").read()
    text = "\n".join(ln for ln in text.splitlines() if not ln.startswith("VAL_ 3221225472 "))
    ref = cantools.database.load_string(text, strict=False)
    ref_by_pgn = {pgn_of(m.frame_id): m for m in ref.messages}  # type: ignore[union-attr]
    checked = 0
    for name, spec in codec.messages.items():
        rmsg = ref_by_pgn.get(spec.pgn)
        if rmsg is None or spec.pgn >= 0xFF00 or spec.pgn == 0xEF00:
            continue
        for sig in spec.signals.values():
            if not sig.spn:
                continue
            rsig = [s for s in rmsg.signals if s.spn == sig.spn]
            if not rsig:
                continue
            r = rsig[0]
            assert (sig.start, sig.scale, sig.offset) == (r.start, r.scale, r.offset), (
                name,
                sig.name,
            )
            checked += 1
    assert checked >= 20


def test_unpack_id_equals_cantools_and_rejects_bad_ids() -> None:
    import random

    from cantools import j1939

    from mwm_can_bridge.j1939.codec import BadId

    rng = random.Random(7)
    for _ in range(2000):
        fid = rng.getrandbits(29)
        f = j1939.frame_id_unpack(fid)
        pgn = int(j1939.pgn_pack(f.reserved, f.data_page, f.pdu_format, 0))
        if not j1939.is_pdu_format_1(f.pdu_format):
            pgn |= f.pdu_specific
        ident = unpack_id(fid)
        assert (ident.priority, ident.pgn, ident.source) == (f.priority, pgn, f.source_address)
        assert ident.destination == (f.pdu_specific if f.pdu_format < 240 else None)
    with pytest.raises(ValueError):
        unpack_id(0xC4EE0400)
    with pytest.raises(BadId):
        J1939Codec(find_default_dbc()).decode(0xC4EE0400, bytes(8))
