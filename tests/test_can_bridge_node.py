"""can_bridge_node as a process (mirror mode, installed parameter file) on a python-can-remote
hub: it claims four addresses, puts the controller's actuator_command on the bus as TSC1/HCMD1/
TC1 from 0x27, transmits EEC1 from the plant state, and publishes its diagnostics; a burst of
commands lost before the callback is counted."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

NS = "/mwm_can_node"


def test_mirror_mode_node(workspace: Workspace, procs: ProcessGroup) -> None:
    import can

    from mwm_can_bridge.hub import CanHub
    from mwm_can_bridge.j1939.codec import J1939Codec

    share = workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge"
    codec = J1939Codec(str(share / "dbc" / "mwm_j1939.dbc"))
    probe_py = workspace.repo / "src" / "mwm_can_bridge" / "test" / "node_probe.py"
    frames: list[tuple[int, bytes]] = []
    with CanHub() as hub:
        stop = threading.Event()

        def sniff() -> None:
            bus = can.Bus(**hub.bus_kwargs())
            while not stop.is_set():
                m = bus.recv(0.1)
                if m is not None:
                    frames.append((m.arbitration_id, bytes(m.data)))
            bus.shutdown()

        t = threading.Thread(target=sniff, daemon=True)
        t.start()
        time.sleep(0.3)
        bridge = procs.spawn(
            [str(workspace.executable("mwm_can_bridge", "can_bridge_node")), "--ros-args"]
            + ["-r", f"__ns:={NS}", "--params-file", str(share / "config" / "can_bridge.yaml")]
            + ["-p", "interface:=remote", "-p", f"channel:={hub.url}", "-p", "mode:=mirror"],
            name="can_bridge_node",
        )
        bridge.wait_for_line("J1939 bridge on", timeout=30)
        probe = procs.spawn_python(
            probe_py, "--ns", NS, "--seconds", "2.5", "--flood", "20000", name="probe"
        )
        probe.wait_for_line("MATCHED", timeout=30)
        probe.wait_for_line("DONE", timeout=30)
        flooded = int(probe.wait_for_line("FLOODED", timeout=60).split()[1])
        assert probe.wait(15) == 0
        stop.set()
        t.join(5)

    assert "tx_period_ms.EEC1: 10.0" in bridge.output  # parameters logged at start-up
    claims = {fid & 0xFF for fid, _ in frames if fid >> 8 == 0x18EEFF}
    assert claims == {0x00, 0x03, 0x05, 0x27}
    by_id: dict[int, list[bytes]] = {}
    for fid, data in frames:
        by_id.setdefault(fid, []).append(data)
    hcmd1 = codec.decode(0x0CEF0327, by_id[0x0CEF0327][-1]).values
    assert hcmd1["EdcCurrentA"] == 650.0 and hcmd1["D8Current"] == 450.0
    tsc1 = codec.decode(0x0C000027, by_id[0x0C000027][-1]).values
    assert tsc1["EngRqedSpeed_SpeedLimit"] == 1800.0 and tsc1["EngOverrideCtrlMode"] == 1
    assert codec.decode(0x0C010327, by_id[0x0C010327][-1]).values["TransRqedGear"] == 2
    speeds = {codec.decode(0x0CF00400, d).values["EngineSpeed"] for d in by_id[0x0CF00400]}
    assert 1500.0 in speeds  # from machine_state
    assert None in speeds  # "not available" once machine_state stopped (state_timeout)
    assert len(by_id[0x0CEF0327]) > 100  # ~ one HCMD1 per actuator_command
    diags = [json.loads(ln[5:]) for ln in probe.lines if ln.startswith("DIAG ")]
    assert diags
    last: dict[str, Any] = diags[-1]
    assert last["can_bridge_node: can bus"]["level"] == 0
    assert last["can_bridge_node: address claim"]["level"] == 0
    assert int(last["can_bridge_node: messages"]["values"]["tx.HCMD1"]) > 100
    assert "can_bridge_node: command timeout" not in last  # mirror mode
    # a burst of 20,000 actuator_commands at once: the ones lost in the DDS queues before the
    # callback are counted (publication sequence numbers), and reported as a WARN
    ros = last["can_bridge_node: ros inputs"]["values"]
    received, lost = int(ros["actuator_command.received"]), int(ros["actuator_command.lost"])
    print(f"actuator_command: {flooded} published, {received} received, {lost} counted lost")
    assert lost > 0
    assert flooded - 20 <= received + lost <= flooded  # every message accounted for
    assert int(ros["machine_state.received"]) > 100
    assert any(d["can_bridge_node: ros inputs"]["level"] == 1 for d in diags)
    assert last["can_bridge_node: receive queue"]["level"] in (0, 1)
