"""Reading a recording record by record, with what is damaged or missing; plain Python, no ROS.

`open_recording(path)` reads a rosbag2 folder (metadata.yaml + MCAP), a bare ``.mcap`` file or a
folder a crash left without metadata.yaml, and returns a `Recording`: the messages of every
chunk that is whole (its CRC-32 and its records check out), in log-time order, and what was
lost:

- ``damage``: data missing in the middle of the recording: a chunk whose CRC or structure fails,
  bytes that are no MCAP record (overwritten), fewer messages than the MCAP summary or
  metadata.yaml list, messages that do not decode. Each `Loss` names its byte range, its
  time span (log time) and, where the file tells, the messages per topic it held.
- ``tail``: the end of a recording that was not closed (its recorder was killed): no summary or
  footer, and the incomplete chunk being written at that instant.

A reader of stock tools (rosbags, the ``mcap`` library, ``ros2 bag``) refuses a file without its
footer and reads a damaged one as if whole; `repair` rewrites such a recording from what is
whole, as ``ros2 bag reindex`` does for metadata.yaml, so that they read it again.
"""

from __future__ import annotations

import json
import struct
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = (
    0x01,
    0x02,
    0x03,
    0x04,
    0x05,
    0x06,
)
OP_MSG_INDEX, OP_CHUNK_INDEX, OP_STATISTICS, OP_METADATA, OP_DATA_END = 0x07, 0x08, 0x0B, 0x0C, 0x0F
KNOWN_OPS = set(range(0x01, 0x10))
RECORDER_COUNTS_KEY = "mwm_received_lost"  # custom_data: {topic: [received, lost]} (JSON)


class RecordingError(Exception):
    """The input is no recording at all (missing, empty, not MCAP): one line, exit 2."""


class _Bad(Exception):
    """A record that does not parse."""


@dataclass
class Loss:
    """A part of the recording that is gone."""

    what: str  # why, e.g. "chunk CRC mismatch"
    offset: int  # byte range in the file
    length: int
    t0_ns: int | None = None  # log-time span, where known
    t1_ns: int | None = None
    counts: dict[str, int] = field(default_factory=dict)  # lost messages per topic, where known


@dataclass
class Recording:
    """What `open_recording` read."""

    path: Path
    files: list[Path]
    types: dict[str, str]  # topic -> message type
    messages: list[tuple[str, int, bytes]]  # (topic, log time [ns], CDR bytes), log-time order
    chunks: int = 0  # whole chunks read
    damage: list[Loss] = field(default_factory=list)
    tail: list[Loss] = field(default_factory=list)
    closed: bool = True  # every file has its summary and footer
    state: str = ""  # metadata.yaml custom_data mwm_recording: open | closed | repaired
    custom: dict[str, str] = field(default_factory=dict)
    expected: dict[str, int] = field(default_factory=dict)  # message counts the file/metadata list
    recorder: dict[str, tuple[int, int]] = field(default_factory=dict)  # topic: (received, lost)
    notes: list[str] = field(default_factory=list)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for topic, _t, _d in self.messages:
            out[topic] = out.get(topic, 0) + 1
        return out

    @property
    def start_ns(self) -> int:
        """The recording's first log time: of its first message, or of a loss before it."""
        known = [x.t0_ns for x in self.damage + self.tail if x.t0_ns is not None]
        if self.messages:
            known.append(self.messages[0][1])
        return min(known) if known else 0


# --------------------------------------------------------------------------- record parsing


def _u16(b: bytes, p: int) -> int:
    return int(struct.unpack_from("<H", b, p)[0])


def _u32(b: bytes, p: int) -> int:
    return int(struct.unpack_from("<I", b, p)[0])


def _u64(b: bytes, p: int) -> int:
    return int(struct.unpack_from("<Q", b, p)[0])


def _str(b: bytes, p: int) -> tuple[str, int]:
    n = _u32(b, p)
    if p + 4 + n > len(b):
        raise _Bad("string past the record end")
    return b[p + 4 : p + 4 + n].decode("utf8"), p + 4 + n


def _bytes(b: bytes, p: int) -> tuple[bytes, int]:
    n = _u32(b, p)
    if p + 4 + n > len(b):
        raise _Bad("bytes past the record end")
    return b[p + 4 : p + 4 + n], p + 4 + n


