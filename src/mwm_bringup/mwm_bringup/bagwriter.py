"""A rosbag2 (MCAP) writer that survives a crash of its process; plain Python, no ROS import.

``ros2 bag record`` and the ``rosbags`` writer keep up to 1 MiB of messages in memory per chunk
and write ``metadata.yaml`` only when they close, so a killed recorder leaves a folder that no
reader opens and loses up to everything. `BagWriter` instead:

- closes the MCAP chunk in progress (zstd, with its CRC-32) at the latest ``flush_period_s``
  after its first message and hands it to the operating system (``flush``; no fsync: a killed
  process loses nothing the kernel has, a power cut may), so a SIGKILL loses at most the last
  ``flush_period_s`` of messages, plus the incomplete chunk being written at that instant;
- writes ``metadata.yaml`` when it opens and rewrites it atomically (temporary file + rename)
  after every chunk, with the message counts of what is on disk so far and
  ``custom_data.mwm_recording: open``; `close` writes the MCAP summary and footer and the final
  metadata (``mwm_recording: closed``).

A recording left open by a crash has no MCAP summary and footer: `mwm_bringup.bagcheck` reads
it chunk by chunk and ``mwm-analyze --repair`` rewrites it for every other reader.
``custom_data`` also carries what the owner books with `set_custom` (the recorder: messages
received and lost before it, per topic).

The file layout is rosbag2's: ``<bag>/<bag>_0.mcap``, profile ``ros2``, ``ros2msg`` schemas with
the full message definitions, ``cdr`` channels with ``offered_qos_profiles`` metadata.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable
from datetime import UTC, datetime
from io import StringIO
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer
from ruamel.yaml import YAML

PROFILE = "ros2"
LIBRARY = "mwm-hil recorder (mwm_bringup.bagwriter)"
ROSBAG2_VERSION = 9  # Jazzy's metadata version
STARTED_KEY = "mwm_started_utc"  # custom_data key: ISO 8601 wall time the writer started
STATE_KEY = "mwm_recording"  # custom_data key: open | closed | repaired


def dump_yaml(data: Any) -> str:
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    out = StringIO()
    yaml.dump(data, out)
    return out.getvalue()


def write_atomic(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` so that a reader (or a crash) sees the old or the new file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, "utf8")
    os.replace(tmp, path)


def metadata_dict(
    file_name: str,
    topics: list[tuple[str, str, str]],
    counts: list[int],
    start_ns: int,
    end_ns: int,
    custom: dict[str, str],
) -> dict[str, Any]:
    """rosbag2's metadata.yaml (version 9) for one MCAP file. ``topics``: (name, type, RIHS01
    hash) in channel-id order; ``counts``: messages per topic; ``end_ns``: last log time."""
    total = sum(counts)
    start = start_ns if total else 0
    duration = max(0, end_ns - start_ns) if total else 0
    return {
        "rosbag2_bagfile_information": {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [file_name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name,
                        "type": msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [],
                        "type_description_hash": digest,
                    },
                    "message_count": n,
                }
                for (name, msgtype, digest), n in zip(topics, counts, strict=True)
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": dict(custom),
            "ros_distro": "jazzy",
        }
    }


class BagWriter:
    """Crash-safe rosbag2 folder writer: `add_topic`, `start`, `write`..., `tick`, `close`."""

    def __init__(
        self,
        path: str | Path,
        typestore: Any,
        flush_period_s: float = 0.5,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists; a recording needs a new folder")
        self.ts = typestore
        self.flush_period_s = float(flush_period_s)
        self.clock = clock
        self.path.mkdir(parents=True)
        self.file_name = f"{self.path.name}_0.mcap"
        self.mcap_path = self.path / self.file_name
        self._stream = open(self.mcap_path, "xb")  # noqa: SIM115 - closed in close()
        self._mcap = Writer(self._stream, compression=CompressionType.ZSTD, enable_crcs=True)
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._stream.flush()
        self._schemas: dict[str, int] = {}
        self.topics: list[tuple[str, str, str]] = []  # (name, type, hash) by channel id - 1
        self.custom: dict[str, str] = {
            STATE_KEY: "open",
            "mwm_flush_period_s": f"{self.flush_period_s:g}",
            "mwm_writer_pid": str(os.getpid()),  # --repair refuses a recording still written
            "mwm_writer_host": socket.gethostname(),
            # wall-clock start (the log times are machine time in a lockstep run): the date
            # in mwm-analyze's figure titles
            STARTED_KEY: datetime.now(UTC).isoformat(timespec="seconds"),
        }
        self.written: list[int] = []  # messages on disk per channel (closed chunks)
        self._pending: list[int] = []  # messages in the chunk in progress per channel
        self._pending_n = 0
        self._pending_since = 0.0
        self._start_ns: int | None = None
        self._end_ns = 0
        self._pending_start_ns: int | None = None
        self._pending_end_ns = 0
        self.chunks = 0
        self.last_flush = self.clock()
        self.closed = False

    def add_topic(self, topic: str, msgtype: str) -> int:
        """Register a topic (before `start`); returns its channel id for `write`."""
        if msgtype not in self._schemas:
            msgdef, _ = self.ts.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._mcap.register_schema(msgtype, "ros2msg", msgdef.encode())
        digest = self.ts.hash_rihs01(msgtype)
        cid = self._mcap.register_channel(
            topic,
            "cdr",
            self._schemas[msgtype],
            {"offered_qos_profiles": "[]", "topic_type_hash": digest},
        )
        self.topics.append((topic, msgtype, digest))
        self.written.append(0)
        self._pending.append(0)
        assert cid == len(self.topics)
        return cid

    def start(self) -> None:
        """All topics are registered: write the first metadata.yaml."""
        self._write_metadata()

    def set_custom(self, values: dict[str, str]) -> None:
        """Extra ``custom_data`` for metadata.yaml (written with the next chunk)."""
        self.custom.update({str(k): str(v) for k, v in values.items()})

    def write(self, cid: int, log_time_ns: int, data: bytes, sequence: int = 0) -> None:
        """Add one serialised (CDR) message; closes the chunk when it is flush_period_s old."""
        now = self.clock()
        if self._pending_n == 0:
            self._pending_since = now
        self._mcap.add_message(cid, log_time_ns, bytes(data), log_time_ns, sequence)
        self._pending[cid - 1] += 1
        self._pending_n += 1
        if self._pending_start_ns is None or log_time_ns < self._pending_start_ns:
            self._pending_start_ns = log_time_ns
        self._pending_end_ns = max(self._pending_end_ns, log_time_ns)
        if now - self._pending_since >= self.flush_period_s:
            self.flush()

    def tick(self) -> None:
        """Call periodically (at least every flush_period_s / 2): closes a chunk that is due
        when no further message arrives."""
        if self._pending_n and self.clock() - self._pending_since >= self.flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the chunk in progress, hand it to the OS and rewrite metadata.yaml."""
        if self.closed:
            return
        if self._pending_n:
            self._mcap.flush()  # finishes the chunk and flushes the stream
            self.chunks += 1
            for i, n in enumerate(self._pending):
                self.written[i] += n
                self._pending[i] = 0
            self._pending_n = 0
            assert self._pending_start_ns is not None
            if self._start_ns is None or self._pending_start_ns < self._start_ns:
                self._start_ns = self._pending_start_ns
            self._end_ns = max(self._end_ns, self._pending_end_ns)
            self._pending_start_ns = None
            self._pending_end_ns = 0
        else:
            self._stream.flush()
        self._write_metadata()
        self.last_flush = self.clock()

    def close(self) -> None:
        """Finish the MCAP (summary, footer) and write the final metadata.yaml."""
        if self.closed:
            return
        self.flush()
        self.custom[STATE_KEY] = "closed"
        self._mcap.add_metadata("mwm_recorder", dict(self.custom))
        self._mcap.finish()
        self._stream.close()
        self.closed = True
        self._write_metadata()

    @property
    def bytes_written(self) -> int:
        return self._stream.tell() if not self.closed else self.mcap_path.stat().st_size

    def _write_metadata(self) -> None:
        meta = metadata_dict(
            self.file_name,
            self.topics,
            self.written,
            self._start_ns or 0,
            self._end_ns,
            self.custom,
        )
        write_atomic(self.path / "metadata.yaml", dump_yaml(meta))
