#!/usr/bin/env python3
"""Benchmark of can_bridge_node: latencies, CPU, and the bus load of the nominal message set.

    bash ros2_ws/setup.sh && source ros2_ws/install/setup.bash
    python src/mwm_can_bridge/benchmarks/bench_bridge.py [--seconds 10]
    python src/mwm_can_bridge/benchmarks/bench_bridge.py --interface socketcan --channel vcan0

The bus: ``--interface`` / ``--channel`` / ``--bitrate``; what they leave empty comes from
python-can's own configuration (CAN_INTERFACE / CAN_CHANNEL / CAN_BITRATE / CAN_CONFIG
environment, ~/.canrc, ...), as for the node with ``interface:=''``. When neither names a bus,
the benchmark starts a python-can-remote hub of its own (``bus: own hub ws://...``). The bridge
gets the same bus (``-p interface:=... -p channel:=... -p bitrate:=...``), and so does the
benchmark's own peer bus (plant and ECU); the live header lines name it.

1. Bus load (computed, no processes): every periodic message of the nominal set (bridge
   transmit + ECU commands at their default periods) with its exact frame length (29-bit ID,
   8 data bytes, real CRC-15 and bit stuffing of representative data; see
   mwm_can_bridge.j1939.busload for the formula) and the worst-case stuffing bound, at 250 kbit/s.
2. ECU mode (live): can_bridge_node as a process on the bus, and this process as plant
   (machine_state at 100 Hz, operator_input at 50 Hz) and as ECU (TSC1 + HCMD1 every 10 ms,
   HCMD2 20 ms, TC1 50 ms) on the same bus.
   - frame in -> topic out: HCMD1 carrying a sequence number in EdcCurrentA until the matching
     actuator_command arrives here;
   - topic in -> frame out: machine_state carrying a sequence number in engine_speed until the
     first EEC1 with it leaves the bridge (includes the wait for the 10 ms EEC1 slot);
   - CPU of the bridge process (utime + stime from /proc) over the run, in % of one core.
3. Mirror mode (live): actuator_command published here -> the HCMD1 frame the bridge sends
   (event driven).
Both ends of every latency are time-stamped in this process (one monotonic clock). ``--json``
adds one ``RESULT {...}`` line with the bus and the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import can

from mwm_can_bridge.hub import CanHub
from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.bridge import BridgeConfig, default_rx_periods, default_tx_periods
from mwm_can_bridge.j1939.bus import BUS_KEYS, python_can_config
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
from mwm_can_bridge.params import SCHEMA
from mwm_common.cli import ArgumentParser, run_tool
from mwm_common.errors import UserError

SENDERS = {
    "EEC1": 0x00, "EEC2": 0x00, "LFE1": 0x00, "CCVS1": 0x00, "ETC1": 0x03, "ETC2": 0x03,
    "HSTS1": 0x03, "HSTS2": 0x03, "OPI1": 0x05, "TSC1": 0x27, "HCMD1": 0x27, "TC1": 0x27,
    "HCMD2": 0x27,
}  # fmt: skip
DEST = {"TSC1": 0x00, "HCMD1": 0x03, "TC1": 0x03}
READY_TIMEOUT = 90.0  # s for the bridge to start, claim and match on DDS (a slow guest: ~20 s)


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


def stats(xs: list[float]) -> dict[str, float] | None:
    """n, p50, p99, max, mean of latencies ``xs`` [s], in ms; None without samples."""
    if not xs:
        return None
    ms = [1000 * x for x in xs]
    return {
        "n": len(ms),
        "p50_ms": pct(ms, 0.5),
        "p99_ms": pct(ms, 0.99),
        "max_ms": max(ms),
        "mean_ms": statistics.fmean(ms),
    }


def summary(label: str, xs: list[float]) -> dict[str, float] | None:
    st = stats(xs)
    if st is None:
        print(f"  {label}: no samples")
        return None
    print(
        f"  {label}: n={st['n']} p50 {st['p50_ms']:.2f} ms, p99 {st['p99_ms']:.2f} ms, "
        f"max {st['max_ms']:.2f} ms, mean {st['mean_ms']:.2f} ms"
    )
    return st


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# --- the bus ---------------------------------------------------------------------------------

OPTION, PYTHON_CAN, DEFAULT = "command line", "python-can configuration", "bridge default"


class BusLike(Protocol):
    """What :func:`start_bridge` needs of a bus: python-can keyword arguments (a `BenchBus`, or
    a `CanHub` as in bench_flood.py)."""

    def bus_kwargs(self) -> dict[str, Any]: ...


@dataclass
class BenchBus:
    """The bus the benchmark measures on: one named by the options or python-can's
    configuration (``hub`` None), or the benchmark's own hub."""

    interface: str
    channel: str
    bitrate: int
    sources: dict[str, str]
    hub: CanHub | None = None

    def bus_kwargs(self) -> dict[str, Any]:
        if self.hub is not None:
            kw: dict[str, Any] = self.hub.bus_kwargs()
        else:
            kw = {"interface": self.interface, "channel": self.channel}
            kw = {k: v for k, v in kw.items() if v}
        kw["bitrate"] = self.bitrate
        return kw

    def text(self) -> str:
        """'socketcan vcan0' or 'own hub ws://127.0.0.1:PORT/' (the header lines)."""
        if self.hub is not None:
            return f"own hub {self.hub.url}"
        return f"{self.interface or '(python-can default)'} {self.channel or '(no channel)'}"

    def origin(self) -> str:
        if self.hub is not None:
            return "neither --interface/--channel nor python-can's configuration names a bus"
        return ", ".join(f"{k}: {self.sources[k]}" for k in BUS_KEYS if k in self.sources)


