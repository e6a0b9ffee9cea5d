"""J1939-21 transport protocol (tp.py): frame bytes written by hand from the standard, every
timeout (T1, T2, T3, T4, BAM T1) and abort path, with an explicit clock."""

from __future__ import annotations

import pytest

from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.tp import AbortReason, TpConfig, Transport

MSG = bytes(range(1, 21))  # 20 bytes: 3 packets (7 + 7 + 6)
PGN = 0xFECA


class End:
    """One Transport with the frames it sends and the messages it delivers."""

    def __init__(self, ours: set[int], cts_window: int = 16) -> None:
        self.sent: list[tuple[int, bytes]] = []
        self.got: list[tuple[int, int, int, bytes]] = []
        self.done: list[tuple[bool, str]] = []
        self.tp = Transport(
            lambda kind, fid, data: self.sent.append((fid, data)) or True,
            lambda *m: self.got.append(m),
            lambda a: a in ours,
            TpConfig(cts_window=cts_window),
        )

    def feed(self, fid: int, data: bytes, now: float) -> None:
        pgn = (fid >> 8) & 0x3FF00
        self.tp.handle(pgn, fid & 0xFF, (fid >> 8) & 0xFF, data, now)

    def take(self) -> list[tuple[int, bytes]]:
        out, self.sent = self.sent, []
        return out


def h(text: str) -> bytes:
    return bytes.fromhex(text)


def test_bam_frames_and_50ms_spacing() -> None:
    a = End({0x03})
    assert a.tp.send_message(PGN, MSG, 0x03, None, 10.0, lambda ok, why: a.done.append((ok, why)))
    # TP.CM_BAM: control 32, size 20 = 14 00, 3 packets, FF, PGN 00FECA little endian
    assert a.take() == [(0x1CECFF03, h("20 14 00 03 FF CA FE 00"))]
    a.tp.poll(10.049)
    assert a.take() == []
    a.tp.poll(10.050)
    assert a.take() == [(0x1CEBFF03, h("01 01 02 03 04 05 06 07"))]
    a.tp.poll(10.100)
    assert a.take() == [(0x1CEBFF03, h("02 08 09 0A 0B 0C 0D 0E"))]
    assert not a.done
    a.tp.poll(10.150)
    assert a.take() == [(0x1CEBFF03, h("03 0F 10 11 12 13 14 FF"))]  # padded with FF
    assert a.done == [(True, "broadcast")]
    # a second BAM from the same source waits for the first one's end
    assert a.tp.send_message(PGN, MSG, 0x03, None, 10.2)
    assert not a.tp.send_message(PGN, MSG, 0x03, None, 10.21)


def test_bam_receive_and_t1_timeout() -> None:
    b = End({0x27})
    b.feed(0x1CECFF03, h("20 14 00 03 FF CA FE 00"), 0.0)
    b.feed(0x1CEBFF03, h("01 01 02 03 04 05 06 07"), 0.05)
    b.feed(0x1CEBFF03, h("02 08 09 0A 0B 0C 0D 0E"), 0.10)
    b.feed(0x1CEBFF03, h("03 0F 10 11 12 13 14 FF"), 0.15)
    assert b.got == [(PGN, 0x03, 0xFF, MSG)]
    assert b.take() == []  # no frames in answer to a broadcast
    # a gap of more than T1 = 750 ms between packets drops the message, silently
    b.feed(0x1CECFF03, h("20 14 00 03 FF CA FE 00"), 1.0)
    b.feed(0x1CEBFF03, h("01 01 02 03 04 05 06 07"), 1.05)
    b.tp.poll(1.05 + 0.749)
    assert b.tp.rx
    b.tp.poll(1.05 + 0.751)
    assert not b.tp.rx and b.tp.events["tp_timeout_bam_t1"] == 1
    b.feed(0x1CEBFF03, h("02 08 09 0A 0B 0C 0D 0E"), 1.9)
    assert len(b.got) == 1 and b.take() == []


