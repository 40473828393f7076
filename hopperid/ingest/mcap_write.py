"""A vectorised MCAP writer, from the public format specification (https://mcap.dev/spec).

Writes what the ``mcap`` library's ``Writer(f, chunk_size=..., compression=ZSTD)`` writes
when schemas and channels are registered first and every message is then added with
``add_message`` in log-time order (tests/ingest/test_mcap_write.py compares the files byte
for byte): magic; Header; zstd Chunks, the first holding the Schema and Channel records,
each closed once its uncompressed records pass ``chunk_size``, each followed by its
MessageIndex records (channels in first-seen order); DataEnd (data section CRC 0, "not
computed", as the library writes by default); the summary (Schemas, Channels,
Statistics, ChunkIndexes, empty attachment and metadata index groups) with its
SummaryOffsets; Footer with the summary CRC; magic.

The message records of a chunk are built at once with numpy: their headers (opcode,
record length, channel id, sequence, log and publish time) packed into one structured
array; when each channel's payloads have one size (ROS 2 CDR) the headers and each
channel's payload rows are copied row by row to their places in the chunk, else the
payloads are gathered from one flat byte buffer byte by byte; no Python per message.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np
import zstandard

from hopperid.errors import StreamError
from hopperid.ingest.recover import MAGIC, OPCODES

#: Opcode of each record, by its name in the specification (the readers' table).
_OP = {name: op for op, name in OPCODES.items()}
#: A message record up to its payload: opcode, record length, channel id, sequence, log and publish time.
MESSAGE_HEADER = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                           ("log_time", "<u8"), ("publish_time", "<u8")])
_MESSAGE_FIELDS = MESSAGE_HEADER.itemsize - 9     # record length of a message without its payload [bytes]


@dataclass(frozen=True)
class McapSchema:
    """A Schema record's content (its id is its position in the file's list, from 1)."""

    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class McapChannel:
    """A Channel record's content (its id is its position in the file's list, from 1)."""

    topic: str
    message_encoding: str
    schema_id: int
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class McapMessages:
    """The messages of one channel, in sample order.

    Attributes
    ----------
    log_time_ns : ndarray of int64, shape (messages,)
        Log time = publish time [ns], >= 0.
    payload : ndarray of uint8, shape (payload bytes,)
        The payloads, concatenated.
    size : ndarray of int64, shape (messages,)
        Payload size of each message [bytes].
    """

    log_time_ns: np.ndarray
    payload: np.ndarray
    size: np.ndarray

    @classmethod
    def of_rows(cls, log_time_ns: np.ndarray, rows: np.ndarray) -> McapMessages:
        """Messages of equal payloads: ``rows`` of uint8, shape (messages, payload bytes)."""
        rows = np.ascontiguousarray(rows, np.uint8)
        return cls(np.asarray(log_time_ns, np.int64), rows.reshape(-1), np.full(rows.shape[0], rows.shape[1], np.int64))

    @classmethod
    def of_bytes(cls, log_time_ns: np.ndarray, payloads: Sequence[bytes]) -> McapMessages:
        """Messages of any payloads, one bytes object each."""
        size = np.fromiter(map(len, payloads), np.int64, len(payloads))
        return cls(np.asarray(log_time_ns, np.int64), np.frombuffer(b"".join(payloads), np.uint8), size)


def _string(text: str) -> bytes:
    raw = text.encode()
    return struct.pack("<I", len(raw)) + raw


def _record(op: str, body: bytes) -> bytes:
    return struct.pack("<BQ", _OP[op], len(body)) + body


def _schema_record(schema_id: int, s: McapSchema) -> bytes:
    return _record("Schema", struct.pack("<H", schema_id) + _string(s.name) + _string(s.encoding)
                   + struct.pack("<I", len(s.data)) + s.data)


def _channel_record(channel_id: int, c: McapChannel) -> bytes:
    meta = b"".join(_string(k) + _string(v) for k, v in c.metadata.items())
    return _record("Channel", struct.pack("<HH", channel_id, c.schema_id) + _string(c.topic)
                   + _string(c.message_encoding) + struct.pack("<I", len(meta)) + meta)


def _first_seen(channel: np.ndarray) -> np.ndarray:
    """The distinct values of ``channel`` in the order they first occur."""
    values, first = np.unique(channel, return_index=True)
    return values[np.argsort(first)]


@dataclass(frozen=True)
class _Ordered:
    """All messages in log-time order (ties: channel order, then sample order), their
    payloads either as each channel's ``rows`` or in ``buffer`` from ``source``."""

    channel: np.ndarray       # channel id
    log_time: np.ndarray      # [ns]
    size: np.ndarray          # payload size [bytes]
    head: np.ndarray          # MESSAGE_HEADER: each message's record up to its payload
    index: np.ndarray         # the message's place in its channel's messages
    rows: list[np.ndarray] | None  # uint8 (messages, payload bytes) of each channel
    source: np.ndarray | None  # start of the payload in ``buffer`` [bytes]
    buffer: np.ndarray | None  # uint8: every message's record header (MESSAGE_HEADER), in order, then every payload


