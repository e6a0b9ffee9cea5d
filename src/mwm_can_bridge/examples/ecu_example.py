#!/usr/bin/env python3
"""Stand-alone example ECU ("HST controller") for the mwm J1939 interface.

It knows nothing of the emulator but the DBC file: cantools packs and unpacks the frames,
python-can talks to the bus. It

1. claims its address (J1939-81 Address Claimed, waits 250 ms, answers Requests for Address
   Claimed, gives up if a lower NAME claims the same address),
2. reads EEC1 (engine speed), CCVS1 (wheel-based speed) and HSTS2 (signed speed),
3. sends TSC1 (requested engine speed, 10 ms), HCMD1 (solenoid currents, 10 ms) and
   HCMD2 (brake torque, park brake release, 20 ms) following a drive profile, e.g.
   ``forward:4,reverse:4,stop:3``:
   forward = EDC A current, reverse = EDC B current, stop = both 0 mA plus the service brakes
   and the park brake applied (HCMD2 ParkBrakeReleaseRq 0), idle = both 0 mA, no brakes; in
   every phase but stop the park brake is released (ParkBrakeReleaseRq 1).

Every 0.1 s it prints a JSON line with what it reads; at the end of each phase a ``phase_end``
line; ``READY`` once its address is claimed and ``DONE`` at the end (then it exits, so its
command frames stop: the bridge must then put the pump in neutral).

Diagnostics (README "Transport protocol" and "Diagnostics"; DBC messages DM1, DM2, ACKM):

4. it reads DM1 of every source, single frames and TP.CM_BAM + TP.DT (reassembled), and prints
   a ``{"kind": "dm1", ...}`` line whenever a source's DTC list or lamps change;
5. phase ``dm2`` requests DM2 from each ``--diag-addresses`` address at its start (answered in
   one frame, or by RTS/CTS: it sends the CTS and the EndOfMsgAck) and prints ``"kind": "dm2"``;
6. phase ``dm11`` sends a Request for DM11 (PGN 65235) to each of them and prints the
   Acknowledgment as ``"kind": "ack"``. In both phases, and in ``diag``, it commands 0 mA.

    python ecu_example.py --interface remote --channel ws://127.0.0.1:54701/ \\
        --dbc mwm_j1939.dbc --profile forward:4,reverse:4,stop:3

The bus: ``--interface`` / ``--channel``; what they leave out comes from python-can's own
configuration (CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG environment, ~/.canrc, ...), else
socketcan and, for socketcan, vcan0; the first output line names it (``BUS socketcan vcan0``).

The loop keeps reading when it falls behind (a slow machine, a slow bus): every pass takes what
is waiting on the bus (at most ``MAX_DRAIN`` frames, so that a flood cannot stop the sending),
and a schedule that is late skips the periods it missed instead of sending them in a burst; the
state lines count them as ``late_periods`` (10 ms TSC1/HCMD1 and 20 ms HCMD2 periods skipped).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any, NoReturn

import can
import cantools
from cantools import j1939

MAX_DRAIN = 200
"""Frames taken from the bus per pass of the loop at most (a few ms of decoding), then it sends."""

PHASES = ("forward", "reverse", "stop", "idle", "diag", "dm2", "dm11")
FAST_PERIOD, SLOW_PERIOD, REPORT_PERIOD = 0.010, 0.020, 0.1  # TSC1+HCMD1, HCMD2, state lines [s]


def advance(due: float, period: float, now: float) -> tuple[float, int]:
    """The next time of a schedule that was ``due`` and is served at ``now`` (>= due): the
    first ``due + k * period`` after ``now``, and the number of periods skipped (k - 1), so a
    late loop sends once and not once per missed period."""
    missed = max(0, int((now - due) // period))
    due += (missed + 1) * period
    while due <= now:  # float rounding
        due += period
        missed += 1
    return due, missed


def python_can_config() -> dict[str, Any]:
    """interface and channel as python-can's configuration gives them (``can.rc``, the
    CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG environment, then its files such as ~/.canrc: the
    order of ``can.util.load_config``), without defaults."""
    try:
        files = can.util.load_file_config()
    except Exception:  # noqa: BLE001 - an unreadable file is no configuration
        files = {}
    out: dict[str, Any] = {}
    for cfg in (dict(can.rc), can.util.load_environment_config(), dict(files)):
        if cfg.get("bustype") and not cfg.get("interface"):
            cfg["interface"] = cfg["bustype"]  # python-can's legacy key
        for k in ("interface", "channel"):
            if k not in out and cfg.get(k) not in (None, ""):
                out[k] = str(cfg[k])
    return out


def bus_config(interface: str, channel: str) -> tuple[str, str | None]:
    """The bus: each of interface and channel from the option, else python-can's
    configuration, else socketcan (and vcan0 for socketcan)."""
    cfg = python_can_config()
    interface = interface or cfg.get("interface", "socketcan")
    chan = channel or cfg.get("channel") or ("vcan0" if interface == "socketcan" else None)
    from can.interfaces import VALID_INTERFACES

    if interface not in VALID_INTERFACES:
        where = (
            "--interface"
            if "interface" not in cfg
            else "python-can configuration (CAN_INTERFACE / ~/.canrc): interface"
        )
        fail(
            f"{where} {interface!r}: not a python-can interface (allowed: "
            f"{', '.join(sorted(VALID_INTERFACES))})"
        )
    return interface, chan


def fail(message: str) -> NoReturn:
    """ONE line on stderr, exit code 2 (a usage error: an option, the bus, the DBC)."""
    print(f"ecu_example.py: {' '.join(message.split())}", file=sys.stderr)
    sys.exit(2)


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit 2)."""

    def error(self, message: str) -> NoReturn:
        fail(f"{message} (ecu_example.py --help lists the options)")


