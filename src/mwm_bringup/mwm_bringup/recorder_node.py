"""recorder_node: record the graph's topics into a rosbag2 folder (MCAP storage), crash-safe.

A stand-in for ``ros2 bag record`` where rosbag2 is not installed: it subscribes with
``raw=True`` (the serialised CDR bytes, as rosbag2 stores them) and writes them with
`mwm_bringup.bagwriter.BagWriter`: every chunk is closed and handed to the OS at most
``flush_period_s`` after its first message, and metadata.yaml is rewritten with it, so a killed
recorder loses at most that much (``mwm-analyze`` reads such a recording, ``mwm-analyze
--repair`` rewrites it for other readers). The folder (metadata.yaml + .mcap) is what
``ros2 bag info`` / ``play``, rosbags and the mcap library read. Reliable QoS with a deep queue;
messages lost before the callbacks anyway (DDS queues under a flood) are counted per topic from
the publication sequence numbers and reported in the diagnostics (WARN while any are lost) and
in the recording (metadata.yaml ``custom_data.mwm_received_lost``). SIGINT / SIGTERM close the
recording (summary, footer, final metadata.yaml); the counts per topic are also written to
``<output>/record_counts.json``.

Parameters (``mwm_bringup.recorder_params.SCHEMA``; ``--help`` lists them): output (folder to
create, must not exist), topics (relative names; default: the graph's), flush_period_s.
Publishes: diagnostics (1 Hz, steady clock).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from mwm_common.counters import SequenceGaps
from mwm_common.diagnostics import OK, WARN, LossReport, Status, topic_counts
from mwm_common.errors import UserError
from mwm_common.node_main import check_declared, counting, run_node
from mwm_common.ros_diagnostics import publish_diagnostics
from mwm_common.ros_messages import ros_type_class
from mwm_common.ros_params import declare

from .bagcheck import RECORDER_COUNTS_KEY
from .bagio import typestore
from .bagwriter import BagWriter
from .recorder_params import NODE_NAME, SCHEMA, TOPICS, help_text


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        values = declare(self, SCHEMA)
        check_declared(self)  # before the folder is created
        out = values["output"]
        if not out:
            raise UserError(
                "output: required: the rosbag2 folder to create (must not exist): "
                "add --ros-args -p output:=DIR"
            )
        self.path = Path(out)
        if self.path.exists():
            raise UserError(f"output: {out!r} exists; a recording needs a new folder")
        topics = values["topics"]
        if not topics:
            raise UserError(f"topics: a list of topic names from {sorted(TOPICS)}, got {topics!r}")
        unknown = [t for t in topics if t not in TOPICS]
        if unknown:
            raise UserError(f"topics: unknown {unknown}; known: {sorted(TOPICS)}")
        flush = values["flush_period_s"]
        self.get_logger().info(f"param output = {out!r}")
        self.get_logger().info(f"param topics = {topics!r}")
        self.get_logger().info(f"param flush_period_s = {flush!r}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.writer = BagWriter(self.path, typestore(), flush_period_s=flush)
        except OSError as exc:
            raise UserError(f"output: cannot create {out!r}: {exc.strerror}") from None
        self.closed = False
        self.counts: dict[str, int] = {}
        self.gaps: dict[str, SequenceGaps] = {}
        self._losses = LossReport()
        qos = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
        for rel in topics:
            msgtype = TOPICS[rel]
            sub = self.create_subscription(
                ros_type_class(msgtype), rel, lambda m: None, qos, raw=True
            )
            name = sub.topic_name
            cid = self.writer.add_topic(name, msgtype)
            self.counts[name] = 0
            self.gaps[name] = SequenceGaps()
            sub.callback = counting(
                self.gaps[name], self._writer_cb(cid, name), lambda s=sub: s.get_publisher_count()
            )
        self._book_counts()
        self.writer.start()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # wall-clock timers: chunks are written on time even when sim time stands still
        self.create_timer(flush / 4, self._tick, clock=steady)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.get_logger().info(f"recorder_node ready: recording {len(topics)} topics to {out}")

    def _writer_cb(self, cid: int, name: str) -> Any:
        def cb(raw: bytes) -> None:
            if self.closed:
                return
            t = self.get_clock().now().nanoseconds
            self.writer.write(cid, t, raw)
            self.counts[name] += 1
            if self.counts[name] == 1:
                self.get_logger().info(f"first message on {name}")

        return cb

    def _book_counts(self) -> None:
        self.writer.set_custom(
            {
                RECORDER_COUNTS_KEY: json.dumps(
                    {t: [g.received, g.lost] for t, g in self.gaps.items()}
                )
            }
        )

    def _tick(self) -> None:
        if not self.closed:
            self._book_counts()
            self.writer.tick()

    def _publish_diagnostics(self) -> None:
        if self.closed:
            return
        bases = {name: name.rsplit("/", 1)[-1] or name for name in self.gaps}
        values = topic_counts({bases[n]: g for n, g in self.gaps.items()}, sep="_")
        new_lost = {bases[n]: k for n, k in self._losses.since_last(self.gaps).items()}
        values["chunks_written"] = str(self.writer.chunks)
        values["bytes_written"] = str(self.writer.bytes_written)
        values["flush_period_s"] = f"{self.writer.flush_period_s:g}"
        values["last_flush_age_s"] = f"{time.monotonic() - self.writer.last_flush:.3f}"
        message = (
            "lost before the recorder in the last second: "
            + ", ".join(f"{k} {v}" for k, v in new_lost.items())
            if new_lost
            else "ok"
        )
        status = Status(
            f"{self.get_fully_qualified_name()}: recorder",
            WARN if new_lost else OK,
            message,
            values,
            hardware_id="mwm_bringup",
        )
        publish_diagnostics(self, self.pub_diag, [status])

    def close(self) -> None:
        """Finish the recording (MCAP summary and footer, final metadata.yaml)."""
        if self.closed:
            return
        self._book_counts()
        self.closed = True
        self.writer.close()
        (self.path / "record_counts.json").write_text(json.dumps(self.counts, indent=1))
        lost = {t: g.lost for t, g in self.gaps.items() if g.lost}
        # plain stderr: the ROS context may be shut down already (no /rosout)
        print(
            f"[recorder_node] recorded {self.counts}; lost before the recorder: {lost or 0}",
            file=sys.stderr,
            flush=True,
        )

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(NODE_NAME, RecorderNode, args, help_text=help_text)


if __name__ == "__main__":
    sys.exit(main())
