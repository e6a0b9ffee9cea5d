#!/usr/bin/env python3
"""Flood benchmark of can_bridge_node: does the ECU keep (and get back) control under a flood?

    bash ros2_ws/setup.sh && source ros2_ws/install/setup.bash
    python src/mwm_can_bridge/benchmarks/bench_flood.py [--seconds 60] [--rate 10000]

On a python-can-remote hub: can_bridge_node (ECU mode) as a process; this process as the ECU
(TSC1 + HCMD1 every 10 ms, HCMD2 with the park brake released every 20 ms; every HCMD1 carries
a new EdcCurrentA value, 400.0..899.9 mA in 0.1 mA steps, as its sequence number) and as the
subscriber of actuator_command and diagnostics; a second process floods the hub at ``--rate``
frames/s for ``--seconds`` s, starting 2 s after the ECU: half frames of PGNs the bridge does
not know (random 29-bit IDs outside the DBC's PGNs), half DBC messages from other sources
(EEC1 of another engine, HCMD1 from 0x44), 8 random data bytes each.

It prints, before / during / after the flood, the HCMD1 frame-in -> actuator_command-out
latency and the share of HCMD1 frames that reached the plant topic ("during" lasts until the
hub has relayed the flood's last frame, which on a slow machine lags the flooder's end; "after"
is the 3 s from then); how long that lag was; the bridge's counters
(receive queue, command timeouts, rx errors, bus) from its last diagnostics; the bridge's CPU;
and the time from the flood's end until the ECU is in control again: the first
actuator_command that carries an HCMD1 sent after the flood's end within 50 ms of it, with
the park brake released (target: 0.5 s). ``--json`` adds one ``RESULT {...}`` line.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import can

from mwm_can_bridge.hub import CanHub
from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.codec import J1939Codec

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_bridge import cpu_seconds, start_bridge, teardown  # noqa: E402  (the script beside this one)

ECU_SA = 0x27
IN_CONTROL_LATENCY = 0.050  # s: a command this fresh is "the ECU in control"
NO_RX = [{"can_id": 0x1, "can_mask": 0x1FFFFFFF, "extended": True}]  # hub-side filter: none
# sent once by the flooder after its last frame: when it reaches us, the hub has relayed the
# whole flood (PGN 0xFFFE, proprietary B, is not in the DBC: the bridge counts it unknown)
QUIET_ID = 0x18FFFEFE


def flood(url: str, rate: float, seconds: float) -> int:
    """The flooding process: ``rate`` frames/s for ``seconds`` s, paced every millisecond."""
    codec = J1939Codec(find_default_dbc())
    known = {spec.pgn for spec in codec.messages.values()}
    rng = random.Random(1)
    junk: list[int] = []
    while len(junk) < 4096:
        fid = rng.getrandbits(29)
        pf = (fid >> 16) & 0xFF
        pgn = (fid >> 8) & (0x3FF00 if pf < 240 else 0x3FFFF)
        if pgn not in known:
            junk.append(fid)
    foreign = [
        codec.message("EEC1").frame_id(source=0x10),
        codec.message("HCMD1").frame_id(source=0x44, destination=0x03),
        codec.message("HSTS2").frame_id(source=0x13),
        codec.message("TSC1").frame_id(source=0x44, destination=0x00),
    ]
    bus = can.Bus(interface="remote", channel=url, can_filters=NO_RX)
    print("FLOOD_READY", flush=True)
    sent = 0
    t0 = time.monotonic()
    try:
        while True:
            el = time.monotonic() - t0
            if el >= seconds:
                break
            due = int(rate * el)
            while sent < due:
                fid = junk[sent % len(junk)] if sent % 2 == 0 else foreign[sent % len(foreign)]
                data = rng.randbytes(8)
                bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                sent += 1
            time.sleep(0.001)
    finally:
        elapsed = time.monotonic() - t0
        bus.send(can.Message(arbitration_id=QUIET_ID, data=bytes(8), is_extended_id=True))
        print(f"FLOOD_DONE {sent} {elapsed:.3f}", flush=True)
        bus.shutdown()
    return 0


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, max(0, math.ceil(q * len(xs)) - 1))]


def lat_text(xs: list[float]) -> str:
    if not xs:
        return "no samples"
    ms = [1000 * x for x in xs]
    return (
        f"p50 {pct(ms, 0.5):.1f} ms, p99 {pct(ms, 0.99):.1f} ms, max {max(ms):.1f} ms, "
        f"mean {statistics.fmean(ms):.1f} ms"
    )


def run(seconds: float, rate: float, as_json: bool) -> int:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile

    from mwm_interfaces.msg import ActuatorCommand

    codec = J1939Codec(find_default_dbc())
    warmup, after = 2.0, 3.0
    with CanHub() as hub:
        proc, node, ex = start_bridge(hub, "bench_flood")
        lock = threading.Lock()
        sent: dict[int, float] = {}  # HCMD1 sequence -> monotonic time of its latest send
        sent_all: list[float] = []  # every HCMD1 send time
        # (receive time, send time, park released); a sequence repeats only after 92 s
        got: list[tuple[float, float, bool]] = []
        diag: dict[str, dict[str, Any]] = {}

        def on_cmd(msg: ActuatorCommand) -> None:
            t = time.monotonic()
            with lock:
                t_sent = sent.get(round(msg.pump_current_a * 1e4))
            if t_sent is not None:
                got.append((t, t_sent, msg.park_brake_release))

        history: list[tuple[float, str, int]] = []  # (time, item, level)
        timeouts: list[tuple[float, int]] = []  # (time, HCMD1 timeouts so far)

        def on_diag(msg: DiagnosticArray) -> None:
            t = time.monotonic()
            for s in msg.status:
                level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
                history.append((t, s.name.split(": ", 1)[-1], level))
                if s.name.endswith("command timeout"):
                    v = {kv.key: kv.value for kv in s.values}
                    timeouts.append((t, int(v.get("HCMD1.timeouts", "0"))))
                diag[s.name.split(": ", 1)[-1]] = {
                    "level": s.level[0] if isinstance(s.level, bytes) else int(s.level),
                    "message": s.message,
                    "values": {kv.key: kv.value for kv in s.values},
                }

        node.create_subscription(ActuatorCommand, "actuator_command", on_cmd, QoSProfile(depth=200))
        node.create_subscription(DiagnosticArray, "diagnostics", on_diag, QoSProfile(depth=10))
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        # the ECU's bus receives nothing but the flooder's last frame (filtered in the hub,
        # which filters every client's frames anyway: no extra load)
        quiet_rx = [{"can_id": QUIET_ID, "can_mask": 0x1FFFFFFF, "extended": True}]
        bus = can.Bus(interface="remote", channel=hub.url, can_filters=quiet_rx)
        stop = threading.Event()

        def ecu() -> None:
            k = 0
            next_t = time.monotonic()
            while not stop.is_set():
                k += 1
                seq = k % 9200  # EdcCurrentA 0.0 .. 919.9 mA: within the 920 mA limit
                frames = [("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800})]
                if k % 2 == 0:
                    frames.append(
                        (
                            "HCMD2",
                            {
                                "BrakeTorqueFrontRq": 0,
                                "BrakeTorqueRearRq": 0,
                                "DiffLockRq": 0,
                                "ParkBrakeReleaseRq": 1,
                            },
                        )
                    )
                cur = {"EdcCurrentA": seq * 0.1, "EdcCurrentB": 0.0, "D8Current": 400.0}
                frames.append(("HCMD1", cur))
                for name, vals in frames:
                    dest = {"TSC1": 0x00, "HCMD1": 0x03}.get(name)
                    fid, data = codec.encode(name, vals, source=ECU_SA, destination=dest)
                    if name == "HCMD1":
                        with lock:
                            sent[seq] = time.monotonic()
                            sent_all.append(sent[seq])
                    bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                next_t += 0.010
                stop.wait(max(0.0, next_t - time.monotonic()))

        # DDS discovery of the bridge's actuator_command publisher, then the ECU starts
        end = time.monotonic() + 20
        while time.monotonic() < end and node.count_publishers("actuator_command") == 0:
            time.sleep(0.05)
        ecu_thread = threading.Thread(target=ecu, daemon=True)
        ecu_thread.start()
        t_ecu = time.monotonic()
        time.sleep(warmup)
        fl = subprocess.Popen(
            [sys.executable, __file__, "--flood-only", hub.url, str(rate), str(seconds)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert fl.stdout is not None
        fl.stdout.readline()  # FLOOD_READY: it sends from now on
        t_flood0 = time.monotonic()
        cpu0 = cpu_seconds(proc.pid)
        done = fl.stdout.readline().split()
        t_flood1 = time.monotonic()
        try:  # its python-can-remote shutdown waits for the hub, which may still be relaying
            fl.wait(30)  # the flood on a loaded machine (> 10 s seen at load 7)
        except subprocess.TimeoutExpired:
            fl.kill()  # it has sent and counted its frames: its goodbye does not matter
            fl.wait()
        cpu_flood = cpu_seconds(proc.pid) - cpu0
        n_flood = int(done[1]) if len(done) >= 2 else 0
        # the bus is quiet again when the hub has relayed the flood's last frame; on a slow
        # machine it lags the flooder's end (a real bus has no such backlog: a frame sent
        # is on the wire), so "after" starts here
        t_quiet, drained = t_flood1, False
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            m = bus.recv(timeout=0.5)
            if m is not None and m.arbitration_id == QUIET_ID:
                t_quiet, drained = time.monotonic(), True
                break
        time.sleep(after)
        stop.set()
        ecu_thread.join(2)
        time.sleep(1.2)  # one more diagnostics message
        with lock:
            sends = list(sent_all)
        records = [(t, t_sent, pb) for t, t_sent, pb in list(got) if t >= t_sent]

        def phase(a: float, b: float) -> tuple[list[float], int, int]:
            lats = [t - t_sent for t, t_sent, _p in records if a <= t_sent < b]
            n_sent = sum(1 for t in sends if a <= t < b)
            return lats, len(lats), n_sent

        def timeouts_at(t_end: float) -> int:
            return max([n for t, n in timeouts if t <= t_end], default=0)

        # diagnostics come every 1 s: the first one after the flood's end counts it all
        n_to = timeouts_at(t_flood1 + 1.05) - timeouts_at(t_flood0)
        recover = None
        for t, t_sent, pb in records:
            if t_sent >= t_flood1 and t - t_sent <= IN_CONTROL_LATENCY and pb:
                recover = t - t_flood1
                break
        out: dict[str, Any] = {
            "flood_frames": n_flood,
            "flood_seconds": t_flood1 - t_flood0,
            "flood_rate": n_flood / max(t_flood1 - t_flood0, 1e-9),
            "hub_drained_s": t_quiet - t_flood1 if drained else None,
            "recover_s": recover,
            "bridge_cpu_flood_pct": 100 * cpu_flood / max(t_flood1 - t_flood0, 1e-9),
            "hcmd1_timeouts_during_flood": n_to,
            "queue_warn_during_flood": any(
                item == "receive queue" and level == 1 and t_flood0 < t <= t_flood1 + 0.1
                for t, item, level in history
            ),
        }
        print(
            f"\nFlood: {n_flood} frames in {out['flood_seconds']:.1f} s "
            f"({out['flood_rate']:.0f} frames/s) on {hub.url}; ECU HCMD1/TSC1 10 ms, HCMD2 20 ms"
        )
        for label, a, b in (
            ("before", t_ecu + 0.5, t_flood0),
            ("during", t_flood0, t_quiet),
            ("after ", t_quiet, t_quiet + after),
        ):
            lats, n_got, n_sent = phase(a, b)
            print(
                f"  {label}: HCMD1 -> actuator_command {n_got}/{n_sent} delivered, {lat_text(lats)}"
            )
            out[f"{label.strip()}_delivered"] = [n_got, n_sent]
            out[f"{label.strip()}_p99_ms"] = 1000 * pct(lats, 0.99) if lats else None
        if drained:
            lag_ms = 1000 * (t_quiet - t_flood1)
            print(f"  hub relayed the flood's last frame {lag_ms:.0f} ms after its end")
        else:
            print("  hub did NOT relay the flood's last frame within 10 s: 'after' from its end")
        print(f"  bridge CPU during the flood: {out['bridge_cpu_flood_pct']:.0f} % of one core")
        print(f"  HCMD1 command timeouts during the flood (+ <= 1 s after): {n_to}")
        warn = "yes" if out["queue_warn_during_flood"] else "no"
        print(f"  'receive queue' diagnostic WARN during the flood: {warn}")
        if recover is None:
            print("  ECU NOT back in control after the flood")
        else:
            print(f"  ECU back in control {1000 * recover:.0f} ms after the flood's end")
        for item, keys in (
            ("receive queue", None),
            ("command timeout", ["HCMD1.timeouts", "HCMD2.timeouts", "TSC1.timeouts"]),
            ("rx errors", ["rx_error.unknown_pgn", "rx_error.wrong_source", "rx_error.bad_id"]),
            ("can bus", ["rx_frames", "rx_errors", "bus_load_percent"]),
            ("messages", ["rx.HCMD1", "rx.EEC1", "rx.HSTS2"]),
        ):
            d = diag.get(item)
            if d is None:
                print(f"  {item}: no diagnostics received")
                continue
            vals = d["values"] if keys is None else {k: d["values"].get(k) for k in keys}
            print(
                f"  {item} [{d['level']}] {d['message']}: "
                + ", ".join(f"{k}={v}" for k, v in vals.items())
            )
            out[item] = vals
        teardown(bus, proc, ex, node, spin)
    if as_json:
        print("RESULT " + json.dumps(out), flush=True)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="flood duration")
    ap.add_argument("--rate", type=float, default=10000.0, help="flood frames/s")
    ap.add_argument("--json", action="store_true", help="print a RESULT {json} line too")
    ap.add_argument(
        "--flood-only", nargs=3, metavar=("URL", "RATE", "SECONDS"), help=argparse.SUPPRESS
    )
    args = ap.parse_args()
    if args.flood_only:
        url, rate, secs = args.flood_only
        return flood(url, float(rate), float(secs))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return run(args.seconds, args.rate, args.json)


if __name__ == "__main__":
    sys.exit(main())
