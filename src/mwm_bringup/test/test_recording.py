"""The crash-safe writer and the damage-aware reader of recordings, without a ROS graph.

A recording of 1,653 machine states (k = 0..1652: sim_time k * 10 ms, fuel_used k * 1e-6 m3,
so 1.652 l in all) and as many /clock messages is written with `BagWriter` on a fake clock (one
chunk per 0.5 s = 50 states), then damaged in the ways a disk, a copy or a crash damage it.
`mwm-analyze` must say what was lost in one line with exit 2 (or analyse the rest with
--partial), never give a traceback, and never give a figure from a part as if it were whole.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from mwm_bringup.analysis import main as analyze
from mwm_bringup.bagcheck import open_recording
from mwm_bringup.bagio import typestore
from mwm_bringup.bagwriter import BagWriter
from mwm_interfaces.msg import MachineState

N = 1653
TICK_NS = 10_000_000
STATE = "/m/machine_state"


def record(path: Path, n: int = N, close: bool = True) -> BagWriter:
    """n states and clocks at 100 Hz of a fake clock that advances with them."""
    now = [0.0]
    w = BagWriter(path, typestore(), flush_period_s=0.5, clock=lambda: now[0])
    c_state = w.add_topic(STATE, "mwm_interfaces/msg/MachineState")
    c_clock = w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    w.start()
    for k in range(n):
        now[0] = k * 0.01
        t = k * TICK_NS
        m = MachineState()
        m.sim_time = k * 0.01
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
        m.fuel_used = k * 1e-6
        m.distance = k * 0.01
        m.velocity = 1.0
        m.gear = 1
        c = Clock()
        c.clock = m.header.stamp
        w.write(c_clock, t, serialize_message(c))
        w.write(c_state, t, serialize_message(m))
    if close:
        w.close()
    return w


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = analyze([*args, "--no-plots"])
    out, err = capsys.readouterr()
    return code, out, err


def mcap_of(bag: Path) -> Path:
    return bag / f"{bag.name}_0.mcap"


def test_whole_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "b"
    record(bag)
    code, out, err = run(capsys, str(bag), "--json")
    assert code == 0 and err == ""
    s = json.loads(out)
    assert s["state_messages"] == N and s["state_gaps"] == 0
    assert s["fuel_l"] == pytest.approx((N - 1) * 1e-6 * 1e3)
    assert s["recording"]["closed"] and s["recording"]["damage"] == ""
    # the MCAP file itself is accepted, with the same result
    code, out2, _ = run(capsys, str(mcap_of(bag)), "--json")
    assert code == 0 and json.loads(out2)["fuel_l"] == s["fuel_l"]
    # 0.5 s chunks: 1653 states at 10 ms make 34 chunks, each with its CRC
    rec = open_recording(bag)
    assert rec.chunks == 34 and len(rec.messages) == 2 * N


def test_4kib_overwritten_is_damage(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "b"
    record(bag)
    f = mcap_of(bag)
    data = bytearray(f.read_bytes())
    mid = len(data) // 2
    data[mid : mid + 4096] = random.Random(11).randbytes(4096)
    f.write_bytes(bytes(data))
    code, out, err = run(capsys, str(bag))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    # 4 KiB of the ~120 KiB file hit two 50-state chunks: 100 states and 100 clocks lost
    assert "is damaged: lost 200 messages (clock 100, machine_state 100)" in lines[0]
    assert "--partial" in lines[0]
    # the time span named is the two chunks' (each 0.5 s)
    rec = open_recording(bag)
    (loss,) = rec.damage
    assert loss.t1_ns - loss.t0_ns == pytest.approx(0.99e9, abs=0.011e9)
    # --partial: a warning, then the analysis of what is whole: no gap hidden
    code, out, err = run(capsys, str(bag), "--partial", "--json")
    assert "warning" in err and "is damaged" in err
    s = json.loads(out)
    assert s["state_messages"] == N - 100 and s["state_gaps"] == 1
    # one gap, but 100 states missing: more than 0.5 % of the recorded, so the run is degraded
    assert s["states_missing"] == 100 and code == 3
    assert any(r.startswith("states missing 100 > ") for r in s["health"]["reasons"]), s["health"]
    assert s["recording"]["damage"].startswith("200 messages")


def test_truncated_is_damage(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "b"
    record(bag)
    f = mcap_of(bag)
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    code, out, err = run(capsys, str(bag))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    rec = open_recording(bag)
    got = rec.counts()[STATE]
    assert 0 < got < N
    # every state the metadata lists but the file no longer holds is named, with the end time
    assert f"machine_state {N - got}" in err and "truncated" in err
    assert f"-{(N - 1) * 0.01:.2f} s" in err


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"", "the file is empty (0 bytes)"), (b"hello world\n", "not an MCAP file")],
)
def test_empty_and_not_mcap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes, message: str
) -> None:
    bag = tmp_path / "b"
    record(bag, n=10)
    mcap_of(bag).write_bytes(content)
    for target in (bag, mcap_of(bag)):
        code, out, err = run(capsys, str(target))
        assert code == 2 and out == "" and message in err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_missing_and_not_a_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, str(tmp_path / "nothing"))
    assert code == 2 and "no such file or folder" in err
    (tmp_path / "empty").mkdir()
    code, _, err = run(capsys, str(tmp_path / "empty"))
    assert code == 2 and "not a rosbag2 folder" in err
    bag = tmp_path / "b"
    record(bag, n=10)
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    code, _, err = run(capsys, str(bag))
    assert code == 2 and "metadata.yaml: not valid YAML" in err and "Traceback" not in err


def test_crash_left_open_then_repair(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """What a SIGKILL leaves: no summary, no footer, the chunk in progress never written, and
    a half-written chunk at the end of the file."""
    bag = tmp_path / "b"
    w = record(bag, close=False)
    w._stream.flush()  # noqa: SLF001 - what the OS has at the kill
    f = mcap_of(bag)
    whole = f.read_bytes()
    with open(f, "ab") as out:  # half of a chunk record being written at the kill
        out.write(b"\x06" + (5000).to_bytes(8, "little") + bytes(1234))
    meta = (bag / "metadata.yaml").read_text()
    assert "mwm_recording: open" in meta
    # 1653 states: 33 chunks written, each closed by the /clock written 0.5 s after its first
    # message (50 states, 50 clocks, the first chunk one clock more); the last 3 states were
    # in the chunk in progress
    code, out, err = run(capsys, str(bag), "--json")
    assert code == 0 and "was not closed" in err and "Traceback" not in err
    assert json.loads(out)["state_messages"] == 33 * 50
    # other readers refuse it ...
    from rosbags.highlevel import AnyReader, AnyReaderError

    with (
        pytest.raises(AnyReaderError, match="File end magic is invalid"),
        AnyReader([bag], default_typestore=typestore()),
    ):
        pass
    # --repair refuses while its writer (here: this process) still writes it ...
    code, out, err = run(capsys, "--repair", str(bag))
    assert code == 2 and "still being written" in err
    # ... and repairs it when that has stopped; the original is kept
    old = (bag / "metadata.yaml").stat().st_mtime - 10
    os.utime(bag / "metadata.yaml", (old, old))
    code, out, err = run(capsys, "--repair", str(bag))
    assert code == 0 and "repaired: recovered 3301 messages" in out
    assert "an incomplete chunk" in out
    assert (bag / f"{f.name}.orig").read_bytes()[: len(whole)] == whole
    with AnyReader([bag], default_typestore=typestore()) as reader:
        n = {c.topic: c.msgcount for c in reader.connections}
        assert n == {STATE: 1650, "/clock": 1651}
        assert sum(1 for _ in reader.messages()) == 3301
    code, out, err = run(capsys, str(bag), "--json")
    assert code == 0 and json.loads(out)["state_messages"] == 1650
    assert "repaired after a crash" in err


def test_metadata_is_kept_current(tmp_path: Path) -> None:
    """metadata.yaml lists what is on disk after every chunk, so a crash leaves it current."""
    bag = tmp_path / "b"
    w = record(bag, n=120, close=False)  # 2 chunks written (100 states, 101 clocks)
    rec = open_recording(bag)
    assert rec.expected == {STATE: 100, "/clock": 101} and rec.state == "open"
    w.close()
    rec = open_recording(bag)
    assert rec.expected == {STATE: 120, "/clock": 120} and rec.state == "closed"


def test_console_entry_no_traceback(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    record(bag, n=10)
    mcap_of(bag).write_bytes(b"")
    res = subprocess.run(
        [sys.executable, "-m", "mwm_bringup.analysis", str(bag)],
        capture_output=True,
        text=True,
        env=os.environ,
        timeout=60,
    )
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def test_random_damage_is_never_read_as_whole(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """60 random overwrites (1 B to 8 KiB anywhere) and truncations: mwm-analyze either reads
    every state (the bytes hit held no message: an index, the summary) or says in one line
    what was lost, exit 2; with --partial the states it shows are exactly those that
    survived. Never a traceback, never a partial figure passed off as whole."""
    src = tmp_path / "src"
    record(src)
    whole = mcap_of(src).read_bytes()
    meta = (src / "metadata.yaml").read_text()
    rng = random.Random(20261215)
    outcomes = {"whole": 0, "damaged": 0}
    for i in range(60):
        bag = tmp_path / f"b{i}"
        bag.mkdir()
        (bag / "metadata.yaml").write_text(meta.replace("src_0.mcap", f"b{i}_0.mcap"))
        data = bytearray(whole)
        if i % 4 == 3:
            data = data[: rng.randrange(9, len(data))]
        else:
            n = rng.randint(1, 8192)
            at = rng.randrange(0, len(data) - n)
            data[at : at + n] = rng.randbytes(n)
        mcap_of(bag).write_bytes(bytes(data))
        code, out, err = run(capsys, str(bag), "--json")
        assert "Traceback" not in err
        if code == 0:
            assert json.loads(out)["state_messages"] == N, err
            outcomes["whole"] += 1
            continue
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
        outcomes["damaged"] += 1
        if "is damaged" not in err:  # the header itself is gone: not an MCAP file any more
            assert "not an MCAP file" in err or "no machine_state" in err, err
            continue
        code, out, err = run(capsys, str(bag), "--json", "--partial")
        if code == 0:
            s = json.loads(out)
            rec = open_recording(bag)
            assert s["state_messages"] == rec.counts().get(STATE, 0) < N
    assert outcomes["damaged"] >= 30  # most hits destroy data


def test_sqlite_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ros2 bag record -s sqlite3` recordings still open (rosbags writes the same format)."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    bag = tmp_path / "b"
    ts = typestore()
    with Writer(bag, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection(STATE, "mwm_interfaces/msg/MachineState", typestore=ts)
        for k in range(300):
            m = MachineState()
            m.sim_time = k * 0.01
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * TICK_NS, 1_000_000_000)
            m.fuel_used = k * 1e-6
            w.write(c, k * TICK_NS, serialize_message(m))
    code, out, err = run(capsys, str(bag), "--json")
    assert code == 0 and err == ""
    s = json.loads(out)
    assert s["state_messages"] == 300 and s["fuel_l"] == pytest.approx(299e-3)
