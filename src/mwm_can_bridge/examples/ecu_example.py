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

    python ecu_example.py --interface remote --channel ws://127.0.0.1:54701/ \\
        --dbc mwm_j1939.dbc --profile forward:4,reverse:4,stop:3
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import can
import cantools
from cantools import j1939


def pgn_of(frame_id: int) -> int:
    return int(j1939.pgn_from_frame_id(frame_id & 0x1FFFFFFF))


class Ecu:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.db = cantools.database.load_file(args.dbc)
        self.by_pgn = {pgn_of(m.frame_id): m for m in self.db.messages}
        self.by_name = {m.name: m for m in self.db.messages}
        self.sa = args.address
        self.name = int(args.name, 0)
        self.bus = can.Bus(interface=args.interface or None, channel=args.channel or None)
        self.latest: dict[str, dict[str, float]] = {}
        self.rx: dict[str, int] = {}
        self.claimed = False
        self.lost = False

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

    def handle(self, msg: can.Message) -> None:
        if not msg.is_extended_id or msg.is_error_frame:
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

    def pump(self, until: float) -> None:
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
        }
        print(json.dumps(line), flush=True)
        return line

    def run(self) -> int:
        a = self.args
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
            edc_a = a.edc_ma if phase == "forward" else 0.0
            edc_b = a.edc_ma if phase == "reverse" else 0.0
            brake = a.brake_nm if phase == "stop" else 0.0
            park_release = 0 if phase == "stop" else 1  # 1 release, 0 apply the park brake
            while time.monotonic() < end:
                now = time.monotonic()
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
                    next_fast += 0.010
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
                    next_slow += 0.020
                if now >= next_report:
                    self.report(phase)
                    next_report += 0.1
                self.pump(min(next_fast, next_slow, next_report, end))
            self.report(phase, "phase_end")
        print("DONE", flush=True)
        self.bus.shutdown()
        return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--interface", default="socketcan")
    ap.add_argument("--channel", default="vcan0")
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--address", type=lambda s: int(s, 0), default=0x27)
    ap.add_argument("--name", default="0x0000820000034027", help="64-bit NAME")
    ap.add_argument("--engine-address", type=lambda s: int(s, 0), default=0x00)
    ap.add_argument("--transmission-address", type=lambda s: int(s, 0), default=0x03)
    ap.add_argument("--profile", default="forward:4,reverse:4,stop:3")
    ap.add_argument("--rpm", type=float, default=1800.0, help="TSC1 requested engine speed")
    ap.add_argument("--edc-ma", type=float, default=750.0, help="EDC current when driving")
    ap.add_argument("--d8-ma", type=float, default=320.0, help="D8 current (320 = max displ.)")
    ap.add_argument("--brake-nm", type=float, default=3000.0, help="brake torque per axle, stop")
    args = ap.parse_args(argv)
    return Ecu(args).run()


if __name__ == "__main__":
    sys.exit(main())
