#!/usr/bin/env python3
"""Benchmark of can_bridge_node: latencies, CPU, and the bus load of the nominal message set.

    bash ros2_ws/setup.sh && source ros2_ws/install/setup.bash
    python src/mwm_can_bridge/benchmarks/bench_bridge.py [--seconds 10]

1. Bus load (computed, no processes): every periodic message of the nominal set (bridge
   transmit + ECU commands at their default periods) with its exact frame length (29-bit ID,
   8 data bytes, real CRC-15 and bit stuffing of representative data; see
   mwm_can_bridge.j1939.busload for the formula) and the worst-case stuffing bound, at 250 kbit/s.
2. ECU mode (live): a python-can-remote hub, can_bridge_node as a process, and this process as
   plant (machine_state at 100 Hz, operator_input at 50 Hz) and as ECU (TSC1 + HCMD1 every 10 ms,
   HCMD2 20 ms, TC1 50 ms) on the hub.
   - frame in -> topic out: HCMD1 carrying a sequence number in EdcCurrentA until the matching
     actuator_command arrives here;
   - topic in -> frame out: machine_state carrying a sequence number in engine_speed until the
     first EEC1 with it leaves the bridge (includes the wait for the 10 ms EEC1 slot);
   - CPU of the bridge process (utime + stime from /proc) over the run, in % of one core.
3. Mirror mode (live): actuator_command published here -> the HCMD1 frame the bridge sends
   (event driven).
Both ends of every latency are time-stamped in this process (one monotonic clock).
"""

from __future__ import annotations

import argparse
import math
import os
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
from mwm_can_bridge.j1939.bridge import BridgeConfig, default_rx_periods, default_tx_periods
from mwm_can_bridge.j1939.busload import frame_bits, worst_case_frame_bits
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.mapping import (
    Command,
    EngineContext,
    OperatorState,
    PlantState,
    command_signals,
    operator_signals,
    plant_signals,
)

SENDERS = {
    "EEC1": 0x00, "EEC2": 0x00, "LFE1": 0x00, "CCVS1": 0x00, "ETC1": 0x03, "ETC2": 0x03,
    "HSTS1": 0x03, "HSTS2": 0x03, "OPI1": 0x05, "TSC1": 0x27, "HCMD1": 0x27, "TC1": 0x27,
    "HCMD2": 0x27,
}  # fmt: skip
DEST = {"TSC1": 0x00, "HCMD1": 0x03, "TC1": 0x03}


def bus_load_table(codec: J1939Codec, bitrate: int) -> None:
    periods = dict(default_tx_periods())
    periods.update(default_rx_periods())
    st = PlantState(
        engine_speed=188.5,
        engine_torque=210.0,
        fuel_rack=0.6,
        fuel_rate=4.2e-6,
        velocity=4.1,
        pressure_a=21.0e6,
        pressure_b=1.9e6,
        pump_flow=1.5e-3,
        pump_displacement_ratio=0.62,
        motor_displacement_ratio=0.8,
        motor_speed=210.0,
        gear=1,
        gear_target=1,
        gearbox_output_speed=70.0,
    )
    values = plant_signals(
        st, OperatorState(accelerator_pedal=0.4), EngineContext(BridgeConfig().reference_torque)
    )
    values["OPI1"] = operator_signals(OperatorState(accelerator_pedal=0.4, direction=1))
    values.update(command_signals(Command(0.7, 0.0, 0.4, 188.5, 1, 0.0, 0.0, False)))
    total_exact = total_worst = 0.0
    print(f"\nBus load of the nominal message set at {bitrate} bit/s")
    print(f"  {'message':8} {'ID':>10} {'period':>8} {'bits':>5} {'worst':>6} {'bit/s':>8}")
    for name, period in periods.items():
        fid, data = codec.encode(
            name, values[name], source=SENDERS[name], destination=DEST.get(name)
        )
        exact = frame_bits(fid, data)
        worst = worst_case_frame_bits(len(data))
        total_exact += exact / period
        total_worst += worst / period
        print(
            f"  {name:8} 0x{fid:08X} {period * 1000:6.0f}ms {exact:5d} {worst:6d} "
            f"{exact / period:8.0f}"
        )
    n_frames = sum(1 / p for p in periods.values())
    print(
        f"  {len(periods)} messages, {n_frames:.0f} frames/s: {total_exact:.0f} bit/s = "
        f"{100 * total_exact / bitrate:.1f} % (exact stuffing), worst case "
        f"{100 * total_worst / bitrate:.1f} %"
    )


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, max(0, math.ceil(q * len(xs)) - 1))]


