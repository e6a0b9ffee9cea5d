"""recorder_node under a crash, a clean stop and a flood (real DDS, real processes).

- SIGKILL at several moments after 2 s: the folder left behind opens in ``mwm-analyze`` (exit 0,
  a warning that it was not closed) and holds every machine_state published up to at most 1 s
  before the kill, without a gap; ``mwm-analyze --repair`` makes it readable for rosbags and
  the mcap library.
- SIGTERM / SIGINT: exit 0, no traceback, a closed recording every reader opens.
- a flood with a depth-10 publisher: the messages DDS dropped before the recorder are counted
  (received + lost == published), reported in its diagnostics (WARN) and by mwm-analyze.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.procs import ManagedProcess, ProcessGroup
from helpers.workspace import Workspace

from mwm_bringup.bagcheck import open_recording
from mwm_bringup.bagio import typestore

pytestmark = pytest.mark.ros_graph

PUBLISHER = Path(__file__).resolve().parents[1] / "src/mwm_bringup/test/rec_publisher.py"
NS = "/rec"
TICK = 0.01


def _recorder(procs: ProcessGroup, ws: Workspace, out: Path, *extra: str) -> ManagedProcess:
    exe = ws.executable("mwm_bringup", "recorder_node")
    args = [str(exe), "--ros-args", "-r", f"__ns:={NS}", "-p", f"output:={out}", *extra]
    proc = procs.spawn(args, name=f"recorder {out.name}")
    proc.wait_for_line("recorder_node ready", timeout=30)
    return proc


def _analyze(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mwm_bringup.analysis", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def _states(bag: Path) -> list[tuple[float, float]]:
    """(sim_time, publication wall time) of every machine_state in the recording."""
    rec = open_recording(bag)
    ts = typestore()
    out = []
    for topic, _t, raw in rec.messages:
        if topic.endswith("/machine_state"):
            m = ts.deserialize_cdr(raw, rec.types[topic])
            out.append((m.sim_time, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
    return out


@pytest.mark.timeout(240)
def test_sigkill_loses_at_most_the_last_second(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path
) -> None:
    pub = procs.spawn_python(PUBLISHER, "--ns", NS)
    # kill moments after the first state reached the recorder: early, within a chunk, late
    for i, after in enumerate((2.05, 2.93, 4.61)):
        bag = tmp_path / f"bag{i}"
        rec = _recorder(procs, workspace, bag)
        if i == 0:
            pub.wait_for_line("MATCHED", timeout=30)
        rec.wait_for_line(f"first message on {NS}/machine_state", timeout=30)
        t_first = time.time()
        time.sleep(after)  # the moment of the crash is the point of this test
        os.killpg(rec.pid, signal.SIGKILL)
        t_kill = time.time()
        assert rec.wait(10) == -signal.SIGKILL
        # mwm-analyze opens what the crash left, says it was not closed, exit 0
        res = _analyze(str(bag), "--no-plots", "--json")
        assert res.returncode == 0, res.stderr
        assert "was not closed" in res.stderr and "Traceback" not in res.stderr
        summary = json.loads(res.stdout)
        states = _states(bag)
        sim = [s for s, _w in states]
        wall = [w for _s, w in states]
        # no gap: consecutive states from the first to the last recorded
        assert all(round((b - a) / TICK) == 1 for a, b in zip(sim, sim[1:], strict=False))
        assert summary["state_messages"] == len(states) and summary["state_gaps"] == 0
        # from the first state it received ...
        assert wall[0] < t_first
        # ... to at most 1 s before the kill (what was published later is lost)
        assert wall[-1] >= t_kill - 1.0, f"kill at +{after} s: lost {t_kill - wall[-1]:.2f} s"
        print(
            f"SIGKILL {after:.2f} s after the first state: {len(states)} states recorded, "
            f"the last published {t_kill - wall[-1]:.3f} s before the kill"
        )
        # fuel follows the states: sim_time k * 0.01, fuel k * 1e-6 m3
        assert summary["fuel_l"] == pytest.approx((sim[-1] - sim[0]) * 1e-4 * 1e3, rel=1e-9)
        # --repair: stock readers open it, with the same states
        rep = _analyze("--repair", str(bag))
        assert rep.returncode == 0 and "repaired: recovered" in rep.stdout, rep.stderr
        from rosbags.highlevel import AnyReader

        with AnyReader([bag], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if c.topic == f"{NS}/machine_state"]
            n = sum(1 for _ in reader.messages(connections=conns))
        assert n == len(states)
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory

        with open(bag / f"{bag.name}_0.mcap", "rb") as f:
            r = make_reader(f, decoder_factories=[DecoderFactory()])
            last = None
            for _s, _c, _m, decoded in r.iter_decoded_messages(topics=[f"{NS}/machine_state"]):
                last = decoded
        assert last is not None and last.sim_time == pytest.approx(sim[-1])
        after_repair = _analyze(str(bag), "--no-plots", "--json")
        assert after_repair.returncode == 0, after_repair.stderr
        assert json.loads(after_repair.stdout)["state_messages"] == len(states)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_clean_stop_closes_the_recording(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path, sig: int
) -> None:
    pub = procs.spawn_python(PUBLISHER, "--ns", NS)
    bag = tmp_path / "bag"
    rec = _recorder(procs, workspace, bag)
    pub.wait_for_line("MATCHED", timeout=30)
    time.sleep(1.5)  # record something
    os.killpg(rec.pid, sig)
    assert rec.wait(20) == 0
    out = rec.output
    assert "Traceback" not in out and "RCLError" not in out, out
    r = open_recording(bag)
    assert r.closed and r.state == "closed" and not r.damage and not r.tail
    counts = json.loads((bag / "record_counts.json").read_text())
    assert counts[f"{NS}/machine_state"] == r.counts()[f"{NS}/machine_state"] > 100
    res = _analyze(str(bag), "--no-plots")
    assert res.returncode == 0 and res.stderr == "", res.stderr
    from rosbags.highlevel import AnyReader

    with AnyReader([bag], default_typestore=typestore()) as reader:
        assert sum(c.msgcount for c in reader.connections) == len(r.messages)
    from mcap.reader import make_reader

    with open(bag / "bag_0.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(r.messages)


@pytest.mark.timeout(120)
def test_flood_losses_are_counted_and_reported(
    procs: ProcessGroup, workspace: Workspace, tmp_path: Path
) -> None:
    bag = tmp_path / "bag"
    rec = _recorder(procs, workspace, bag, "-p", "topics:=[machine_state, diagnostics]")
    probe = procs.spawn_python(
        workspace.repo / "src/mwm_bringup/test/rec_diag_probe.py", "--ns", NS, name="probe"
    )
    probe.wait_for_line("MATCHED", timeout=30)
    pub = procs.spawn_python(PUBLISHER, "--ns", NS, "--flood", "20000")
    line = pub.wait_for_line("FLOODED", timeout=60)
    published = int(line.split()[1])
    warn = probe.wait_for_line(lambda s: s.startswith("DIAG 1 "), timeout=30)
    assert int(json.loads(warn.split(" ", 2)[2])["machine_state_lost"]) > 0

    def drained(line: str) -> bool:  # the recorder has taken in (or lost) all of them
        if not line.startswith("DIAG "):
            return False
        v = json.loads(line.split(" ", 2)[2])
        return int(v["machine_state_received"]) + int(v["machine_state_lost"]) >= published

    probe.wait_for_line(drained, timeout=60)
    os.killpg(rec.pid, signal.SIGINT)
    assert rec.wait(20) == 0
    r = open_recording(bag)
    received, lost = r.recorder[f"{NS}/machine_state"]
    assert lost > 0 and received == r.counts()[f"{NS}/machine_state"]
    assert received + lost == published
    res = _analyze(str(bag), "--no-plots")
    # analysed, and judged: a recording that lost states is degraded (exit 3, health.py)
    assert res.returncode == 3, res.stderr
    assert f"recorded {received} of {published} states; {lost} lost before the recorder" in (
        res.stdout
    )
    assert "lost before the recorder" in res.stderr
    assert "health DEGRADED" in res.stdout + res.stderr