def test_rts_cts_whole_exchange_bytes() -> None:
    """Sender 0x00 to receiver 0x27, receiver grants 2 packets per CTS."""
    a, b = End({0x00}), End({0x27}, cts_window=2)
    assert a.tp.send_message(PGN, MSG, 0x00, 0x27, 0.0, lambda ok, why: a.done.append((ok, why)))
    rts = a.take()
    # RTS: control 16, size 20, 3 packets, max per CTS FF (no limit), PGN; ID 0x1CEC2700
    assert rts == [(0x1CEC2700, h("10 14 00 03 FF CA FE 00"))]
    b.feed(*rts[0], 0.01)
    cts = b.take()
    # CTS: control 17, 2 packets, next packet 1, FF FF, PGN; from 0x27 to 0x00
    assert cts == [(0x1CEC0027, h("11 02 01 FF FF CA FE 00"))]
    a.feed(*cts[0], 0.02)
    dts = a.take()
    assert dts == [
        (0x1CEB2700, h("01 01 02 03 04 05 06 07")),
        (0x1CEB2700, h("02 08 09 0A 0B 0C 0D 0E")),
    ]
    for f in dts:
        b.feed(*f, 0.03)
    cts2 = b.take()
    assert cts2 == [(0x1CEC0027, h("11 01 03 FF FF CA FE 00"))]  # 1 packet from number 3
    a.feed(*cts2[0], 0.04)
    dt3 = a.take()
    assert dt3 == [(0x1CEB2700, h("03 0F 10 11 12 13 14 FF"))]
    b.feed(*dt3[0], 0.05)
    eoma = b.take()
    # EndOfMsgAck: control 19, size 20, 3 packets, FF, PGN
    assert eoma == [(0x1CEC0027, h("13 14 00 03 FF CA FE 00"))]
    assert b.got == [(PGN, 0x00, 0x27, MSG)]
    a.feed(*eoma[0], 0.06)
    assert a.done == [(True, "acknowledged")] and not a.tp.tx


def test_rts_limit_in_rts_byte_5_is_respected() -> None:
    b = End({0x27})
    b.feed(0x1CEC2700, h("10 14 00 03 01 CA FE 00"), 0.0)  # at most 1 packet per CTS
    assert b.take() == [(0x1CEC0027, h("11 01 01 FF FF CA FE 00"))]


def test_sender_t3_timeout_without_cts_aborts() -> None:
    a = End({0x00})
    a.tp.send_message(PGN, MSG, 0x00, 0x27, 0.0, lambda ok, why: a.done.append((ok, why)))
    a.take()
    a.tp.poll(1.249)
    assert a.take() == []
    a.tp.poll(1.251)
    # Connection Abort: control 255, reason 3 (timeout), FF FF FF, PGN
    assert a.take() == [(0x1CEC2700, h("FF 03 FF FF FF CA FE 00"))]
    assert a.done == [(False, "timeout T3")] and a.tp.events["tp_timeout_t3"] == 1


def test_sender_t3_after_a_window_and_t4_after_hold() -> None:
    a = End({0x00})
    a.tp.send_message(PGN, MSG, 0x00, 0x27, 0.0)
    a.take()
    a.feed(0x1CEC0027, h("11 01 01 FF FF CA FE 00"), 0.1)
    assert len(a.take()) == 1
    a.tp.poll(0.1 + 1.26)  # no CTS / EOMA within T3 after the window
    assert a.take() == [(0x1CEC2700, h("FF 03 FF FF FF CA FE 00"))]
    # hold: CTS with 0 packets; the next CTS must come within T4 = 1050 ms
    a.tp.send_message(PGN, MSG, 0x00, 0x27, 2.0)
    a.take()
    a.feed(0x1CEC0027, h("11 00 FF FF FF CA FE 00"), 2.1)
    a.tp.poll(2.1 + 1.049)
    assert a.take() == []
    a.tp.poll(2.1 + 1.051)
    assert a.take() == [(0x1CEC2700, h("FF 03 FF FF FF CA FE 00"))]
    assert a.tp.events["tp_timeout_t4"] == 1


def test_receiver_t2_and_t1_timeouts_abort() -> None:
    b = End({0x27})
    b.feed(0x1CEC2700, h("10 14 00 03 FF CA FE 00"), 0.0)
    b.take()
    b.tp.poll(1.249)
    assert b.take() == []
    b.tp.poll(1.251)  # no data packet within T2 = 1250 ms after the CTS
    assert b.take() == [(0x1CEC0027, h("FF 03 FF FF FF CA FE 00"))]
    assert b.tp.events["tp_timeout_t2"] == 1
    b.feed(0x1CEC2700, h("10 14 00 03 FF CA FE 00"), 5.0)
    b.take()
    b.feed(0x1CEB2700, h("01 01 02 03 04 05 06 07"), 5.1)
    b.tp.poll(5.1 + 0.749)
    assert b.take() == []
    b.tp.poll(5.1 + 0.751)  # T1 = 750 ms between packets
    assert b.take() == [(0x1CEC0027, h("FF 03 FF FF FF CA FE 00"))]
    assert b.tp.events["tp_timeout_t1"] == 1 and not b.got


@pytest.mark.parametrize(
    ("second", "reason"),
    [("03 0F 10 11 12 13 14 FF", AbortReason.BAD_SEQUENCE), ("01 01 02 03 04 05 06 07", 8)],
)
def test_receiver_bad_and_duplicate_sequence_abort(second: str, reason: int) -> None:
    b = End({0x27})
    b.feed(0x1CEC2700, h("10 14 00 03 FF CA FE 00"), 0.0)
    b.take()
    b.feed(0x1CEB2700, h("01 01 02 03 04 05 06 07"), 0.01)
    b.feed(0x1CEB2700, h(second), 0.02)
    assert b.take() == [(0x1CEC0027, bytes([0xFF, reason]) + h("FF FF FF CA FE 00"))]
    assert not b.tp.rx and not b.got