def check_interface(value: str, where: str) -> str:
    from can.interfaces import VALID_INTERFACES

    if value not in VALID_INTERFACES:
        raise UserError(
            f"{where} {value!r}: not a python-can interface (allowed: "
            f"{', '.join(sorted(VALID_INTERFACES))}; '' = python-can's configuration)"
        )
    return value


def check_bitrate(value: Any, where: str) -> int:
    """The bridge's own range (its ``bitrate`` parameter in params.SCHEMA)."""
    param = SCHEMA["bitrate"]
    try:
        rate = int(str(value))
    except ValueError:
        rate = -1
    assert param.lo is not None and param.hi is not None
    if not param.lo <= rate <= param.hi:
        raise UserError(f"{where} {value}: must be {param.allowed()} bit/s (J1939: 250000)")
    return rate


def resolve_bus(interface: str, channel: str, bitrate: int | None) -> BenchBus:
    """Each of interface, channel, bitrate from the option, else python-can's configuration;
    the bitrate else the bridge's default. ``hub`` is left None: the caller starts one when
    :attr:`BenchBus.sources` names neither an interface nor a channel."""
    cfg = python_can_config()
    given = {"interface": interface, "channel": channel, "bitrate": bitrate}
    values: dict[str, Any] = {}
    sources: dict[str, str] = {}
    for k in BUS_KEYS:
        for src, d in ((OPTION, given), (PYTHON_CAN, cfg)):
            if d.get(k) not in (None, ""):
                values[k], sources[k] = d[k], src
                break
    if "interface" in values:
        where = (
            "--interface"
            if sources["interface"] == OPTION
            else ("python-can configuration (CAN_INTERFACE, ~/.canrc): interface")
        )
        check_interface(str(values["interface"]), where)
    if "bitrate" in values:
        where = (
            "--bitrate"
            if sources["bitrate"] == OPTION
            else ("python-can configuration (CAN_BITRATE, ~/.canrc): bitrate")
        )
        rate = check_bitrate(values["bitrate"], where)
    else:
        rate, sources["bitrate"] = int(SCHEMA["bitrate"].default), DEFAULT
    return BenchBus(str(values.get("interface", "")), str(values.get("channel", "")), rate, sources)


def open_bus(bus: BusLike, text: str) -> can.BusABC:
    """The benchmark's own end of the bus; a bus that does not open is ONE line, exit 2."""
    try:
        return can.Bus(**bus.bus_kwargs())
    except Exception as exc:  # noqa: BLE001 - OSError, CanError, ValueError, ImportError ...
        raise UserError(f"cannot open the CAN bus {text}: {exc}") from None


# --- the bridge process ----------------------------------------------------------------------

_BRIDGE_LOGS: dict[int, Any] = {}  # bridge pid -> its stderr (a temporary file)