def pgn_of(frame_id: int) -> int:
    return int(j1939.pgn_from_frame_id(frame_id & 0x1FFFFFFF))


class Ecu:
    """``bus``: a python-can bus to use instead of opening ``--interface`` / ``--channel``."""

    def __init__(self, args: argparse.Namespace, bus: can.BusABC | None = None) -> None:
        self.args = args
        try:
            self.db = cantools.database.load_file(args.dbc)
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
            fail(f"--dbc {args.dbc}: cannot load it ({exc})")
        self.by_pgn = {pgn_of(m.frame_id): m for m in self.db.messages}
        self.by_name = {m.name: m for m in self.db.messages}
        self.dm_pgns = {pgn_of(self.by_name[n].frame_id) for n in ("DM1", "DM2")}
        self.diag_addresses = [int(a, 0) for a in args.diag_addresses.split(",") if a]
        self.sa = args.address
        self.name = int(args.name, 0)
        if bus is None:
            interface, channel = bus_config(args.interface, args.channel)
            self.bus_text = f"{interface} {channel or ''}".strip()
            try:
                bus = can.Bus(interface=interface, channel=channel)
            except Exception as exc:  # noqa: BLE001 - OSError, CanError, ValueError, ImportError
                fail(f"cannot open the CAN bus {self.bus_text}: {exc}")
        else:
            self.bus_text = str(getattr(bus, "channel_info", "given bus"))
        self.bus = bus
        self.late_periods = 0  # command periods skipped because the loop was late
        self.latest: dict[str, dict[str, float]] = {}
        self.rx: dict[str, int] = {}
        self.claimed = False
        self.lost = False
        self.t0 = time.monotonic()
        self.dm1: dict[int, object] = {}  # source -> last printed (lamps, dtcs)
        self.tp_rx: dict[tuple[int, int], dict[str, object]] = {}  # (source, dest) -> session

    # -- frames -----------------------------------------------------------------------
    def frame_id(self, name: str, dest: int | None = None) -> int:
        m = self.by_name[name]
        f = j1939.frame_id_unpack(m.frame_id)
        ps = f.pdu_specific
        if f.pdu_format < 240 and dest is not None:
            ps = dest
        return int(
            j1939.frame_id_pack(f.priority, f.reserved, f.data_page, f.pdu_format, ps, self.sa)
        )

    def send(self, name: str, values: dict[str, float], dest: int | None = None) -> None:
        m = self.by_name[name]
        full = {s.name: (1 << s.length) - 1 for s in m.signals}  # 0xFF.. = not available
        for k, v in values.items():
            full[k] = m.get_signal_by_name(k).conversion.scaled_to_raw(v)
        data = m.encode(full, scaling=False, padding=True, strict=False)
        self.bus.send(
            can.Message(arbitration_id=self.frame_id(name, dest), data=data, is_extended_id=True)
        )

    def send_claim(self, source: int | None = None) -> None:
        fid = self.frame_id("AC")
        if source is not None:
            fid = (fid & ~0xFF) | source
        data = self.name.to_bytes(8, "little")
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))

    # -- diagnostics: TP and DM1/DM2 (README "Transport protocol", "Diagnostics") ----------
    def send_raw(self, pgn: int, dest: int, data: bytes, priority: int = 7) -> None:
        fid = (priority << 26) | ((pgn >> 8) & 0x3FF) << 16 | dest << 8 | self.sa
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))

    def request(self, pgn: int, dest: int) -> None:
        self.send("RQST", {"RequestedPGN": pgn}, dest=dest)

    def decode_dm(self, name: str, data: bytes) -> tuple[dict[str, int], list[list[int]]]:
        """Lamps and [SPN, FMI, OC] of DM1/DM2 data: each 4-byte DTC decoded with the DBC's
        DM1 layout (two lamp bytes + DTC + FF FF)."""
        m = self.by_name[name]
        lamps: dict[str, int] = {}
        dtcs = []
        n = 1 if len(data) <= 8 else (len(data) - 2) // 4
        for k in range(n):
            frame = data[:2] + data[2 + 4 * k : 6 + 4 * k] + b"\xff\xff"
            v = m.decode(frame, decode_choices=False, scaling=False)
            lamps = {
                "MIL": int(v["MalfunctionIndicatorLampStatus"]),
                "RSL": int(v["RedStopLampStatus"]),
                "AWL": int(v["AmberWarningLampStatus"]),
                "PL": int(v["ProtectLampStatus"]),
            }
            spn = int(v["DTC1_SPN"]) | int(v["DTC1_SPNHigh"]) << 16
            fmi, oc = int(v["DTC1_FMI"]), int(v["DTC1_OccurrenceCount"])
            if (spn, fmi, oc) != (0, 0, 0):  # 00 00 00 00 = no fault
                dtcs.append([spn, fmi, oc])
        return lamps, dtcs

    def on_dm(self, pgn: int, source: int, data: bytes, via: str) -> None:
        name = "DM1" if pgn == pgn_of(self.by_name["DM1"].frame_id) else "DM2"
        lamps, dtcs = self.decode_dm(name, data)
        if name == "DM1" and self.dm1.get(source) == (lamps, dtcs):
            return
        if name == "DM1":
            self.dm1[source] = (lamps, dtcs)
        line = {"kind": name.lower(), "t": round(time.monotonic() - self.t0, 3)}
        line.update({"source": source, "via": via, "lamps": lamps, "dtcs": dtcs})
        print(json.dumps(line), flush=True)

    def on_tp(self, msg: can.Message) -> None:
        fid, d = msg.arbitration_id, bytes(msg.data)
        pf, dest, src = (fid >> 16) & 0xFF, (fid >> 8) & 0xFF, fid & 0xFF
        if len(d) < 8 or dest not in (0xFF, self.sa):
            return
        if pf == 0xEC:  # TP.CM
            size, pgn = int.from_bytes(d[1:3], "little"), int.from_bytes(d[5:8], "little")
            if d[0] in (16, 32):  # RTS / BAM: a new session
                self.tp_rx[(src, dest)] = {"pgn": pgn, "size": size, "n": d[3], "data": b""}
                if d[0] == 16:  # clear to send all packets from number 1
                    self.send_raw(0xEC00, src, bytes([17, d[3], 1, 0xFF, 0xFF]) + d[5:8])
            elif d[0] == 255:
                self.tp_rx.pop((src, dest), None)
            return
        s = self.tp_rx.get((src, dest))  # TP.DT
        if s is None:
            return
        data = bytes(s["data"]) + d[1:8]  # type: ignore[arg-type]
        s["data"] = data
        if d[0] == s["n"]:
            del self.tp_rx[(src, dest)]
            size, pgn = int(s["size"]), int(s["pgn"])  # type: ignore[call-overload]
            if dest == self.sa:  # End of message acknowledgment
                eoma = bytes([19]) + size.to_bytes(2, "little") + bytes([d[0], 0xFF])
                self.send_raw(0xEC00, src, eoma + pgn.to_bytes(3, "little"))
            if pgn in self.dm_pgns:
                self.on_dm(pgn, src, data[:size], "bam" if dest == 0xFF else "rts/cts")

    def handle(self, msg: can.Message) -> None:
        if not msg.is_extended_id or msg.is_error_frame:
            return
        if (msg.arbitration_id >> 16) & 0xFF in (0xEC, 0xEB):
            self.on_tp(msg)
            return
        pgn = pgn_of(msg.arbitration_id)
        m = self.by_pgn.get(pgn)
        if m is None or len(msg.data) < m.length:
            return
        dest = (msg.arbitration_id >> 8) & 0xFF
        if m.name == "AC":
            other = int.from_bytes(bytes(msg.data[:8]), "little")
            if (msg.arbitration_id & 0xFF) == self.sa and other != self.name:
                if other < self.name:
                    self.lost = True
                    self.send_claim(source=254)  # cannot claim
                else:
                    self.send_claim()  # defend
            return
        if m.name in ("DM1", "DM2"):
            self.on_dm(pgn, msg.arbitration_id & 0xFF, bytes(msg.data), "single")
            return
        if m.name == "ACKM" and (msg.arbitration_id & 0xFF) in self.diag_addresses:
            v = m.decode(bytes(msg.data[:8]), decode_choices=False)
            if v["AckAddress"] == self.sa:
                line = {"kind": "ack", "t": round(time.monotonic() - self.t0, 3)}
                line.update({"source": msg.arbitration_id & 0xFF, "control": v["AckControl"]})
                line["pgn"] = v["AckPGN"]
                print(json.dumps(line), flush=True)
            return
        if m.name == "RQST":
            requested = int.from_bytes(bytes(msg.data[:3]), "little")
            if requested == pgn_of(self.by_name["AC"].frame_id) and dest in (0xFF, self.sa):
                self.send_claim(254 if self.lost else None)
            return
        self.rx[m.name] = self.rx.get(m.name, 0) + 1
        try:
            raw = m.decode(bytes(msg.data[: m.length]), decode_choices=False, scaling=False)
        except Exception:
            return
        vals = {}
        for s in m.signals:
            r = int(raw[s.name])
            na = r >> max(s.length - 8, 0) >= (0xFE if s.length >= 8 else (1 << s.length) - 2)
            if not na:
                vals[s.name] = r * s.scale + s.offset
        self.latest[m.name] = vals

    def drain(self) -> int:
        """Handle what is waiting on the bus now (at most MAX_DRAIN frames); how many."""
        for n in range(MAX_DRAIN):
            msg = self.bus.recv(0)
            if msg is None:
                return n
            self.handle(msg)
        return MAX_DRAIN

    def pump(self, until: float) -> None:
        """Handle frames until ``until`` (returns at once when that is past)."""
        while True:
            left = until - time.monotonic()
            if left <= 0:
                return
            msg = self.bus.recv(left)
            if msg is not None:
                self.handle(msg)

    # -- behaviour ----------------------------------------------------------------------
    def claim(self) -> bool:
        self.send_claim()
        self.pump(time.monotonic() + 0.3)
        self.claimed = not self.lost
        return self.claimed

    def report(self, phase: str, kind: str = "state") -> dict[str, object]:
        eec1 = self.latest.get("EEC1", {})
        ccvs = self.latest.get("CCVS1", {})
        hst = self.latest.get("HSTS2", {})
        line: dict[str, object] = {
            "kind": kind,
            "t": round(time.monotonic() - self.t0, 3),
            "phase": phase,
            "engine_rpm": eec1.get("EngineSpeed"),
            "speed_kmh": ccvs.get("WheelBasedVehicleSpeed"),
            "dir_speed_kmh": hst.get("DirectionalVehicleSpeed"),
            "rx": dict(self.rx),
            "late_periods": self.late_periods,
        }
        print(json.dumps(line), flush=True)
        return line

    def run(self) -> int:
        a = self.args
        print(f"BUS {self.bus_text}", flush=True)
        if not self.claim():
            print("CANNOT_CLAIM", flush=True)
            return 3
        print("READY", flush=True)
        self.t0 = time.monotonic()
        phases = []
        for item in a.profile.split(","):
            name, secs = item.split(":")
            phases.append((name, float(secs)))
        next_fast = next_slow = next_report = time.monotonic()
        for phase, secs in phases:
            end = time.monotonic() + secs
            for dest in self.diag_addresses if phase in ("dm2", "dm11") else []:
                pgn = "DM2" if phase == "dm2" else "DM11"
                self.request(pgn_of(self.by_name[pgn].frame_id), dest)
            edc_a = a.edc_ma if phase == "forward" else 0.0
            edc_b = a.edc_ma if phase == "reverse" else 0.0
            brake = a.brake_nm if phase == "stop" else 0.0
            park_release = 0 if phase == "stop" else 1  # 1 release, 0 apply the park brake
            while (now := time.monotonic()) < end:
                if now >= next_fast:
                    self.send(
                        "TSC1",
                        {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": a.rpm},
                        dest=a.engine_address,
                    )
                    self.send(
                        "HCMD1",
                        {"EdcCurrentA": edc_a, "EdcCurrentB": edc_b, "D8Current": a.d8_ma},
                        dest=a.transmission_address,
                    )
                    next_fast, missed = advance(next_fast, FAST_PERIOD, now)
                    self.late_periods += missed
                if now >= next_slow:
                    self.send(
                        "HCMD2",
                        {
                            "BrakeTorqueFrontRq": brake,
                            "BrakeTorqueRearRq": brake,
                            "DiffLockRq": 0,
                            "ParkBrakeReleaseRq": park_release,
                        },
                    )
                    next_slow, missed = advance(next_slow, SLOW_PERIOD, now)
                    self.late_periods += missed
                if now >= next_report:
                    self.report(phase)
                    next_report, _ = advance(next_report, REPORT_PERIOD, now)
                self.drain()  # also when late: the schedule below may be past already
                self.pump(min(next_fast, next_slow, next_report, end))
            self.report(phase, "phase_end")
        print("DONE", flush=True)
        self.bus.shutdown()
        return 0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = ArgumentParser(prog="ecu_example.py", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--interface",
        default="",
        help="python-can interface (socketcan, remote, ...; default: python-can's "
        "configuration, CAN_INTERFACE / ~/.canrc, else socketcan)",
    )
    ap.add_argument(
        "--channel",
        default="",
        help="CAN channel (vcan0, can0, ws://127.0.0.1:54701/ ...; default: python-can's "
        "configuration, CAN_CHANNEL / ~/.canrc, else vcan0 for socketcan)",
    )
    ap.add_argument("--dbc", required=True, help="the DBC file (dbc/mwm_j1939.dbc)")

    def hex_int(text: str) -> int:  # 0x27 or 39
        try:
            return int(text, 0)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number (0x27 or 39)") from None

    ap.add_argument("--address", type=hex_int, default=0x27, help="source address to claim")
    ap.add_argument("--name", default="0x0000820000034027", help="64-bit NAME")
    ap.add_argument("--engine-address", type=hex_int, default=0x00, help="the engine's address")
    ap.add_argument(
        "--transmission-address", type=hex_int, default=0x03, help="the transmission's address"
    )
    ap.add_argument(
        "--profile",
        default="forward:4,reverse:4,stop:3",
        help=f"phases PHASE:SECONDS ({', '.join(PHASES)})",
    )
    ap.add_argument("--rpm", type=float, default=1800.0, help="TSC1 requested engine speed")
    ap.add_argument("--edc-ma", type=float, default=750.0, help="EDC current when driving")
    ap.add_argument("--d8-ma", type=float, default=320.0, help="D8 current (320 = max displ.)")
    ap.add_argument("--brake-nm", type=float, default=3000.0, help="brake torque per axle, stop")
    ap.add_argument("--diag-addresses", default="0x00,0x03", help="CAs asked in phases dm2 / dm11")
    args = ap.parse_args(argv)
    for item in args.profile.split(","):
        name, _, secs = item.partition(":")
        try:
            ok = name in PHASES and float(secs) >= 0
        except ValueError:
            ok = False
        if not ok:
            ap.error(
                f"--profile {item!r}: each phase is PHASE:SECONDS, PHASE one of "
                f"{', '.join(PHASES)}, SECONDS >= 0"
            )
    return args


def main(argv: list[str] | None = None) -> int:
    return Ecu(parse_args(argv)).run()


if __name__ == "__main__":
    sys.exit(main())
