#!/usr/bin/env python3
"""The live real-time graph measured from outside: plant_node + can_bridge_node + an ECU.

    source ros2_ws/install/setup.bash
    python src/mwm_bringup/benchmarks/bench_live.py [--seconds 60] [--burn]
        [--plant-param KEY:=VALUE ...] [--bridge-param KEY:=VALUE ...]

One run starts a user-space CAN hub (``mwm_can_bridge.hub.CanHub``), plant_node and
can_bridge_node (ECU mode) and, each in its own process as an outsider would measure:

* a ROS subscriber of ``machine_state`` (arrival times; it also keeps every ``diagnostics``);
* a python-can peer on the hub (arrival times of the bridge's EEC1 and HSTS1 frames);
* a bare Python sleep loop at 100 Hz (absolute targets): the baseline, in the same run.

This process is the ECU: TSC1 and HCMD1 every 10 ms, HCMD2 every 20 ms (park brake released),
the EDC A current stepped between 0 and 600 mA every 0.5 s, each step at a random phase of the
tick. Printed: the inter-arrival times of
``machine_state`` and EEC1 (p50/p99/max, and their error from the nominal period) beside the
bare loop's; the HIL latency from the HCMD1 frame with a new EDC current to the first HSTS1 frame
whose PumpDisplacementRatio moved towards it (p50/p99/max, in plant ticks of 10 ms); the
plant's real-time factor over the run and its overruns; the CPU of each process; the health
verdict of ``mwm_bringup.health`` on the nodes' diagnostics. ``--burn``: a second process
burns one core all along (the degraded case: the figures and the health verdict must agree).
Runs on its own ROS_DOMAIN_ID (default 96) and localhost discovery.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "tests"))

from mwm_common.realtime import set_fifo_priority  # noqa: E402

NS = "/bench_live"
PERIOD = 0.010  # s: the plant's tick and the bare loop's period
EDC_STEP_S = 0.5  # s between EDC current steps
EDC_HIGH_MA = 600.0  # above the EDC threshold (350 mA): about half displacement
MOVED_PCT = 0.3  # % of PumpDisplacementRatio: "moved towards the new current"
WARMUP_S = 2.0  # s of every series dropped at the start (discovery, first frames)


# ---------------------------------------------------------------------------------- children
def child_bare(seconds: float, out: Path) -> None:
    """A bare sleep loop at 100 Hz to absolute targets: the arrival times of its wake-ups."""
    gc.disable()
    times: list[float] = []
    t = time.monotonic()
    end = t + seconds
    nxt = t + PERIOD
    while nxt < end:
        time.sleep(max(0.0, nxt - time.monotonic()))
        times.append(time.monotonic())
        nxt += PERIOD
    out.write_text(json.dumps({"times": times}))


def child_state(seconds: float, out: Path) -> None:
    """A ROS subscriber of machine_state (arrival times) and diagnostics (all statuses)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy

    from mwm_interfaces.msg import ActuatorCommand, MachineState

    gc.disable()
    rclpy.init()
    node = rclpy.create_node("bench_live_subscriber", namespace=NS)
    times: list[float] = []
    ratios: list[float] = []
    commands: list[tuple[float, float]] = []
    diags: list[tuple[float, str, dict[str, str]]] = []

    def on_state(m: MachineState) -> None:
        times.append(time.monotonic())
        ratios.append(m.pump_displacement_ratio)

    def on_command(m: ActuatorCommand) -> None:
        commands.append((time.monotonic(), m.pump_current_a))

    def on_diag(m: DiagnosticArray) -> None:
        now = time.monotonic()
        for s in m.status:
            diags.append((now, s.name, {kv.key: kv.value for kv in s.values}))

    qos = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
    node.create_subscription(MachineState, "machine_state", on_state, qos)
    node.create_subscription(DiagnosticArray, "diagnostics", on_diag, 50)
    node.create_subscription(ActuatorCommand, "actuator_command", on_command, qos)
    print("READY", flush=True)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    out.write_text(
        json.dumps({"times": times, "ratios": ratios, "commands": commands, "diags": diags})
    )
    node.destroy_node()
    rclpy.try_shutdown()


