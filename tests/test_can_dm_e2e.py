"""End to end over CAN: DM1 by BAM, DM2 by RTS/CTS and DM11 between can_bridge_node and the
example ECU (src/mwm_can_bridge/examples/ecu_example.py: it knows only the DBC and the README),
on a python-can-remote hub. A probe stands in for the plant: its machine_state carries
``active_faults`` (three faults, two on the transmission), then none.

The ECU must read the transmission's DM1 with both DTCs (SPN/FMI/OC) through BAM and the
engine's single-frame DM1; after the faults end, DM2 from the transmission through RTS/CTS
(both previously active, OC 1); DM11 is acknowledged and the next DM2 is empty. The bridge's
``dtc`` topic shows the same DTCs, stamped with the probe's machine time.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.procs import ProcessGroup
from helpers.workspace import Workspace

NS = "/mwm_can_dm_e2e"
FAULTS = "engine_speed.not_available;pressure_a.not_available;edc_a.open"
PROFILE = "diag:4.5,dm2:1,dm11:1,dm2:1"


def test_dm1_bam_dm2_rts_cts_dm11_over_can(
    workspace: Workspace, procs: ProcessGroup, tmp_path: Path
) -> None:
    bridge_exe = workspace.executable("mwm_can_bridge", "can_bridge_node")
    if not bridge_exe.exists():
        pytest.skip(f"{bridge_exe} not built yet")
    from mwm_can_bridge.hub import CanHub

    share = workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge"
    dbc = str(share / "dbc" / "mwm_j1939.dbc")
    src = workspace.repo / "src" / "mwm_can_bridge"
    faults = tmp_path / "faults"
    faults.write_text("")
    with CanHub() as hub:
        bridge = procs.spawn(
            [str(bridge_exe), "--ros-args", "-r", f"__ns:={NS}"]
            + ["-p", "interface:=remote", "-p", f"channel:={hub.url}"],
            name="can_bridge_node",
        )
        bridge.wait_for_line("J1939 bridge on", timeout=30)
        probe = procs.spawn_python(
            src / "test" / "dm_probe.py",
            *["--ns", NS, "--faults-file", str(faults), "--seconds", "30"],
            name="probe",
        )
        probe.wait_for_line("MATCHED", timeout=30)
        ecu = procs.spawn_python(
            src / "examples" / "ecu_example.py",
            *["--interface", "remote", "--channel", hub.url, "--dbc", dbc],
            *["--profile", PROFILE, "--diag-addresses", "0x00,0x03"],
            name="ecu",
        )
        ecu.wait_for_line("READY", timeout=15)
        faults.write_text(FAULTS)
        ecu.wait_for_line(lambda ln: '"kind": "dm1"' in ln and '"via": "bam"' in ln, timeout=5)
        faults.write_text("")  # the faults end: DM1 "no fault" after the 1 s off debounce
        ecu.wait_for_line("DONE", timeout=20)
        assert ecu.wait(10) == 0
        probe.stop()

    lines = [json.loads(ln) for ln in ecu.lines if ln.startswith("{")]
    dm1 = [x for x in lines if x["kind"] == "dm1"]
    bam = [x for x in dm1 if x["source"] == 0x03 and x["via"] == "bam"]
    # EDC coil A open (520192 FMI 5) and pressure A not available (520195 FMI 12), OC 1 each
    assert bam and sorted(bam[0]["dtcs"]) == [[520192, 5, 1], [520195, 12, 1]], dm1
    assert bam[0]["lamps"] == {"MIL": 0, "RSL": 1, "AWL": 1, "PL": 0}
    eng = [x for x in dm1 if x["source"] == 0x00 and x["dtcs"]]
    assert eng and eng[0]["dtcs"] == [[190, 12, 1]] and eng[0]["via"] == "single"
    t_clear = max(x["t"] for x in dm1 if x["source"] == 0x03 and not x["dtcs"])
    assert t_clear > bam[0]["t"]  # the no-fault DM1 after the faults
    dm2 = [x for x in lines if x["kind"] == "dm2" and x["source"] == 0x03]
    assert len(dm2) == 2, lines
    assert dm2[0]["via"] == "rts/cts" and sorted(dm2[0]["dtcs"]) == [
        [520192, 5, 1],
        [520195, 12, 1],
    ]
    assert dm2[0]["t"] > t_clear
    acks = [x for x in lines if x["kind"] == "ack"]
    assert {(a["source"], a["control"], a["pgn"]) for a in acks} == {(0, 0, 65235), (3, 0, 65235)}
    assert dm2[1]["dtcs"] == [] and dm2[1]["via"] == "single" and dm2[1]["t"] > acks[0]["t"]
    eng2 = [x for x in lines if x["kind"] == "dm2" and x["source"] == 0x00]
    assert eng2[0]["dtcs"] == [[190, 12, 1]] and eng2[1]["dtcs"] == []

    # the dtc topic: one status per CA, stamped with the probe's machine time (from 1000 s)
    dtc = [json.loads(ln[4:]) for ln in probe.lines if ln.startswith("DTC ")]
    both = {"SPN 520192 FMI 5": "OC 1 active", "SPN 520195 FMI 12": "OC 1 active"}
    active = [d for d in dtc if both.items() <= d["status"]["transmission"]["values"].items()]
    assert active, dtc[-3:]
    first = active[0]
    assert first["status"]["transmission"]["hardware_id"] == "0x03"
    assert first["status"]["transmission"]["level"] == 2  # red stop lamp
    assert first["status"]["transmission"]["values"]["lamps"] == "RSL AWL"
    assert first["status"]["engine"]["values"]["SPN 190 FMI 12"] == "OC 1 active"
    assert first["stamp_ns"] >= 1000 * 10**9 and first["stamp_ns"] % (20 * 10**6) == 0
    assert any(
        d["status"]["transmission"]["values"].get("SPN 520192 FMI 5") == "OC 1 previously active"
        for d in dtc
    )