def _strmap(b: bytes, p: int) -> tuple[dict[str, str], int]:
    n = _u32(b, p)
    end = p + 4 + n
    if end > len(b):
        raise _Bad("map past the record end")
    out: dict[str, str] = {}
    q = p + 4
    while q < end:
        k, q = _str(b, q)
        v, q = _str(b, q)
        out[k] = v
    return out, end


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return bytes(zstandard.ZstdDecompressor().decompress(data, max_output_size=size))
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(data))
    raise _Bad(f"unknown chunk compression {compression!r}")


@dataclass
class _Chunk:
    t0: int
    t1: int
    schemas: dict[int, tuple[str, str]]  # id -> (name, encoding); data kept separately
    schema_data: dict[int, bytes]
    channels: dict[int, tuple[str, int, str, dict[str, str]]]  # id -> topic, schema, enc, meta
    messages: list[tuple[int, int, int, int, bytes]]  # (channel, seq, log, publish, data)


def _chunk_times(body: bytes) -> tuple[int, int]:
    return _u64(body, 0), _u64(body, 8)


def _parse_chunk(body: bytes) -> _Chunk:
    """A chunk record's content; _Bad when its size, compression, CRC or records fail."""
    try:
        t0, t1, usize, crc = struct.unpack_from("<QQQI", body, 0)
        compression, p = _str(body, 28)
        csize = _u64(body, p)
        p += 8
        if p + csize != len(body):
            raise _Bad("chunk data length does not match its record")
        try:
            raw = _decompress(body[p : p + csize], compression, usize)
        except _Bad:
            raise
        except Exception as exc:  # noqa: BLE001 - any decoder error is damage
            raise _Bad(f"chunk does not decompress ({type(exc).__name__})") from None
        if len(raw) != usize:
            raise _Bad("chunk size mismatch")
        if crc and zlib.crc32(raw) != crc:
            raise _Bad("chunk CRC mismatch")
        out = _Chunk(t0, t1, {}, {}, {}, [])
        _parse_records(raw, out)
        return out
    except struct.error:
        raise _Bad("chunk header past the record end") from None
    except UnicodeDecodeError:
        raise _Bad("chunk with invalid text") from None


def _parse_records(raw: bytes, out: _Chunk) -> None:
    q = 0
    while q < len(raw):
        if q + 9 > len(raw):
            raise _Bad("record past the chunk end")
        op = raw[q]
        n = _u64(raw, q + 1)
        body = raw[q + 9 : q + 9 + n]
        if len(body) != n:
            raise _Bad("record past the chunk end")
        if op == OP_MESSAGE:
            if n < 22:
                raise _Bad("short message record")
            cid, seq, log, pub = struct.unpack_from("<HIQQ", body, 0)
            out.messages.append((cid, seq, log, pub, body[22:]))
        elif op == OP_SCHEMA:
            _schema(body, out)
        elif op == OP_CHANNEL:
            _channel(body, out)
        elif op not in KNOWN_OPS:
            raise _Bad(f"unknown record 0x{op:02x} in a chunk")
        q += 9 + n


def _schema(body: bytes, out: _Chunk) -> None:
    sid = _u16(body, 0)
    name, p = _str(body, 2)
    enc, p = _str(body, p)
    data, p = _bytes(body, p)
    out.schemas[sid] = (name, enc)
    out.schema_data[sid] = data


def _channel(body: bytes, out: _Chunk) -> None:
    cid = _u16(body, 0)
    sid = _u16(body, 2)
    topic, p = _str(body, 4)
    enc, p = _str(body, p)
    meta, p = _strmap(body, p)
    out.channels[cid] = (topic, sid, enc, meta)


@dataclass
class _ChunkIndex:
    t0: int
    t1: int
    offset: int
    length: int
    msg_index: dict[int, int]  # channel -> offset of its message index record