class BridgeFailed(Exception):
    """The bridge process ended or did not come up; the message says why (one line)."""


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
    log = _BRIDGE_LOGS.pop(proc.pid, None)
    if log is not None:
        log.close()
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    if spin is not None:
        spin.join(2)


def bridge_exe() -> str:
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        exe = Path(p) / "lib" / "mwm_can_bridge" / "can_bridge_node"
        if exe.is_file():
            return str(exe)
    raise SystemExit("can_bridge_node not found: build and source the workspace first")


def yaml_str(text: str) -> str:
    """A ``-p key:=value`` value that stays a string ('0' is a kvaser channel, not 0)."""
    return "'" + text.replace("'", "''") + "'"


def start_bridge(bus: BusLike, name: str, *params: str) -> tuple[subprocess.Popen[Any], Any, Any]:
    """Start the bridge on ``bus`` (the same interface, channel and bitrate as
    ``bus.bus_kwargs()``; what that leaves out is '' = python-can's configuration for the
    node) in a namespace of its own (extra ``-p`` params as ``key:=value``) and a ROS node
    ``name`` in the same namespace with an executor (not spun yet). Returns (bridge process,
    node, executor); :func:`teardown` stops them, :func:`bridge_failure` says why it ended."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    kw = bus.bus_kwargs()
    ns = f"/{name}_{os.getpid()}"
    cmd = [bridge_exe(), "--ros-args", "-r", f"__ns:={ns}"]
    bus_params = [f"{k}:={yaml_str(str(kw.get(k) or ''))}" for k in ("interface", "channel")]
    if kw.get("bitrate"):
        bus_params.append(f"bitrate:={int(kw['bitrate'])}")
    for p in (*bus_params, *params):
        cmd += ["-p", p]
    log = tempfile.TemporaryFile("w+")
    proc = subprocess.Popen([*cmd, "--log-level", "warn"], stdout=subprocess.DEVNULL, stderr=log)
    _BRIDGE_LOGS[proc.pid] = log
    rclpy.init()
    node = rclpy.create_node(name, namespace=ns)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    return proc, node, ex


def bridge_failure(proc: subprocess.Popen[Any]) -> str:
    """'' while the bridge runs, else one line: its exit code and its last output line."""
    code = proc.poll()
    if code is None:
        return ""
    last = ""
    log = _BRIDGE_LOGS.get(proc.pid)
    if log is not None:
        log.seek(0)
        lines = [ln.strip() for ln in log.read().splitlines() if ln.strip()]
        last = lines[-1] if lines else ""
    return f"can_bridge_node exited with code {code}" + (f": {last}" if last else "")


# --- the live runs ---------------------------------------------------------------------------


def run_live(codec: J1939Codec, seconds: float, mode: str, where: BenchBus) -> dict[str, Any]:
    """One live run on ``where`` (the bus named, or the own hub in ``where.hub``); prints its
    figures and returns them."""
    from rclpy.qos import QoSProfile

    from mwm_interfaces.msg import ActuatorCommand, MachineState, OperatorInput

    bus = open_bus(where, where.text())
    proc, node, ex = start_bridge(where, "bench_bridge", f"mode:={mode}")
    spin: threading.Thread | None = None
    stop = threading.Event()
    rx: threading.Thread | None = None
    try:
        spin = threading.Thread(target=ex.spin, daemon=True)
        spin.start()
        sent_frame: dict[int, float] = {}
        frame_lat: list[float] = []
        sent_state: dict[int, float] = {}
        state_lat: list[float] = []
        sent_cmd: dict[int, float] = {}
        mirror_lat: list[float] = []
        sources_seen: set[int] = set()
        got_cmd = threading.Event()
        lock = threading.Lock()

        def on_cmd(msg: ActuatorCommand) -> None:
            t = time.monotonic()
            got_cmd.set()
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
                try:
                    m = bus.recv(0.05)
                except (can.CanError, OSError, ValueError):
                    if stop.is_set():
                        return
                    raise
                if m is None:
                    continue
                t = time.monotonic()
                sources_seen.add(m.arbitration_id & 0xFF)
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

        # ready: DDS matched both ways, and the engine (0x00) and transmission (0x03) CAs of
        # the bridge are on the bus (claimed, transmitting)
        def ready() -> bool:
            if pub_state.get_subscription_count() == 0 or not {0x00, 0x03} <= sources_seen:
                return False
            if pub_cmd is not None:
                return pub_cmd.get_subscription_count() > 0
            return got_cmd.is_set()

        end = time.monotonic() + READY_TIMEOUT
        while not ready():
            why = bridge_failure(proc)
            if why:
                raise BridgeFailed(why)
            if time.monotonic() > end:
                raise BridgeFailed(
                    f"the bridge on {where.text()} was not on the bus and on DDS within "
                    f"{READY_TIMEOUT:.0f} s "
                    f"(CAs seen on the bus: {sorted(sources_seen)})"
                )
            time.sleep(0.05)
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
        time.sleep(0.2)  # the last frames and topics on their way
        why = bridge_failure(proc)
        if why:
            raise BridgeFailed(why)
        print(f"\nLive, {mode} mode, {elapsed:.1f} s (bus: {where.text()}, bridge pid {proc.pid})")
        out: dict[str, Any] = {"seconds": elapsed}
        if mode == "ecu":
            out["frame_in_topic_out"] = summary(
                "frame in (HCMD1) -> topic out (actuator_command)", frame_lat
            )
        else:
            out["topic_in_frame_out"] = summary(
                "topic in (actuator_command) -> frame out (HCMD1)", mirror_lat
            )
        out["state_in_eec1_out"] = summary(
            "topic in (machine_state) -> frame out (EEC1, incl. 10 ms slot)", state_lat
        )
        out["bridge_cpu_percent"] = 100 * cpu / elapsed
        print(
            f"  bridge CPU: {100 * cpu / elapsed:.1f} % of one core "
            f"({cpu:.2f} s in {elapsed:.1f} s)"
        )
        return out
    finally:
        stop.set()
        if rx is not None:
            rx.join(2)
        teardown(bus, proc, ex, node, spin)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = ArgumentParser(prog="bench_bridge.py", description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="length of each live run [s]")
    ap.add_argument(
        "--interface",
        default="",
        help="python-can interface of the bus (socketcan, remote, ...; default: python-can's "
        "configuration, CAN_INTERFACE / ~/.canrc; when that names no bus either, an own hub)",
    )
    ap.add_argument(
        "--channel",
        default="",
        help="CAN channel (vcan0, can0, ws://127.0.0.1:54701/ ...; default: python-can's "
        "configuration, CAN_CHANNEL / ~/.canrc)",
    )
    ap.add_argument(
        "--bitrate",
        type=int,
        default=None,
        help="bit rate [bit/s] of the bus load table, given to the bridge and the bus "
        "(default: python-can's configuration, CAN_BITRATE, else 250000)",
    )
    ap.add_argument(
        "--mode",
        choices=("both", "ecu", "mirror"),
        default="both",
        help="the live runs: the bridge in ECU mode, in mirror mode, or both (default)",
    )
    ap.add_argument("--no-live", action="store_true", help="only the computed bus load")
    ap.add_argument("--json", action="store_true", help="also print RESULT {json} at the end")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.seconds) and args.seconds > 0):
        ap.error(f"--seconds {args.seconds:g}: must be a duration > 0 s")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    where = resolve_bus(args.interface, args.channel, args.bitrate)
    codec = J1939Codec(find_default_dbc())
    bus_load_table(codec, where.bitrate)
    result: dict[str, Any] = {}
    if not args.no_live:
        own_hub = "interface" not in where.sources and "channel" not in where.sources
        modes = ("ecu", "mirror") if args.mode == "both" else (args.mode,)
        with CanHub() if own_hub else contextlib.nullcontext() as hub:
            where.hub = hub
            print(f"\nbus: {where.text()} ({where.origin()})", flush=True)
            try:
                for mode in modes:
                    result[mode] = run_live(codec, args.seconds, mode, where)
            except BridgeFailed as exc:
                print(f"bench_bridge.py: {exc}", file=sys.stderr)
                return 1
    if args.json:
        result["bus"] = where.text()
        result.update(interface=where.interface, channel=where.channel, bitrate=where.bitrate)
        if where.hub is not None:
            result.update(interface="remote", channel=where.hub.url)
        print("RESULT " + json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(run_tool("bench_bridge.py", main))