def summary(label: str, xs: list[float]) -> None:
    if not xs:
        print(f"  {label}: no samples")
        return
    ms = [1000 * x for x in xs]
    print(
        f"  {label}: n={len(ms)} p50 {pct(ms, 0.5):.2f} ms, p99 {pct(ms, 0.99):.2f} ms, "
        f"max {max(ms):.2f} ms, mean {statistics.fmean(ms):.2f} ms"
    )


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def teardown(bus: Any, proc: subprocess.Popen[Any], ex: Any, node: Any, spin: Any) -> None:
    """Stop the benchmark's bus, the bridge process, the executor, node and spin thread."""
    import rclpy

    bus.shutdown()
    proc.terminate()
    try:
        proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    spin.join(2)


def bridge_exe() -> str:
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        exe = Path(p) / "lib" / "mwm_can_bridge" / "can_bridge_node"
        if exe.is_file():
            return str(exe)
    raise SystemExit("can_bridge_node not found: build and source the workspace first")


def start_bridge(hub: CanHub, name: str, *params: str) -> tuple[subprocess.Popen[Any], Any, Any]:
    """Start the bridge on the hub in a namespace of its own (extra ``-p`` params as
    ``key:=value``) and a ROS node ``name`` in the same namespace with an executor (not spun
    yet). Returns (bridge process, node, executor); :func:`teardown` stops them."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    ns = f"/{name}_{os.getpid()}"
    cmd = [bridge_exe(), "--ros-args", "-r", f"__ns:={ns}"]
    for p in ("interface:=remote", f"channel:={hub.url}", *params):
        cmd += ["-p", p]
    proc = subprocess.Popen(
        [*cmd, "--log-level", "warn"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    rclpy.init()
    node = rclpy.create_node(name, namespace=ns)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    return proc, node, ex


def run_live(codec: J1939Codec, seconds: float, mode: str) -> None:
    from rclpy.qos import QoSProfile

    from mwm_interfaces.msg import ActuatorCommand, MachineState, OperatorInput

    with CanHub() as hub:
        proc, node, ex = start_bridge(hub, "bench_bridge", f"mode:={mode}")
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        bus = can.Bus(**hub.bus_kwargs())
        stop = threading.Event()
        sent_frame: dict[int, float] = {}
        frame_lat: list[float] = []
        sent_state: dict[int, float] = {}
        state_lat: list[float] = []
        sent_cmd: dict[int, float] = {}
        mirror_lat: list[float] = []
        lock = threading.Lock()

        def on_cmd(msg: ActuatorCommand) -> None:
            t = time.monotonic()
            seq = round(msg.pump_current_a * 10000)  # 0.1 mA steps
            with lock:
                t0 = sent_frame.pop(seq, None)
            if t0 is not None:
                frame_lat.append(t - t0)

        pub_state = node.create_publisher(MachineState, "machine_state", QoSProfile(depth=10))
        pub_op = node.create_publisher(OperatorInput, "operator_input", QoSProfile(depth=10))
        if mode == "ecu":
            node.create_subscription(
                ActuatorCommand, "actuator_command", on_cmd, QoSProfile(depth=100)
            )
            pub_cmd = None
        else:
            pub_cmd = node.create_publisher(
                ActuatorCommand, "actuator_command", QoSProfile(depth=10)
            )

        def rx_loop() -> None:
            eec1 = codec.message("EEC1").pgn
            hcmd1 = codec.message("HCMD1").pgn
            while not stop.is_set():
                m = bus.recv(0.05)
                if m is None:
                    continue
                t = time.monotonic()
                pgn = (m.arbitration_id >> 8) & 0x3FFFF
                if pgn == eec1:
                    raw = m.data[3] | (m.data[4] << 8)
                    with lock:
                        t0 = sent_state.pop(raw, None)
                    if t0 is not None:
                        state_lat.append(t - t0)
                elif (pgn & 0x3FF00) == hcmd1:
                    raw = m.data[0] | (m.data[1] << 8)
                    with lock:
                        t0 = sent_cmd.pop(raw, None)
                    if t0 is not None:
                        mirror_lat.append(t - t0)

        rx = threading.Thread(target=rx_loop, daemon=True)
        rx.start()
        # wait for DDS discovery and the address claims
        end = time.monotonic() + 15
        while time.monotonic() < end and pub_state.get_subscription_count() == 0:
            time.sleep(0.05)
        time.sleep(1.0)
        cpu0, t_start = cpu_seconds(proc.pid), time.monotonic()
        seq = 0
        k = 0
        next_t = time.monotonic()
        while time.monotonic() - t_start < seconds:
            k += 1
            seq = 1000 + (k % 8000)
            now = time.monotonic()
            # plant: machine_state with engine speed = seq * 0.125 rpm (100 Hz)
            st = MachineState()
            st.engine_speed = seq * 0.125 * 2 * math.pi / 60
            with lock:
                sent_state[seq] = now
            pub_state.publish(st)
            if k % 2 == 0:
                op = OperatorInput()
                op.accelerator_pedal = 0.3
                pub_op.publish(op)
            if mode == "ecu":
                # ECU: HCMD1 with EdcCurrentA = seq * 0.1 mA, TSC1; HCMD2 20 ms; TC1 50 ms
                frames = [("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800})]
                if k % 2 == 0:
                    frames.append(("HCMD2", {"BrakeTorqueFrontRq": 0, "BrakeTorqueRearRq": 0}))
                if k % 5 == 0:
                    frames.append(("TC1", {"TransRqedGear": 1}))
                for name, vals in frames:
                    fid, data = codec.encode(name, vals, source=0x27, destination=DEST.get(name))
                    bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
                cur = (seq % 9000) * 0.1
                fid, data = codec.encode(
                    "HCMD1",
                    {"EdcCurrentA": cur, "EdcCurrentB": 0.0, "D8Current": 400.0},
                    source=0x27,
                    destination=0x03,
                )
                with lock:
                    sent_frame[seq % 9000] = time.monotonic()
                bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))
            else:
                assert pub_cmd is not None
                cmd = ActuatorCommand()
                cmd.pump_current_a = (seq % 9000) * 1e-4
                cmd.motor_current = 0.4
                cmd.engine_speed_request = 188.5
                with lock:
                    sent_cmd[seq % 9000] = time.monotonic()
                pub_cmd.publish(cmd)
            next_t += 0.010
            time.sleep(max(0.0, next_t - time.monotonic()))
        elapsed = time.monotonic() - t_start
        cpu = cpu_seconds(proc.pid) - cpu0
        time.sleep(0.2)
        stop.set()
        rx.join(2)
        print(f"\nLive, {mode} mode, {elapsed:.1f} s (hub {hub.url}, bridge pid {proc.pid})")
        if mode == "ecu":
            summary("frame in (HCMD1) -> topic out (actuator_command)", frame_lat)
            summary("topic in (machine_state) -> frame out (EEC1, incl. 10 ms slot)", state_lat)
            print(
                f"  bridge CPU: {100 * cpu / elapsed:.1f} % of one core "
                f"({cpu:.2f} s in {elapsed:.1f} s)"
            )
        else:
            summary("topic in (actuator_command) -> frame out (HCMD1)", mirror_lat)
            summary("topic in (machine_state) -> frame out (EEC1, incl. 10 ms slot)", state_lat)
            print(f"  bridge CPU: {100 * cpu / elapsed:.1f} % of one core")
        teardown(bus, proc, ex, node, spin)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--bitrate", type=int, default=250000)
    ap.add_argument("--no-live", action="store_true", help="only the computed bus load")
    args = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    codec = J1939Codec(find_default_dbc())
    bus_load_table(codec, args.bitrate)
    if not args.no_live:
        run_live(codec, args.seconds, "ecu")
        run_live(codec, args.seconds, "mirror")
    return 0


if __name__ == "__main__":
    sys.exit(main())