def _payload_rows(messages: Sequence[McapMessages]) -> list[np.ndarray] | None:
    """Each channel's payloads as rows ``(messages, bytes)``; None unless every channel's
    payloads have one size (as ROS 2 CDR messages of a stream do)."""
    rows = []
    for m in messages:
        if m.size.size and np.any(m.size != m.size[0]):
            return None
        rows.append(m.payload.reshape(m.size.size, int(m.size[0]) if m.size.size else 0))
    return rows


def _order(messages: Sequence[McapMessages]) -> _Ordered:
    def cat(parts: list[np.ndarray]) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)

    for k, m in enumerate(messages):
        if m.log_time_ns.size != m.size.size or int(m.size.sum()) != m.payload.size:
            raise StreamError(f"channel {k + 1}: {m.log_time_ns.size} log times, {m.size.size} sizes "
                              f"summing to {int(m.size.sum())} bytes for a payload of {m.payload.size} bytes")
        if m.log_time_ns.size and m.log_time_ns.min() < 0:
            raise StreamError(f"channel {k + 1}: negative log times")
    times = cat([m.log_time_ns for m in messages])
    order = np.argsort(times, kind="stable")
    head = np.zeros(times.size, MESSAGE_HEADER)
    channel = cat([np.full(m.size.size, k + 1, np.int64) for k, m in enumerate(messages)])[order]
    size = cat([m.size for m in messages])[order]
    index = cat([np.arange(m.size.size, dtype=np.int64) for m in messages])[order]
    head["op"], head["length"], head["channel"] = _OP["Message"], _MESSAGE_FIELDS + size, channel
    head["sequence"] = index & 0xFFFFFFFF
    head["log_time"] = head["publish_time"] = times[order]
    rows = _payload_rows(messages)
    if rows is not None:
        return _Ordered(channel, times[order], size, head, index, rows, None, None)
    base = head.nbytes + np.cumsum([0] + [m.payload.size for m in messages])
    source = cat([base[k] + np.cumsum(m.size) - m.size for k, m in enumerate(messages)])[order]
    buffer = np.concatenate([head.view(np.uint8)] + [m.payload for m in messages])
    return _Ordered(channel, times[order], size, head, index, None, source, buffer)


def _windows(out: np.ndarray, width: int) -> np.ndarray:
    """A writeable view of the bytes ``out`` whose row ``i`` is ``out[i:i + width]``."""
    return np.ndarray((out.size - width + 1, width), np.uint8, out, 0, (1, 1))


def _rows_records(msgs: _Ordered, span: slice) -> np.ndarray:
    """The message records of messages ``span``, concatenated, as uint8: the headers, then
    each channel's payload rows, copied row by row to where each record starts (through
    :func:`_windows` of the output)."""
    record = MESSAGE_HEADER.itemsize + msgs.size[span]
    start = np.cumsum(record) - record
    out = np.empty(int(record.sum()), np.uint8)
    head = msgs.head[span].view(np.uint8).reshape(record.size, MESSAGE_HEADER.itemsize)
    _windows(out, MESSAGE_HEADER.itemsize)[start] = head
    channel, index = msgs.channel[span], msgs.index[span]
    for c in np.unique(channel).tolist():
        payload, mine = msgs.rows[c - 1], channel == c
        if payload.shape[1]:
            _windows(out, payload.shape[1])[start[mine] + MESSAGE_HEADER.itemsize] = payload[index[mine]]
    return out


