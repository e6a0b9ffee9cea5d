#!/usr/bin/env python3
"""Soak test of the recording: the live graph in real time with recorder_node for --seconds
(default 600), then a check that no machine_state was lost.

    source ros2_ws/install/setup.bash
    python src/mwm_bringup/benchmarks/soak_record.py [--seconds 600] [--out DIR]

The plant counts the states it publishes (diagnostics: states_published). For the last plant
diagnostics message in the recording, the recorded machine_state messages stamped before it
must be exactly that many. Prints the counts, the overruns, the message rates and the
recorder's own figures (messages lost before its callbacks, chunks, file size, damage).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from mwm_bringup.bagcheck import open_recording
from mwm_bringup.bagio import typestore
from mwm_bringup.graph import GraphConfig
from mwm_bringup.run import run_graph
from mwm_common.lockstep import ns_of


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--out", default="")
    ap.add_argument("--domain", type=int, default=96)
    a = ap.parse_args()
    os.environ["ROS_DOMAIN_ID"] = str(a.domain)
    out = Path(a.out or tempfile.mkdtemp(prefix="mwm-soak-"))
    bag = out / "bag"
    cfg = GraphConfig(scenario="", lockstep=False, record=str(bag), namespace="/soak")
    code = run_graph(cfg, duration=a.seconds, log_dir=out / "logs", quiet=True)
    if code != 0:
        print(f"soak: graph failed ({code}); logs in {out / 'logs'}", file=sys.stderr)
        return 1
    states: list[int] = []
    diags: list[tuple[int, dict[str, str]]] = []
    counts: dict[str, int] = {}
    rec = open_recording(bag)
    ts = typestore()
    for topic, _t, raw in rec.messages:
        counts[topic] = counts.get(topic, 0) + 1
        if not topic.endswith(("/machine_state", "/diagnostics")):
            continue
        msg = ts.deserialize_cdr(raw, rec.types[topic])
        if topic.endswith("/machine_state"):
            states.append(ns_of(msg.header.stamp))
        elif topic.endswith("/diagnostics"):
            for st in msg.status:
                if "plant" in st.name:
                    diags.append((ns_of(msg.header.stamp), {kv.key: kv.value for kv in st.values}))
    t_d, last = diags[-1]
    published = int(last["states_published"])
    recorded = sum(1 for s in states if s <= t_d)
    wall = (states[-1] - states[0]) * 1e-9
    print(f"soak: {a.seconds:.0f} s real time, recording in {bag}")
    for k, v in sorted(counts.items()):
        print(f"  {k:32s} {v:8d} messages  {v / wall:7.1f} /s")
    print(
        f"  plant: {published} states published up to its last diagnostics, "
        f"{recorded} recorded -> {published - recorded} lost"
    )
    print(
        f"  plant: {last['overruns']} overruns, tick period p50/p99/max "
        f"{last['tick_period_p50_ms']}/{last['tick_period_p99_ms']}/"
        f"{last['tick_period_max_ms']} ms (last minute)"
    )
    lost_rec = {t: lost for t, (_n, lost) in rec.recorder.items()}
    size = sum(f.stat().st_size for f in rec.files)
    print(
        f"  recorder: {rec.chunks} chunks, {size / 1e6:.1f} MB, closed {rec.closed}, "
        f"damage {len(rec.damage)}; lost before its callbacks: {lost_rec}"
    )
    ok = recorded == published and not rec.damage and not any(lost_rec.values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
