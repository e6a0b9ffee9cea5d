"""can_bridge_node under a CAN flood (benchmarks/bench_flood.py, shortened): 10,000 frames/s of
junk and foreign traffic for 3 s on the hub while an ECU commands. The bridge must keep its
receive backlog bounded and visible (counters, a WARN while dropping), and the ECU's command
must be in control again within 0.5 s of the flood's end."""

from __future__ import annotations

import json

from helpers.procs import ProcessGroup
from helpers.workspace import Workspace


def test_ecu_back_in_control_after_a_flood(workspace: Workspace, procs: ProcessGroup) -> None:
    bench = workspace.repo / "src" / "mwm_can_bridge" / "benchmarks" / "bench_flood.py"
    proc = procs.spawn_python(bench, "--seconds", "3", "--rate", "10000", "--json", name="flood")
    assert proc.wait(90) == 0, proc.output
    line = next(ln for ln in proc.lines if ln.startswith("RESULT "))
    r = json.loads(line[len("RESULT ") :])
    assert r["flood_rate"] > 9000, r  # the flood did happen at about 10,000 frames/s
    assert r["flood_frames"] > 27000, r
    assert r["recover_s"] is not None and r["recover_s"] <= 0.5, r
    q = r["receive queue"]
    assert int(q["rx_queue_depth_max"]) <= int(q["rx_queue_size"]) == 256
    assert int(q["rx_dropped_backlog"]) > 0  # older frames of the same ID dropped under load
    assert r["queue_warn_during_flood"], r  # overload was reported while it lasted
    errs = r["rx errors"]
    # every flood frame was counted somewhere: half unknown PGNs, the foreign ones either
    # counted as wrong_source / unhandled or dropped as superseded by a newer one
    assert int(errs["rx_error.unknown_pgn"]) > 0.3 * r["flood_frames"], r
    assert int(errs["rx_error.wrong_source"]) > 0, r
    # "after" starts when the hub has relayed the flood's last frame (a real bus has no such
    # backlog); it lags the flooder's end by 0.5-0.7 s here, by seconds on a slower machine
    assert r["hub_drained_s"] is not None, r
    before, after = r["before_delivered"], r["after_delivered"]
    assert before[1] > 100 and after[1] > 250, r
    assert after[0] >= 0.8 * after[1], r  # the ECU drives again after the flood