def child_bus(seconds: float, out: Path, url: str, dbc: str) -> None:
    """A python-can peer on the hub: arrival times of EEC1, (time, pump ratio) of HSTS1."""
    import can

    from mwm_can_bridge.j1939.codec import J1939Codec

    gc.disable()
    codec = J1939Codec(dbc)
    eec1_id = codec.message("EEC1").frame_id(0x00) & 0x03FFFF00  # PGN and destination bits
    hsts1_id = codec.message("HSTS1").frame_id(0x03) & 0x03FFFF00
    hcmd1_id = codec.message("HCMD1").frame_id(0x27, 0x03) & 0x03FFFF00
    bus = can.Bus(interface="remote", channel=url)
    eec1: list[float] = []
    hsts1: list[tuple[float, float]] = []
    raw: list[tuple[float, bytes]] = []
    hcmd1: list[tuple[float, bytes]] = []
    print("READY", flush=True)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            m = bus.recv(0.1)
            if m is None:
                continue
            now = time.monotonic()
            key = m.arbitration_id & 0x03FFFF00
            if key == eec1_id:
                eec1.append(now)
            elif key == hsts1_id:
                raw.append((now, bytes(m.data)))
            elif key == hcmd1_id:
                hcmd1.append((now, bytes(m.data)))
    finally:
        bus.shutdown()
    for t, data in raw:  # decoded after the run: nothing but time stamps while it runs
        d = codec.decode(hsts1_id | 0x03, data)
        ratio = d.value("PumpDisplacementRatio")
        if ratio is not None:
            hsts1.append((t, ratio))
    edc = []
    for t, data in hcmd1:
        v = codec.decode(hcmd1_id | 0x27, data).value("EdcCurrentA")
        edc.append((t, (v or 0.0) / 1000.0))
    out.write_text(json.dumps({"eec1": eec1, "hsts1": hsts1, "hcmd1": edc}))


def child_burn(seconds: float) -> None:
    end = time.monotonic() + seconds
    x = 0
    while time.monotonic() < end:
        for _ in range(10000):
            x += 1


# ---------------------------------------------------------------------------------- figures
def pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))] if s else math.nan


def intervals(times: list[float], t_from: float) -> list[float]:
    kept = [t for t in times if t >= t_from]
    return [b - a for a, b in zip(kept, kept[1:], strict=False)]


def command_latencies(
    steps: list[tuple[float, float]], commands: list[tuple[float, float]]
) -> list[float]:
    """From each EDC step's HCMD1 to the first actuator_command with the new current."""
    out: list[float] = []
    for t_send, direction in steps:
        for t, current in commands:
            if t > t_send and (current > 0.3 if direction > 0 else current < 0.05):
                out.append(t - t_send)
                break
    return out


def hil_latencies(
    steps: list[tuple[float, float]], hsts1: list[tuple[float, float]], scale: float = 1.0
) -> list[float]:
    """For each (send time, direction +1/-1) of an EDC step: the time to the first HSTS1 frame
    whose pump ratio moved by more than MOVED_PCT in that direction from the last frame before
    the step. Steps without such a frame before the next step are left out (counted apart)."""
    out: list[float] = []
    for i, (t_send, direction) in enumerate(steps):
        t_next = steps[i + 1][0] if i + 1 < len(steps) else math.inf
        before = [r for t, r in hsts1 if t < t_send]
        if not before:
            continue
        r0 = before[-1]
        for t, r in hsts1:
            if t_send < t < t_next and (r - r0) * direction * scale > MOVED_PCT:
                out.append(t - t_send)
                break
    return out