def _chunk_records(msgs: _Ordered, span: slice) -> np.ndarray:
    """The message records of messages ``span``, concatenated, as uint8: from each
    channel's payload rows (:func:`_rows_records`), or gathered from ``msgs.buffer`` as
    segments header, payload, header, payload ... by one index."""
    if msgs.rows is not None:
        return _rows_records(msgs, span)
    size, hsize = msgs.size[span], MESSAGE_HEADER.itemsize
    seg_src, seg_len = np.empty(2 * size.size, np.int64), np.empty(2 * size.size, np.int64)
    seg_src[0::2], seg_len[0::2] = np.arange(span.start, span.stop) * hsize, hsize
    seg_src[1::2], seg_len[1::2] = msgs.source[span], size
    seg_dst = np.cumsum(seg_len) - seg_len
    return np.take(msgs.buffer, np.arange(int(seg_len.sum()), dtype=np.int64) + np.repeat(seg_src - seg_dst, seg_len))


def _message_indexes(msgs: _Ordered, span: slice, offset: np.ndarray, at: int) -> tuple[bytes, dict[int, int]]:
    """MessageIndex records of a chunk (channels in first-seen order) and their file offsets."""
    channel = msgs.channel[span]
    by = np.argsort(channel, kind="stable")          # by channel, in log-time order within
    pairs = np.empty((by.size, 2), "<u8")
    pairs[:, 0], pairs[:, 1] = msgs.log_time[span][by], offset[by]
    grouped = channel[by]
    begin = np.flatnonzero(np.diff(grouped, prepend=-1)).tolist()
    records, offsets = [], {}
    for b, e in sorted(zip(begin, begin[1:] + [by.size]), key=lambda group: by[group[0]]):
        c = int(grouped[b])
        offsets[c] = at + sum(map(len, records))
        records.append(_record("MessageIndex", struct.pack("<HI", c, 16 * (e - b)) + pairs[b:e].tobytes()))
    return b"".join(records), offsets


def _chunk_index(start: int, end: int, at: int, length: int, index_offsets: dict[int, int], index_length: int,
                 compressed: int, uncompressed: int) -> bytes:
    offsets = b"".join(struct.pack("<HQ", c, o) for c, o in index_offsets.items())
    return _record("ChunkIndex", struct.pack("<QQQQI", start, end, at, length, len(offsets)) + offsets
                   + struct.pack("<Q", index_length) + _string("zstd") + struct.pack("<QQ", compressed, uncompressed))


def _chunk_ends(msgs: _Ordered, lead: int, chunk_size: int) -> list[int]:
    """One past the last message of each chunk: a chunk closes at the first message whose
    record ends past ``chunk_size`` [bytes] (the first chunk starts with ``lead`` bytes)."""
    end = np.cumsum(MESSAGE_HEADER.itemsize + msgs.size)
    ends, first, base = [], 0, lead
    while first < end.size:
        before = int(end[first - 1]) if first else 0
        last = int(np.searchsorted(end, chunk_size - base + before, side="right"))
        ends.append(min(last, end.size - 1) + 1)
        first, base = ends[-1], 0
    return ends


def _write_chunks(f: BinaryIO, msgs: _Ordered, lead: bytes, chunk_size: int) -> list[bytes]:
    """Write the chunks and their message indexes; their ChunkIndex records."""
    indexes, first = [], 0
    for last in _chunk_ends(msgs, len(lead), chunk_size):
        span = slice(first, last)
        sizes = MESSAGE_HEADER.itemsize + msgs.size[span]
        records = _chunk_records(msgs, span)
        data = np.concatenate([np.frombuffer(lead, np.uint8), records]) if lead else records
        offset = len(lead) + np.cumsum(sizes) - sizes
        packed = zstandard.compress(data)
        times = msgs.log_time[span]
        start, end = int(times.min()), int(times.max())
        chunk = _record("Chunk", struct.pack("<QQQI", start, end, data.size, zlib.crc32(data)) + _string("zstd")
                        + struct.pack("<Q", len(packed)) + packed)
        at = f.tell()
        f.write(chunk)
        index_records, index_offsets = _message_indexes(msgs, span, offset, at + len(chunk))
        f.write(index_records)
        indexes.append(_chunk_index(start, end, at, len(chunk), index_offsets, len(index_records), len(packed), data.size))
        first, lead = last, b""
    return indexes


