"""End to end over CAN: plant_node + can_bridge_node (no controller_node) + an ECU process that
knows only the DBC (src/mwm_can_bridge/examples/ecu_example.py), on a python-can-remote hub.

The ECU claims its address, reads EEC1/CCVS1/HSTS2 and sends TSC1 + solenoid currents (HCMD1) +
brakes (HCMD2) through a drive profile: forward, reverse, stop (brakes), forward again, then it
exits while still commanding forward. The machine must accelerate, reverse and stop as commanded,
and once the ECU is gone the bridge's command timeout must bring the pump to neutral (watched on
the bus in HSTS1, as a bus tool would).
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

NS = "/mwm_can_e2e"
PROFILE = "forward:5,reverse:7,stop:4,forward:3"


def _sniff(url: str, dbc: str, stop: threading.Event, out: list[tuple[float, str, Any]]) -> None:
    import can

    from mwm_can_bridge.j1939.codec import J1939Codec

    codec = J1939Codec(dbc)
    bus = can.Bus(interface="remote", channel=url)
    try:
        while not stop.is_set():
            m = bus.recv(0.1)
            if m is None:
                continue
            try:
                d = codec.decode(m.arbitration_id, bytes(m.data), m.is_extended_id)
            except Exception:
                continue
            if d.name in ("HSTS1", "HSTS2", "EEC1"):
                out.append((time.monotonic(), d.name, d.values))
    finally:
        bus.shutdown()


def test_ecu_drives_the_machine_over_can(workspace: Workspace, procs: ProcessGroup) -> None:
    plant_exe = workspace.executable("mwm_plant", "plant_node")
    bridge_exe = workspace.executable("mwm_can_bridge", "can_bridge_node")
    if not plant_exe.exists():
        pytest.skip(f"{plant_exe} not built yet")
    from mwm_can_bridge.hub import CanHub

    dbc = str(workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge" / "dbc")
    dbc += "/mwm_j1939.dbc"
    example = workspace.repo / "src" / "mwm_can_bridge" / "examples" / "ecu_example.py"
    with CanHub() as hub:
        plant = procs.spawn([str(plant_exe), "--ros-args", "-r", f"__ns:={NS}"], name="plant")
        bridge = procs.spawn(
            [str(bridge_exe), "--ros-args", "-r", f"__ns:={NS}"]
            + ["-p", "interface:=remote", "-p", f"channel:={hub.url}"],
            name="can_bridge_node",
        )
        plant.wait_for_line("ready", timeout=30)
        bridge.wait_for_line("J1939 bridge on", timeout=30)
        seen: list[tuple[float, str, Any]] = []
        stop = threading.Event()
        sniffer = threading.Thread(target=_sniff, args=(hub.url, dbc, stop, seen), daemon=True)
        sniffer.start()
        try:
            time.sleep(1.0)  # DDS discovery between plant and bridge
            ecu = procs.spawn_python(
                example,
                *["--interface", "remote", "--channel", hub.url, "--dbc", dbc],
                *["--profile", PROFILE],
                name="ecu",
            )
            ecu.wait_for_line("READY", timeout=15)
            ecu.wait_for_line("DONE", timeout=60)
            t_exit = time.monotonic()
            assert ecu.wait(10) == 0
            bridge.wait_for_line("HCMD1 command timeout", timeout=5)
            time.sleep(2.0)
        finally:
            stop.set()
            sniffer.join(5)

    ends = [json.loads(ln) for ln in ecu.lines if '"phase_end"' in ln]
    assert [e["phase"] for e in ends] == ["forward", "reverse", "stop", "forward"]
    fwd, rev, stp, fwd2 = ends
    # the ECU sees the machine through EEC1 / CCVS1 / HSTS2 only
    assert fwd["dir_speed_kmh"] > 1.0 and fwd["speed_kmh"] > 1.0, fwd
    assert rev["dir_speed_kmh"] < -1.0 and rev["speed_kmh"] > 1.0, rev
    assert abs(stp["dir_speed_kmh"]) < 0.2 and stp["speed_kmh"] < 0.2, stp
    assert fwd2["dir_speed_kmh"] > 1.0, fwd2
    assert abs(fwd["engine_rpm"] - 1800.0) < 150.0, fwd  # TSC1 speed request followed

    pump = [(t, v["PumpDisplacementRatio"]) for t, n, v in seen if n == "HSTS1"]
    before = [r for t, r in pump if t_exit - 1.0 < t < t_exit - 0.05]
    assert before and min(before) > 20.0, before[-5:]  # pump stroked forward while commanded
    after = [(t - t_exit, r) for t, r in pump if t > t_exit]
    neutral = [dt for dt, r in after if r is not None and abs(r) < 2.0]
    assert neutral, after[-5:]
    print(f"pump neutral {neutral[0]:.3f} s after the ECU exited")
    # 30 ms command timeout + swashplate return of the EDC model + bus/ROS latency
    assert neutral[0] < 1.5, after[:20]
    assert all(abs(r) < 2.0 for dt, r in after if dt > neutral[0] + 0.2 and r is not None)