def cpu_seconds(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/stat") as f:
            parts = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return math.nan
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def row(name: str, xs: list[float], nominal: float | None = None) -> str:
    if not xs:
        return f"  {name:34s} no samples"
    text = (
        f"  {name:34s} p50 {pct(xs, 0.5) * 1e3:6.2f}  p99 {pct(xs, 0.99) * 1e3:6.2f}  "
        f"max {max(xs) * 1e3:7.2f} ms"
    )
    if nominal is not None:
        err = [abs(x - nominal) for x in xs]
        text += (
            f" | error p50 {pct(err, 0.5) * 1e3:5.2f}  p99 {pct(err, 0.99) * 1e3:5.2f}"
            f"  max {max(err) * 1e3:6.2f} ms  (n {len(xs)})"
        )
    return text


# ---------------------------------------------------------------------------------- the ECU
class Ecu:
    """TSC1 + HCMD1 every 10 ms, HCMD2 every 20 ms, on absolute deadlines; EDC steps logged."""

    def __init__(self, url: str, dbc: str) -> None:
        import can

        from mwm_can_bridge.j1939.codec import J1939Codec

        self.can = can
        self.codec = J1939Codec(dbc)
        self.bus = can.Bus(interface="remote", channel=url)
        self.steps: list[tuple[float, float]] = []  # (send time of the new current, +1/-1)
        self.edc_ma = 0.0
        self.rng = random.Random(14)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _send(self, name: str, values: dict[str, float], dest: int | None = None) -> None:
        fid, data = self.codec.encode(name, values, source=0x27, destination=dest)
        self.bus.send(self.can.Message(arbitration_id=fid, data=data, is_extended_id=True))

    def start(self) -> None:
        self._thread.start()

    def stop_stepping(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.bus.shutdown()

    def _run(self) -> None:
        k = 0
        t0 = time.monotonic()
        next_step = t0 + 1.0
        while not self._stop.is_set():
            target = t0 + k * PERIOD
            time.sleep(max(0.0, target - time.monotonic()))
            now = time.monotonic()
            new = None
            if now >= next_step:
                new = 0.0 if self.edc_ma else EDC_HIGH_MA
                next_step += EDC_STEP_S
            if new is not None:
                # the new current at a random phase of the plant's tick (an ECU's own clock):
                # else every step of a run would meet the plant and HSTS1 at the same phase
                time.sleep(self.rng.uniform(0.0, 0.9 * PERIOD))
                self.steps.append((time.monotonic(), 1.0 if new > self.edc_ma else -1.0))
                self.edc_ma = new
            self._send(
                "HCMD1",
                {"EdcCurrentA": self.edc_ma, "EdcCurrentB": 0.0, "D8Current": 320.0},
                dest=0x03,
            )
            self._send("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1500.0}, 0)
            if k % 2 == 0:
                self._send(
                    "HCMD2",
                    {
                        "BrakeTorqueFrontRq": 0.0,
                        "BrakeTorqueRearRq": 0.0,
                        "DiffLockRq": 0,
                        "ParkBrakeReleaseRq": 1,
                    },
                )
            k += 1
            if target + PERIOD < time.monotonic():  # fell behind: skip, never burst
                k = int((time.monotonic() - t0) / PERIOD) + 1


# ---------------------------------------------------------------------------------- main
def ros_args(params: list[str]) -> list[str]:
    out: list[str] = []
    for p in params:
        out += ["-p", p]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--domain", type=int, default=96)
    ap.add_argument("--burn", action="store_true", help="a second process burns one core")
    ap.add_argument("--plant-param", action="append", default=[], metavar="KEY:=VALUE")
    ap.add_argument("--bridge-param", action="append", default=[], metavar="KEY:=VALUE")
    ap.add_argument(
        "--rt",
        type=int,
        default=0,
        metavar="PRIO",
        help="SCHED_FIFO at PRIO for everything: both nodes (realtime_priority), the hub, the "
        "ECU, the measuring processes and the bare loop (a fair baseline); needs the right",
    )
    ap.add_argument("--child", choices=("bare", "state", "bus", "burn"), help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--url", help=argparse.SUPPRESS)
    ap.add_argument("--dbc", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child and a.rt:
        warning = set_fifo_priority(a.rt)
        if warning:
            print(f"bench_live --child {a.child}: {warning}", file=sys.stderr)
    if a.child == "bare":
        child_bare(a.seconds, a.out)
        return 0
    if a.child == "state":
        child_state(a.seconds, a.out)
        return 0
    if a.child == "bus":
        child_bus(a.seconds, a.out, a.url, a.dbc)
        return 0
    if a.child == "burn":
        child_burn(a.seconds)
        return 0
    return run(a)


def run(a: argparse.Namespace) -> int:
    from helpers.workspace import WORKSPACE

    from mwm_bringup.health import Health, format_verdict
    from mwm_can_bridge.hub import CanHub

    load = os.getloadavg()[0]
    qemu = subprocess.run(["pgrep", "-f", "qemu-system"], capture_output=True).returncode == 0
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    dbc = str(WORKSPACE.install / "mwm_can_bridge" / "share" / "mwm_can_bridge" / "dbc")
    dbc += "/mwm_j1939.dbc"
    tmp = Path(tempfile.mkdtemp(prefix="bench_live_"))
    procs: dict[str, subprocess.Popen[bytes]] = {}
    me = [sys.executable, str(Path(__file__).resolve())]
    if a.rt:
        me += ["--rt", str(a.rt)]
        a.plant_param = [*a.plant_param, f"realtime_priority:={a.rt}"]
        a.bridge_param = [*a.bridge_param, f"realtime_priority:={a.rt}"]
        warning = set_fifo_priority(a.rt)  # this process: the ECU (its thread inherits it)
        if warning:
            print(f"bench_live: {warning}", file=sys.stderr)
            return 2

    def spawn(name: str, cmd: list[str], pipe: bool = False) -> subprocess.Popen[bytes]:
        p = subprocess.Popen(
            cmd,
            env=env,
            stdout=subprocess.PIPE if pipe else subprocess.DEVNULL,
            stderr=subprocess.DEVNULL if not pipe else subprocess.STDOUT,
        )
        procs[name] = p
        return p

    def wait_line(p: subprocess.Popen[bytes], text: str, timeout: float) -> None:
        assert p.stdout is not None
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            line = p.stdout.readline().decode(errors="replace")
            if text in line:
                return
            if not line and p.poll() is not None:
                raise RuntimeError(f"process exited ({p.returncode}) before {text!r}")
        raise TimeoutError(text)

    hub = CanHub().start()
    if a.rt and hub.proc is not None:
        for tid in os.listdir(f"/proc/{hub.proc.pid}/task"):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(a.rt))
    ecu: Ecu | None = None
    try:
        ros = ["--ros-args", "-r", f"__ns:={NS}"]
        plant = spawn(
            "plant_node",
            [str(WORKSPACE.executable("mwm_plant", "plant_node")), *ros, *ros_args(a.plant_param)],
            pipe=True,
        )
        bridge = spawn(
            "can_bridge_node",
            [
                str(WORKSPACE.executable("mwm_can_bridge", "can_bridge_node")),
                *ros,
                *ros_args(["interface:=remote", f"channel:={hub.url}", *a.bridge_param]),
            ],
            pipe=True,
        )
        wait_line(plant, "ready", 60)
        wait_line(bridge, "J1939 bridge on", 60)
        for p in (plant, bridge):  # keep their pipes drained
            threading.Thread(target=lambda p=p: p.stdout.read(), daemon=True).start()
        total = a.seconds + WARMUP_S
        child = [*me, "--seconds", str(total + 1.0)]
        st = spawn("subscriber", [*child, "--child", "state", "--out", str(tmp / "state")], True)
        bus = spawn(
            "bus peer",
            [*child, "--child", "bus", "--out", str(tmp / "bus"), "--url", hub.url, "--dbc", dbc],
            True,
        )
        wait_line(st, "READY", 60)
        wait_line(bus, "READY", 60)
        ecu = Ecu(hub.url, dbc)
        ecu.start()
        time.sleep(1.0)  # discovery between the subscriber and the plant (not measured)
        t_start = time.monotonic()
        spawn(
            "bare loop",
            [*me, "--seconds", str(total), "--child", "bare", "--out", str(tmp / "bare")],
        )
        if a.burn:
            spawn("burn", [*me, "--seconds", str(total + 1.0), "--child", "burn"])
        cpu0 = {k: cpu_seconds(p.pid) for k, p in procs.items()}
        time.sleep(total)
        wall = time.monotonic() - t_start
        cpu = {k: (cpu_seconds(p.pid) - cpu0[k]) / wall for k, p in procs.items()}
        ecu.stop_stepping()
        for name in ("bare loop", "subscriber", "bus peer"):
            procs[name].wait(30)
        steps = ecu.steps
        died = {k: procs[k].poll() for k in ("plant_node", "can_bridge_node")}
        died = {k: c for k, c in died.items() if c is not None}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.terminate()
        for p in procs.values():
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        hub.stop()

    if died:  # a node that fails fails the run: no figures of a graph that was not there
        for k, c in died.items():
            print(f"bench_live: {k} exited with code {c} during the run", file=sys.stderr)
        return 1
    t_from = t_start + WARMUP_S
    bare = intervals(json.loads((tmp / "bare").read_text())["times"], t_from)
    sdata = json.loads((tmp / "state").read_text())
    state = intervals(sdata["times"], t_from)
    bdata = json.loads((tmp / "bus").read_text())
    eec1 = intervals(bdata["eec1"], t_from)
    hsts1 = [(t, r) for t, r in bdata["hsts1"]]
    measured = [s for s in steps if s[0] >= t_from]
    lat = hil_latencies(measured, hsts1)
    # where the time goes: HCMD1 -> actuator_command (bridge), -> machine_state (plant)
    lat_cmd = command_latencies(measured, [(t, c) for t, c in sdata["commands"]])
    states = list(zip(sdata["times"], [100.0 * r for r in sdata["ratios"]], strict=True))
    lat_state = hil_latencies(measured, states)
    n_steps = len([s for s in steps if s[0] >= t_from])

    health = Health(lockstep=False)
    plant_diag: list[tuple[float, dict[str, str]]] = []
    for t, name, values in sdata["diags"]:
        if t >= t_from:
            health.add(t, name, values)
            if name.endswith(": plant"):
                plant_diag.append((t, values))
    rtf = math.nan
    overruns = "?"
    if len(plant_diag) >= 2:
        (t0, v0), (t1, v1) = plant_diag[0], plant_diag[-1]
        rtf = (float(v1["sim_time_s"]) - float(v0["sim_time_s"])) / (t1 - t0)
        overruns = str(int(v1["overruns"]) - int(v0["overruns"]))
    tick_cost = plant_diag[-1][1].get("tick_cost_us", "?") if plant_diag else "?"

    print(
        f"live graph (plant_node + can_bridge_node on a CanHub, this process the ECU), "
        f"{a.seconds:.0f} s{' with a second process burning one core' if a.burn else ''}"
        f"{f'; SCHED_FIFO {a.rt} for every process but the burner' if a.rt else ''}"
    )
    print(
        f"  load before the run: {load:.2f} (1 min){', a QEMU guest running' if qemu else ''}; "
        f"plant params {a.plant_param or 'defaults'}, bridge params {a.bridge_param or 'defaults'}"
    )
    print("  inter-arrival times (each in its own process, one clock):")
    print(row("bare sleep loop, 100 Hz (baseline)", bare, PERIOD))
    print(row("machine_state at a ROS subscriber", state, PERIOD))
    print(row("EEC1 on the bus at a python-can peer", eec1, 0.010))
    if lat:
        ticks = [x / PERIOD for x in lat]
        print(
            f"  HIL latency HCMD1 -> HSTS1          p50 {pct(ticks, 0.5):5.2f}  p99 "
            f"{pct(ticks, 0.99):5.2f}  max {max(ticks):5.2f} ticks of 10 ms "
            f"({len(lat)} of {n_steps} EDC steps seen)"
        )
    else:
        print(f"  HIL latency HCMD1 -> HSTS1          no step seen ({n_steps} steps)")
    lat_hub = command_latencies(measured, [(t, c) for t, c in bdata["hcmd1"]])
    for what, xs in (
        ("-> a bus peer (hub)", lat_hub),
        ("-> actuator_command", lat_cmd),
        ("-> machine_state", lat_state),
    ):
        if xs:
            print(
                f"    of which HCMD1 {what:20s} p50 {pct(xs, 0.5) * 1e3:5.1f}  p99 "
                f"{pct(xs, 0.99) * 1e3:5.1f}  max {max(xs) * 1e3:5.1f} ms"
            )
    print(f"  plant real-time factor              {rtf:.4f} over the run")
    print(f"  plant overruns (> 1.5 ticks)        {overruns} in the run; tick cost {tick_cost} us")
    for k, v in cpu.items():
        print(f"  CPU {k:32s} {v * 100:5.1f} % of one core")
    print("  " + format_verdict(health.verdict()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