def test_receiver_refuses_second_session_and_too_large() -> None:
    b = End({0x27})
    b.feed(0x1CEC2700, h("10 14 00 03 FF CA FE 00"), 0.0)
    b.take()
    b.feed(0x1CEC2700, h("10 14 00 03 FF CB FE 00"), 0.1)  # same pair, another PGN
    assert b.take() == [(0x1CEC0027, h("FF 01 FF FF FF CB FE 00"))]  # reason 1: busy
    assert (0x00, 0x27) in b.tp.rx  # the first session goes on
    b.feed(0x1CEC2710, h("10 FA 06 FF FF CA FE 00"), 0.2)  # 1786 bytes from 0x10
    assert b.take() == [(0x1CEC1027, h("FF 09 FF FF FF CA FE 00"))]  # reason 9: too large
    # another originator may hold its own session with us at the same time
    b.feed(0x1CEC2711, h("10 14 00 03 FF CA FE 00"), 0.3)
    assert b.take() == [(0x1CEC1127, h("11 03 01 FF FF CA FE 00"))]


def test_abort_from_the_receiver_ends_the_send_and_ignores_strangers() -> None:
    a = End({0x00})
    a.tp.send_message(PGN, MSG, 0x00, 0x27, 0.0, lambda ok, why: a.done.append((ok, why)))
    a.take()
    a.feed(0x1CEC0028, h("FF 02 FF FF FF CA FE 00"), 0.1)  # from someone else: no effect
    assert a.tp.tx and not a.done
    a.feed(0x1CEC0027, h("FF 02 FF FF FF CA FE 00"), 0.1)
    assert a.done == [(False, "aborted by 0x27: resources")] and not a.tp.tx
    assert a.take() == []  # an abort is not answered
    # a CTS for a session that does not exist, a DT without a session: counted, ignored
    a.feed(0x1CEC0027, h("11 01 01 FF FF CA FE 00"), 0.2)
    a.feed(0x1CEB0027, h("01 01 02 03 04 05 06 07"), 0.2)
    assert a.take() == []
    assert a.tp.events["tp_unexpected_cm"] == 1 and a.tp.events["tp_unexpected_dt"] == 1


def test_frames_not_for_us_and_size_limits() -> None:
    b = End({0x27})
    b.feed(0x1CEC2800, h("10 14 00 03 FF CA FE 00"), 0.0)  # RTS to 0x28
    assert b.take() == [] and not b.tp.rx
    assert not b.tp.send_message(PGN, bytes(8), 0x27, None, 0.0)  # 8 bytes: a single frame
    assert not b.tp.send_message(PGN, bytes(1786), 0x27, None, 0.0)
    assert b.tp.send_message(PGN, bytes(1785), 0x27, None, 0.0)
    assert b.take() == [(0x1CECFF27, h("20 F9 06 FF FF CA FE 00"))]  # 255 packets


def test_dbc_describes_the_tp_frames(codec: J1939Codec) -> None:
    """An ECU decoding TP.CM with cantools and the DBC reads the fields tp.py packs."""
    m = codec.message("TPCM").message
    assert codec.message("TPCM").pgn == 0xEC00 and codec.message("TPDT").pgn == 0xEB00
    rts = m.decode(h("10 14 00 03 FF CA FE 00"), decode_choices=False)
    assert (rts["ControlByte"], rts["TotalMessageSize"], rts["TotalNumberOfPackets"]) == (16, 20, 3)
    assert (rts["MaximumNumberOfPackets"], rts["PGNumber"]) == (255, 0xFECA)
    cts = m.decode(h("11 02 01 FF FF CA FE 00"), decode_choices=False)
    assert (cts["NumberOfPacketsThatCanBeSent"], cts["NextPacketNumberToBeSent"]) == (2, 1)
    bam = m.decode(h("20 14 00 03 FF CA FE 00"), decode_choices=False)
    assert (bam["TotalMessageSizeBAM"], bam["TotalNumberOfPacketsBAM"]) == (20, 3)
    eoma = m.decode(h("13 14 00 03 FF CA FE 00"), decode_choices=False)
    assert (eoma["TotalMessageSizeEoMA"], eoma["TotalNumberOfPacketsEoMA"]) == (20, 3)
    ab = m.decode(h("FF 03 FF FF FF CA FE 00"), decode_choices=False)
    assert ab["ConnectionAbortReason"] == 3
    dt = codec.message("TPDT").message.decode(h("02 08 09 0A 0B 0C 0D 0E"))
    assert dt["SequenceNumber"] == 2
    assert int(dt["PacketData"]).to_bytes(7, "little") == h("08 09 0A 0B 0C 0D 0E")