def _statistics(msgs: _Ordered, schemas: int, channels: int, chunks: int) -> bytes:
    counts = b"".join(struct.pack("<HQ", c, int(np.count_nonzero(msgs.channel == c))) for c in _first_seen(msgs.channel).tolist())
    start, end = (int(msgs.log_time.min()), int(msgs.log_time.max())) if msgs.log_time.size else (0, 0)
    return _record("Statistics", struct.pack("<QHIIIIQQI", msgs.log_time.size, schemas, channels, 0, 0, chunks, start, end, len(counts)) + counts)


def _summary(groups: list[tuple[str, bytes]], at: int) -> tuple[bytes, int]:
    """The summary section: the groups, then a SummaryOffset per group; where those start."""
    body, offsets = b"", b""
    for op, group in groups:
        offsets += _record("SummaryOffset", struct.pack("<BQQ", _OP[op], at + len(body), len(group)))
        body += group
    return body + offsets, at + len(body)


def _registered(schema_records: list[bytes], channel_records: list[bytes], channels: Sequence[McapChannel]) -> bytes:
    """The Schema and Channel records that open the first chunk, in the order of a writer
    registering each schema just before the first channel that uses it (unused ones first)."""
    used = {c.schema_id for c in channels}
    out = [r for k, r in enumerate(schema_records) if k + 1 not in used]
    seen: set[int] = set()
    for c, record in zip(channels, channel_records):
        if c.schema_id not in seen and 0 < c.schema_id <= len(schema_records):
            out.append(schema_records[c.schema_id - 1])
        seen.add(c.schema_id)
        out.append(record)
    return b"".join(out)


def write_mcap(f: BinaryIO, *, profile: str, library: str, schemas: Sequence[McapSchema], channels: Sequence[McapChannel],
               messages: Sequence[McapMessages], chunk_size: int = 1024 * 1024) -> None:
    """Write an MCAP file to the binary stream ``f`` (positioned at its start).

    Parameters
    ----------
    f : binary file
    profile, library : str
        The Header's fields.
    schemas, channels : sequence
        Schema ids and channel ids are positions in these lists, from 1. The first chunk
        holds each schema just before the first channel that uses it (unused ones first),
        the order of ``mcap``'s ``Writer`` registering schemas as channels need them.
    messages : sequence of McapMessages
        One per channel, same order as ``channels``.
    chunk_size : int
        A chunk is closed once its uncompressed records pass this size [bytes] (zstd).

    Raises
    ------
    StreamError
        More than 65535 schemas or channels, not one ``messages`` per channel, a schema
        id not in ``schemas``, negative log times, or sizes that do not match a payload.
    """
    if max(len(schemas), len(channels)) > 0xFFFF:
        raise StreamError(f"{len(schemas)} schemas, {len(channels)} channels: MCAP ids are 16 bits (at most 65535 of each)")
    if len(messages) != len(channels):
        raise StreamError(f"{len(channels)} channels but messages for {len(messages)}")
    for k, c in enumerate(channels):
        if not 0 <= c.schema_id <= len(schemas):
            raise StreamError(f"channel {k + 1} ({c.topic}): schema id {c.schema_id} but {len(schemas)} schemas")
    msgs = _order(messages)
    schema_records = [_schema_record(k + 1, s) for k, s in enumerate(schemas)]
    channel_records = [_channel_record(k + 1, c) for k, c in enumerate(channels)]
    f.write(MAGIC + _record("Header", _string(profile) + _string(library)))
    chunk_indexes = _write_chunks(f, msgs, _registered(schema_records, channel_records, channels), chunk_size)
    f.write(_record("DataEnd", struct.pack("<I", 0)))
    at = f.tell()
    summary, offsets_at = _summary([("Schema", b"".join(schema_records)), ("Channel", b"".join(channel_records)),
                                    ("Statistics", _statistics(msgs, len(schemas), len(channels), len(chunk_indexes))),
                                    ("ChunkIndex", b"".join(chunk_indexes)), ("AttachmentIndex", b""),
                                    ("MetadataIndex", b"")], at)
    tail = struct.pack("<BQQQ", _OP["Footer"], 20, at, offsets_at)
    f.write(summary + tail + struct.pack("<I", zlib.crc32(tail, zlib.crc32(summary))) + MAGIC)