@dataclass
class FileScan:
    """One MCAP file read record by record."""

    size: int
    content: _Chunk  # schemas, channels and messages of everything whole
    chunks: int = 0
    losses: list[Loss] = field(default_factory=list)  # channel ids as str keys in counts
    tail: Loss | None = None
    closed: bool = False
    statistics: dict[int, int] | None = None  # messages per channel the summary lists
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _msg_index_count(data: bytes, offset: int) -> tuple[int, int] | None:
    """(channel, entries) of the message index record at ``offset``, None if it is not one."""
    if offset + 15 > len(data) or data[offset] != OP_MSG_INDEX:
        return None
    n = _u64(data, offset + 1)
    if offset + 9 + n > len(data) or n < 6:
        return None
    cid = _u16(data, offset + 9)
    m = _u32(data, offset + 11)
    if m % 16 or 6 + m != n:
        return None
    return cid, m // 16


def _read_summary(data: bytes) -> tuple[list[_ChunkIndex], dict[int, int] | None, _Chunk] | None:
    """Chunk indexes, statistics, schemas and channels of the summary; None without a footer."""
    size = len(data)
    if size < 8 + 9 + 29 or data[-8:] != MAGIC:
        return None
    f = size - 8 - 29
    if data[f] != OP_FOOTER or _u64(data, f + 1) != 20:
        return None
    summary_start = _u64(data, f + 9)
    if not 8 <= summary_start <= f:
        return None
    crc = _u32(data, f + 25)
    if crc and zlib.crc32(data[summary_start : f + 25]) != crc:
        return None  # a damaged summary: read the data section alone
    idx: list[_ChunkIndex] = []
    stats: dict[int, int] | None = None
    meta = _Chunk(0, 0, {}, {}, {}, [])
    p = summary_start
    try:
        while p < f:
            op = data[p]
            n = _u64(data, p + 1)
            body = data[p + 9 : p + 9 + n]
            if op == OP_CHUNK_INDEX:
                t0, t1, off, length = struct.unpack_from("<QQQQ", body, 0)
                m = _u32(body, 32)
                offs = {_u16(body, 36 + 10 * i): _u64(body, 38 + 10 * i) for i in range(m // 10)}
                idx.append(_ChunkIndex(t0, t1, off, length, offs))
            elif op == OP_STATISTICS:
                m = _u32(body, 42)
                stats = {_u16(body, 46 + 10 * i): _u64(body, 48 + 10 * i) for i in range(m // 10)}
            elif op == OP_SCHEMA:
                _schema(body, meta)
            elif op == OP_CHANNEL:
                _channel(body, meta)
            p += 9 + n
    except (struct.error, _Bad, UnicodeDecodeError):
        return None  # a damaged summary: read the data section alone
    return idx, stats, meta


def scan_mcap(data: bytes) -> FileScan:
    """Read every record of an MCAP file; damaged parts become `Loss`es (channel ids as keys)."""
    size = len(data)
    if size == 0:
        raise RecordingError("the file is empty (0 bytes)")
    if data[:8] != MAGIC:
        raise RecordingError(f"not an MCAP file (it starts with {data[:8]!r})")
    summary = _read_summary(data)
    index, stats, smeta = summary if summary else ([], None, _Chunk(0, 0, {}, {}, {}, []))
    restarts = sorted(c.offset for c in index)
    scan = FileScan(size, _Chunk(0, 0, {}, {}, {}, []), statistics=stats)
    c = scan.content
    ok_chunks: set[int] = set()
    last_bad: Loss | None = None  # a damaged chunk whose message indexes may follow
    pos = 8
    while pos < size:
        op = data[pos]
        n = _u64(data, pos + 1) if pos + 9 <= size else 0
        end = pos + 9 + n
        if pos + 9 > size or op not in KNOWN_OPS or end > size:
            nxt = _resync(data, pos + 1, restarts)
            if op in KNOWN_OPS and nxt is None and summary is None:  # the crash tail
                what = "an incomplete chunk" if op == OP_CHUNK else "an incomplete record"
                loss = Loss(what, pos, size - pos)
                if op == OP_CHUNK and pos + 9 + 16 <= size:
                    loss.t0_ns, loss.t1_ns = _chunk_times(data[pos + 9 : pos + 25])
                scan.tail = loss
                break
            stop = size if nxt is None else nxt
            scan.losses.append(Loss("bytes that are no MCAP record", pos, stop - pos))
            last_bad = scan.losses[-1]
            if nxt is None:
                break
            pos = nxt
            continue
        body = data[pos + 9 : end]
        if op == OP_CHUNK:
            try:
                ch = _parse_chunk(body)
            except _Bad as exc:
                loss = Loss(str(exc), pos, end - pos)
                if len(body) >= 16:
                    loss.t0_ns, loss.t1_ns = _chunk_times(body)
                scan.losses.append(loss)
                last_bad = loss
            else:
                scan.chunks += 1
                ok_chunks.add(pos)
                last_bad = None
                c.schemas.update(ch.schemas)
                c.schema_data.update(ch.schema_data)
                c.channels.update(ch.channels)
                c.messages.extend(ch.messages)
        elif op == OP_MSG_INDEX:
            got = _msg_index_count(data, pos)
            if last_bad is not None and got is not None and got[1]:
                last_bad.counts[str(got[0])] = last_bad.counts.get(str(got[0]), 0) + got[1]
        elif op in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
            tmp = _Chunk(0, 0, {}, {}, {}, [])
            try:
                _parse_records(data[pos:end], tmp)
            except (_Bad, struct.error, UnicodeDecodeError):
                scan.losses.append(Loss("a record that does not parse", pos, end - pos))
            c.schemas.update(tmp.schemas)
            c.schema_data.update(tmp.schema_data)
            c.channels.update(tmp.channels)
            c.messages.extend(tmp.messages)
        elif op == OP_METADATA:
            try:
                name, p = _str(body, 0)
                scan.metadata[name], _ = _strmap(body, p)
            except (_Bad, struct.error, UnicodeDecodeError):
                scan.losses.append(Loss("a metadata record that does not parse", pos, end - pos))
        elif op == OP_DATA_END:
            scan.closed = True  # the data section is complete
            if summary is None:
                scan.notes.append("its MCAP summary or footer is damaged (read without it)")
            break
        pos = end
    # what the summary knows: chunks not read, schemas / channels of a damaged first chunk
    for k, v in smeta.schemas.items():
        c.schemas.setdefault(k, v)
        c.schema_data.setdefault(k, smeta.schema_data[k])
    for k2, v2 in smeta.channels.items():
        c.channels.setdefault(k2, v2)
    for ci in index:
        if ci.offset in ok_chunks:
            continue
        hit = next((x for x in scan.losses if x.offset <= ci.offset < x.offset + x.length), None)
        if hit is None:
            hit = Loss("a chunk listed in the summary is missing", ci.offset, ci.length)
            scan.losses.append(hit)
        loss = hit
        loss.t0_ns = ci.t0 if loss.t0_ns is None else min(loss.t0_ns, ci.t0)
        loss.t1_ns = ci.t1 if loss.t1_ns is None else max(loss.t1_ns, ci.t1)
        if not any(k for k in loss.counts):
            for cid, off in ci.msg_index.items():
                got = _msg_index_count(data, off)
                if got is not None and got[1]:
                    loss.counts[str(cid)] = loss.counts.get(str(cid), 0) + got[1]
    _spans_from_neighbours(scan, data)
    scan.losses = _merge(scan.losses)
    return scan


def _merge(losses: list[Loss]) -> list[Loss]:
    """One loss per contiguous damaged byte range."""
    out: list[Loss] = []
    for loss in sorted(losses, key=lambda x: x.offset):
        prev = out[-1] if out else None
        if prev is None or loss.offset > prev.offset + prev.length or not loss.length:
            out.append(loss)
            continue
        prev.length = max(prev.offset + prev.length, loss.offset + loss.length) - prev.offset
        if loss.what not in prev.what:
            prev.what += f", {loss.what}"
        for t, n in loss.counts.items():
            prev.counts[t] = prev.counts.get(t, 0) + n
        ts0 = [x for x in (prev.t0_ns, loss.t0_ns) if x is not None]
        ts1 = [x for x in (prev.t1_ns, loss.t1_ns) if x is not None]
        prev.t0_ns = min(ts0) if ts0 else None
        prev.t1_ns = max(ts1) if ts1 else None
    return out


def _resync(data: bytes, start: int, restarts: list[int]) -> int | None:
    """The next offset at or after ``start`` where a whole chunk (or the data end) begins."""
    for r in restarts:
        if r >= start:
            return r
    size = len(data)
    p = start
    while True:
        p = data.find(bytes([OP_CHUNK]), p)
        if p < 0 or p + 9 > size:
            break
        n = _u64(data, p + 1)
        if 40 <= n <= size - p - 9:
            try:
                _parse_chunk(data[p + 9 : p + 9 + n])
                return p
            except _Bad:
                pass
        p += 1
    p = data.find(bytes([OP_DATA_END]) + struct.pack("<Q", 4), start)
    return p if p >= 0 else None


def _spans_from_neighbours(scan: FileScan, data: bytes) -> None:
    """Time spans of losses that do not tell their own: from the whole chunks around them."""
    spans: list[tuple[int, int, int]] = []  # (offset, t0, t1) of whole chunks
    p = 8
    # whole chunks are those not covered by a loss; their times come from their headers
    covered = [(x.offset, x.offset + x.length) for x in scan.losses]
    if scan.tail:
        covered.append((scan.tail.offset, scan.tail.offset + scan.tail.length))
    while p + 9 <= len(data):
        hit = next((b for a, b in covered if a <= p < b), None)
        if hit is not None:
            p = hit
            continue
        op = data[p]
        n = _u64(data, p + 1)
        if op not in KNOWN_OPS or p + 9 + n > len(data) or op in (OP_DATA_END, OP_FOOTER):
            break
        if op == OP_CHUNK and n >= 16:
            t0, t1 = _chunk_times(data[p + 9 : p + 25])
            spans.append((p, t0, t1))
        p += 9 + n
    for loss in scan.losses:
        before = [t1 for off, _t0, t1 in spans if off < loss.offset]
        after = [t0 for off, t0, _t1 in spans if off > loss.offset]
        if loss.t0_ns is None and before:
            loss.t0_ns = max(before)
        if loss.t1_ns is None and after:
            loss.t1_ns = min(after)


# --------------------------------------------------------------------------- the recording


def _load_yaml(path: Path) -> dict[str, Any]:
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    try:
        doc = YAML(typ="safe").load(path.read_text("utf8"))
        info = doc["rosbag2_bagfile_information"]
        if not isinstance(info, dict):
            raise TypeError("not a mapping")
        return info
    except YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" (line {line + 1})" if line is not None else ""
        raise RecordingError(f"{path}: not valid YAML{where}") from None
    except (KeyError, TypeError) as exc:
        raise RecordingError(f"{path}: no rosbag2_bagfile_information ({exc})") from None


READS = "mwm-analyze reads a rosbag2 folder (metadata.yaml + .mcap) or an .mcap file"


def open_recording(path: str | Path) -> Recording:
    """Read a recording (rosbag2 folder or .mcap file) with what is lost; RecordingError when
    it is no recording at all."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such file or folder; {READS}")
    meta: dict[str, Any] = {}
    if path.is_dir():
        folder = path
        if (path / "metadata.yaml").is_file():
            meta = _load_yaml(path / "metadata.yaml")
            if meta.get("storage_identifier", "mcap") == "sqlite3":
                return _open_sqlite(path)
            if meta.get("storage_identifier", "mcap") != "mcap":
                raise RecordingError(
                    f"{path}: storage {meta.get('storage_identifier')!r}; "
                    "mwm-analyze reads MCAP and SQLite recordings"
                )
            names = [str(x) for x in meta.get("relative_file_paths") or []]
            files = [path / Path(x).name for x in names]
            missing = [f.name for f in files if not f.is_file()]
            if missing:
                raise RecordingError(f"{path}: metadata.yaml names missing files {missing}")
        else:
            files = sorted(path.glob("*.mcap"))
            if not files:
                raise RecordingError(f"{path}: not a rosbag2 folder (no metadata.yaml, no .mcap)")
    else:
        folder = path.parent
        files = [path]
        if (folder / "metadata.yaml").is_file():
            try:
                m = _load_yaml(folder / "metadata.yaml")
                if path.name in [Path(str(x)).name for x in m.get("relative_file_paths") or []]:
                    meta = m
            except RecordingError:
                pass
    rec = Recording(path=folder, files=files, types={}, messages=[])
    custom = meta.get("custom_data") or {}
    rec.custom = {str(k): str(v) for k, v in custom.items()}
    rec.state = rec.custom.get("mwm_recording", "")
    if not meta and path.is_dir():
        rec.notes.append("no metadata.yaml (the recorder was killed in its first second?)")
    raw: list[tuple[str, int, int, bytes]] = []  # topic, log time, order, data
    for fi, f in enumerate(files):
        try:
            data = f.read_bytes()
        except OSError as exc:
            raise RecordingError(f"{f}: {exc.strerror}") from None
        try:
            scan = scan_mcap(data)
        except RecordingError as exc:
            hint = f"; {READS}" if not path.is_dir() and data[:8] != MAGIC else ""
            raise RecordingError(f"{f}: {exc}{hint}") from None
        topics = _topic_names(scan, meta)
        for cid, (_topic, sid, _enc, _m) in scan.content.channels.items():
            name = scan.content.schemas.get(sid, ("", ""))[0]
            if cid in topics and name:
                rec.types[topics[cid]] = name
        for (cid, _seq, log, _pub, payload), k in zip(
            scan.content.messages, range(len(scan.content.messages)), strict=True
        ):
            if cid in topics:
                raw.append((topics[cid], log, fi * 1_000_000_000 + k, payload))
        rec.chunks += scan.chunks
        for loss in scan.losses:
            loss.counts = {topics.get(int(k), f"channel {k}"): v for k, v in loss.counts.items()}
            rec.damage.append(loss)
        if scan.tail:
            rec.tail.append(scan.tail)
        rec.closed = rec.closed and scan.closed
        rec.notes.extend(f"{f.name}: {n}" for n in scan.notes)
        if scan.statistics:
            for cid, n in scan.statistics.items():
                t = topics.get(cid, f"channel {cid}")
                rec.expected[t] = rec.expected.get(t, 0) + n
        for name, values in scan.metadata.items():
            if name == "mwm_recorder":
                rec.custom.update(values)
    raw.sort(key=lambda x: (x[1], x[2]))
    rec.messages = [(t, log, d) for t, log, _k, d in raw]
    # metadata.yaml's counts: exact for a closed recording, a lower bound for an open one
    for entry in meta.get("topics_with_message_count") or []:
        try:
            t = str(entry["topic_metadata"]["name"])
            n = int(entry["message_count"])
            if t not in rec.types and entry["topic_metadata"].get("type"):
                rec.types.setdefault(t, str(entry["topic_metadata"]["type"]))
        except (KeyError, TypeError, ValueError):
            continue
        rec.expected[t] = max(rec.expected.get(t, 0), n)
    if rec.state == "closed" and rec.tail:
        # its recorder closed it, so the missing end is damage: the file was cut short
        for loss in rec.tail:
            loss.what = f"the file ends early at byte {loss.offset + loss.length} (truncated)"
            if loss.t1_ns is None or loss.t1_ns < _meta_end(meta):
                loss.t1_ns = _meta_end(meta) or loss.t1_ns
        rec.damage.extend(rec.tail)
        rec.tail = []
    try:
        stats = json.loads(rec.custom.get(RECORDER_COUNTS_KEY, "{}"))
        rec.recorder = {str(k): (int(v[0]), int(v[1])) for k, v in stats.items()}
    except (ValueError, TypeError, IndexError, KeyError):
        rec.notes.append(f"custom_data {RECORDER_COUNTS_KEY} does not parse")
    _check_counts(rec)
    return rec


def _open_sqlite(path: Path) -> Recording:
    """A rosbag2 SQLite recording (``ros2 bag record -s sqlite3``), read with rosbags: SQLite
    checks its own pages; no chunk-level damage report."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    from .bagio import typestore

    rec = Recording(path=path, files=sorted(path.glob("*.db3")), types={}, messages=[])
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            for conn in reader.connections:
                rec.types[conn.topic] = conn.msgtype
                rec.expected[conn.topic] = rec.expected.get(conn.topic, 0) + conn.msgcount
            rec.messages = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    except (AnyReaderError, OSError, ValueError) as exc:
        raise RecordingError(f"{path}: {' '.join(str(exc).split())}") from None
    except Exception as exc:  # noqa: BLE001 - sqlite3.DatabaseError etc.: a damaged file
        raise RecordingError(f"{path}: the SQLite file is damaged ({exc})") from None
    _check_counts(rec)
    return rec


def _meta_end(meta: dict[str, Any]) -> int:
    try:
        return int(meta["starting_time"]["nanoseconds_since_epoch"]) + int(
            meta["duration"]["nanoseconds"]
        )
    except (KeyError, TypeError, ValueError):
        return 0


def _topic_names(scan: FileScan, meta: dict[str, Any]) -> dict[int, str]:
    """Channel id -> topic; channels whose record is lost (a damaged first chunk of a crashed
    file) from metadata.yaml, whose topics are in channel-id order."""
    out = {cid: ch[0] for cid, ch in scan.content.channels.items()}
    listed = meta.get("topics_with_message_count") or []
    seen = {cid for cid, _s, _l, _p, _d in scan.content.messages}
    for cid in sorted(seen - set(out)):
        if 1 <= cid <= len(listed):
            try:
                out[cid] = str(listed[cid - 1]["topic_metadata"]["name"])
            except (KeyError, TypeError):
                continue
    return out


def _check_counts(rec: Recording) -> None:
    """Messages the summary or metadata.yaml list but no whole chunk holds: damage."""
    got = rec.counts()
    tail_known = {t: n for loss in rec.tail for t, n in loss.counts.items()}
    short: dict[str, int] = {}
    for t, n in rec.expected.items():
        missing = n - got.get(t, 0) - tail_known.get(t, 0)
        if missing > 0:
            short[t] = missing
    booked: dict[str, int] = {}
    for loss in rec.damage:
        for t, n in loss.counts.items():
            booked[t] = booked.get(t, 0) + n
    extra = {t: n - booked.get(t, 0) for t, n in short.items() if n > booked.get(t, 0)}
    if not extra and rec.expected:
        # every message listed is read or booked: a loss that holds none hit only an index
        for loss in [x for x in rec.damage if not x.counts]:
            rec.damage.remove(loss)
            rec.notes.append(
                f"bytes {loss.offset}-{loss.offset + loss.length} are damaged ({loss.what}) "
                "but held no message (an index)"
            )
    if extra:
        if len(rec.damage) == 1:  # the one loss found accounts for them
            for t, n in extra.items():
                rec.damage[0].counts[t] = rec.damage[0].counts.get(t, 0) + n
        else:
            rec.damage.append(Loss("messages listed in the summary / metadata are missing", 0, 0))
            rec.damage[-1].counts = extra


def describe_losses(rec: Recording, losses: list[Loss]) -> str:
    """'412 messages (machine_state 103, ...) in t = 12.30-13.34 s (chunk CRC mismatch)'."""
    parts = []
    t_ref = rec.start_ns
    for loss in losses:
        n = sum(loss.counts.values())
        what = f"{n} messages" if loss.counts else "an unknown number of messages"
        if loss.counts:
            what += (
                " (" + ", ".join(f"{_base(t)} {k}" for t, k in sorted(loss.counts.items())) + ")"
            )
        span = ""
        if loss.t0_ns is not None or loss.t1_ns is not None:
            a = "?" if loss.t0_ns is None else f"{(loss.t0_ns - t_ref) * 1e-9:.2f}"
            b = "?" if loss.t1_ns is None else f"{(loss.t1_ns - t_ref) * 1e-9:.2f}"
            span = f" in t = {a}-{b} s"
        where = f", bytes {loss.offset}-{loss.offset + loss.length}" if loss.length else ""
        parts.append(f"{what}{span} ({loss.what}{where})")
    return "; ".join(parts)


def _base(topic: str) -> str:
    return topic.rsplit("/", 1)[-1]


# --------------------------------------------------------------------------- repair


def _writer_alive(custom: dict[str, str]) -> bool:
    """Whether the process that wrote the recording runs (on this host)."""
    import os
    import socket

    try:
        pid = int(custom.get("mwm_writer_pid", "0"))
    except ValueError:
        return False
    if pid <= 0 or custom.get("mwm_writer_host") != socket.gethostname():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def repair(path: str | Path) -> tuple[Recording, str]:
    """Rewrite a recording from its whole chunks (summary, footer, metadata.yaml), so that every
    reader opens it; the original file is kept as ``<file>.orig``. Returns the recording as read
    and one line saying what was recovered and what was lost."""
    from mcap.writer import CompressionType, Writer

    from .bagwriter import LIBRARY, PROFILE, STATE_KEY, dump_yaml, metadata_dict, write_atomic

    rec = open_recording(path)
    meta_file = rec.path / "metadata.yaml"
    if rec.state == "open" and meta_file.is_file() and _writer_alive(rec.custom):
        age = time.time() - meta_file.stat().st_mtime
        if age < 2.0:  # the recorder rewrites it at least every flush period (<= 1 s)
            raise RecordingError(
                f"{rec.path}: still being written (metadata.yaml changed {age:.1f} s ago); "
                "repair it after its recorder has stopped"
            )
    if rec.closed and not rec.damage and not rec.tail and (rec.path / "metadata.yaml").is_file():
        return rec, f"{rec.path}: nothing to repair ({len(rec.messages)} messages, all whole)"
    if len(rec.files) != 1:
        raise RecordingError(f"{rec.path}: --repair handles a recording of one MCAP file")
    src = rec.files[0]
    data = src.read_bytes()
    scan = scan_mcap(data)
    order = list(rec.types)  # topic -> type, in channel order where known
    tmp = src.with_name(src.name + ".repairing")
    with open(tmp, "wb") as stream:
        w = Writer(stream, compression=CompressionType.ZSTD, enable_crcs=True)
        w.start(profile=PROFILE, library=LIBRARY)
        schema_ids: dict[str, int] = {}
        new_cid: dict[str, int] = {}
        schema_by_name = {
            name: (enc, scan.content.schema_data.get(sid, b""))
            for sid, (name, enc) in scan.content.schemas.items()
        }
        for topic in order:
            msgtype = rec.types[topic]
            if msgtype not in schema_ids:
                enc, sdata = schema_by_name.get(msgtype, ("ros2msg", b""))
                schema_ids[msgtype] = w.register_schema(msgtype, enc, sdata)
            old = next((ch for cid, ch in scan.content.channels.items() if ch[0] == topic), None)
            meta = old[3] if old else {"offered_qos_profiles": "[]"}
            new_cid[topic] = w.register_channel(topic, "cdr", schema_ids[msgtype], meta)
        counts = dict.fromkeys(order, 0)
        for topic, log, payload in rec.messages:
            if topic in new_cid:
                w.add_message(new_cid[topic], log, payload, log)
                counts[topic] += 1
        lost_mid = describe_losses(rec, rec.damage) if rec.damage else ""
        lost_end = describe_losses(rec, rec.tail) if rec.tail else ""
        custom = dict(rec.custom)
        custom[STATE_KEY] = "repaired"
        custom["mwm_repair_lost"] = lost_mid
        custom["mwm_repair_lost_at_end"] = lost_end
        w.add_metadata("mwm_recorder", custom)
        w.finish()
    orig = src.with_name(src.name + ".orig")
    if not orig.exists():
        src.replace(orig)
    tmp.replace(src)
    digests = {}
    if (rec.path / "metadata.yaml").is_file():
        try:
            for e in _load_yaml(rec.path / "metadata.yaml").get("topics_with_message_count", []):
                digests[e["topic_metadata"]["name"]] = e["topic_metadata"].get(
                    "type_description_hash", ""
                )
        except (RecordingError, KeyError, TypeError):
            pass
    times = [log for _t, log, _d in rec.messages]
    meta_doc = metadata_dict(
        src.name,
        [(t, rec.types[t], str(digests.get(t, ""))) for t in order],
        [counts[t] for t in order],
        min(times) if times else 0,
        max(times) if times else 0,
        custom,
    )
    write_atomic(rec.path / "metadata.yaml", dump_yaml(meta_doc))
    span = (max(times) - min(times)) * 1e-9 if times else 0.0
    line = (
        f"{rec.path}: repaired: recovered {len(rec.messages)} messages "
        f"({', '.join(f'{_base(t)} {n}' for t, n in counts.items() if n)}) "
        f"from {rec.chunks} whole chunks, {span:.2f} s; lost: "
        + ("; ".join(x for x in (lost_mid, lost_end) if x) or "nothing")
        + f"; the original is kept as {orig.name}"
    )
    return rec, line
