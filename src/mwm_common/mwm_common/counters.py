"""Counting messages lost before they reached a callback (plain Python, no ROS import).

DDS keeps at most ``depth`` samples per subscription (KEEP_LAST); under a flood it drops the
oldest without telling anyone. Every DDS sample carries its publisher's sequence number, which
rclpy hands to a two-argument callback (``MessageInfo['publication_sequence_number']``); a gap in
it is a message lost on the way (in a queue or in transport).

MessageInfo does not name the publisher, so with several publishers on one topic the numbers of
their streams interleave. `SequenceGaps` follows each stream as the one whose last number is the
closest below the new one (a new stream while fewer streams are known than the topic has
publishers); the total it counts is exact for one publisher and an estimate for several.
"""

from __future__ import annotations


class SequenceGaps:
    """Counts received and lost messages from publication sequence numbers."""

    def __init__(self, max_streams: int = 16) -> None:
        self.received = 0
        self.lost = 0
        self._last: list[int] = []  # last sequence number of each publisher stream seen
        self._max_streams = max_streams

    def add(self, seq: int | None, publishers: int = 1) -> int:
        """Book one received message with sequence number ``seq`` (``publishers``: how many
        publishers the topic has now); return how many were lost just before it (0 when ``seq``
        is unknown)."""
        self.received += 1
        if seq is None or seq <= 0:
            return 0
        below = [i for i, last in enumerate(self._last) if last < seq]
        fewer_streams = len(self._last) < publishers
        if fewer_streams and not any(self._last[i] == seq - 1 for i in below):
            below = []  # the first message of a publisher not seen yet
        if not below:  # a new publisher (or one that restarted its numbering)
            self._last.append(seq)
            if len(self._last) > self._max_streams:
                self._last.pop(0)
            return 0
        i = max(below, key=lambda k: self._last[k])
        gap = seq - self._last[i] - 1
        self._last[i] = seq
        self.lost += gap
        return gap
