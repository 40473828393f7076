"""The fast path for an undamaged, indexed MCAP file (the common case).

The file is memory-mapped; its top-level records are walked with ``struct`` (the chunks
and message indexes: not one step per message), each chunk is decompressed and
CRC-checked as the recovering scanner does (:mod:`hopperid.ingest.recover`), and the chunks are then taken in batches of about :data:`BATCH_BYTES`: the
messages of a batch are located from its MessageIndex records and checked against the
bytes with numpy, in one gather (opcode, length, channel and log time of every message
record), and handed to the decoder as one :class:`~hopperid.ingest.recover.MessageBlock`,
as the recovering scanner does. Small chunks cost no numpy step of their own.

Anything unusual (a record cut short, an invalid opcode, messages outside chunks, a chunk
without message indexes or whose indexes disagree with its bytes, a chunk that does not
decompress or whose CRC does not match, a summary or statistics record that disagrees
with the chunks, a channel without its Channel record) makes :func:`scan_clean` return
None: the caller then reads the file with :func:`hopperid.ingest.recover.scan_mcap`,
which reports and counts the damage. A file read here is undamaged and complete, so its
:class:`ReadReport` is the plain one the scanner gives a clean file.
"""

from __future__ import annotations

import functools
import mmap
import os
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Schema

from hopperid.errors import HopperidError
from hopperid.ingest.recording import ReadReport
from hopperid.ingest.recover import MAGIC, MessageBlock, _Damaged, _decompress, _known, _messages_from_walk, _register, _Scan, _walk, gather_as

#: One message record's header: opcode, record length, channel id, sequence, log and
#: publish times (packed, 31 bytes; the payload follows).
RECORD = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])
#: Decompressed bytes decoded at once (several chunks joined): fewer, larger numpy steps.
#: At 16 MiB a cold ``identify`` of the 240 s logs peaked lowest (282 MiB at 4 MiB, 268 at
#: 32 MiB, before the reader joined a topic's parts as they come).
BATCH_BYTES = 16 * 2**20
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _INDEX, _CHUNK_INDEX, _STATS, _FOOTER = 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x0B, 0x02


class _NotClean(Exception):
    """Internal: the file needs the recovering scanner."""


@dataclass
class _ChunkRecord:
    position: int
    body: memoryview
    #: (channel id, the bytes of its (log time, offset) u64 pairs), from the MessageIndex records
    indexes: list[tuple[int, memoryview]] = field(default_factory=list)


@dataclass
class _Layout:
    chunks: list[_ChunkRecord] = field(default_factory=list)
    summary_chunks: dict[int, int] = field(default_factory=dict)
    statistics_count: int = -1


def _index_pairs(body: memoryview) -> tuple[int, memoryview]:
    cid, nbytes = struct.unpack_from("<HI", body, 0)
    if 6 + nbytes > len(body) or nbytes % 16:
        raise _NotClean("a message index that does not fit its record")
    return cid, body[6: 6 + nbytes]


def _top_record(scan: _Scan, layout: _Layout, op: int, body: memoryview, pos: int, open_chunk: bool) -> None:
    if op == _MESSAGE or op == 0 or 0x10 <= op < 0x80:
        raise _NotClean(f"record {op:#04x} at byte {pos}")
    if op == _INDEX and open_chunk:
        layout.chunks[-1].indexes.append(_index_pairs(body))
    elif op == _CHUNK:
        layout.chunks.append(_ChunkRecord(pos, body))
    elif op in (_SCHEMA, _CHANNEL):
        _register(scan, op, body)
    elif op == _CHUNK_INDEX:
        start, length = struct.unpack_from("<QQ", body, 16)
        layout.summary_chunks[start] = length
    elif op == _STATS:
        (layout.statistics_count,) = struct.unpack_from("<Q", body, 0)


def _layout(scan: _Scan, data: memoryview) -> _Layout:
    """Walk the top-level records from the magic to the footer (schemas and channels are
    registered into ``scan``); raises :class:`_NotClean` on anything unusual."""
    size = len(data)
    if size < 8 + 9 + 20 + 8 or data[:8] != MAGIC or data[size - 8:] != MAGIC:
        raise _NotClean("no MCAP magic at both ends")
    layout, pos, open_chunk = _Layout(), 8, False
    while True:
        if pos + 9 > size - 8:
            raise _NotClean("no footer")
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        end = pos + 9 + length
        if end > size - 8:
            raise _NotClean(f"record at byte {pos} runs past the end")
        if op == _FOOTER:
            if end != size - 8:
                raise _NotClean("footer not at the end")
            return layout
        _top_record(scan, layout, op, data[pos + 9: end], pos, open_chunk)
        open_chunk = op == _CHUNK or (open_chunk and op == _INDEX)
        pos = end


def _check_summary(layout: _Layout) -> None:
    walked = {c.position: len(c.body) + 9 for c in layout.chunks}
    if any(walked.get(start) != length for start, length in layout.summary_chunks.items()):
        raise _NotClean("the summary's chunk index disagrees with the chunks")


@dataclass
class _Batch:
    """Decompressed chunks waiting to be located and decoded together."""

    datas: list[bytes | memoryview] = field(default_factory=list)
    chunks: list[tuple[int, _ChunkRecord]] = field(default_factory=list)  # (number, chunk)
    size: int = 0


def _indexed(batch: _Batch) -> tuple[bytes, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The batch's bytes joined, its chunks' start offsets in them, and every indexed
    message's offset, channel id and chunk number (within the batch), in offset order."""
    data = b"".join(batch.datas)
    sizes = np.array([len(d) for d in batch.datas], np.int64)
    starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    views = [v for _, c in batch.chunks for _, v in c.indexes]
    per_index = [len(v) // 16 for v in views]
    cids = np.repeat(np.array([cid for _, c in batch.chunks for cid, _ in c.indexes], np.int64), per_index)
    chunk_of = np.repeat(np.arange(len(batch.chunks)), [sum(len(v) // 16 for _, v in c.indexes) for _, c in batch.chunks])
    offs = np.frombuffer(b"".join(views), "<u8").reshape(-1, 2)[:, 1].astype(np.int64)
    if (offs < 0).any() or (offs + RECORD.itemsize > sizes[chunk_of]).any():
        raise _NotClean("message indexes out of the chunk")
    offs = offs + starts[chunk_of]
    order = np.argsort(offs, kind="stable")
    return data, starts, offs[order], cids[order], chunk_of[order]


def _gaps(starts: np.ndarray, stops: np.ndarray, offs: np.ndarray, ends: np.ndarray, chunk_of: np.ndarray) -> list[tuple[int, int]]:
    """Byte ranges of the chunks that no indexed message covers (chunk-local record runs)."""
    first = np.ones(offs.size, bool)
    first[1:] = chunk_of[1:] != chunk_of[:-1]
    before = np.where(first, starts[chunk_of], np.concatenate(([0], ends[:-1])))
    tail = starts.copy()
    last = np.flatnonzero(np.concatenate((chunk_of[1:] != chunk_of[:-1], [True]))) if offs.size else offs
    tail[chunk_of[last]] = ends[last]
    a, b = np.concatenate((before, tail)), np.concatenate((offs, stops))
    keep = a < b
    return list(zip(a[keep].tolist(), b[keep].tolist()))


def _located(scan: _Scan, batch: _Batch) -> MessageBlock:
    """The batch's messages from the indexes, checked against the bytes: every record an
    index lists is a message of that channel inside its chunk, none overlap, and the bytes
    between them hold no message (only Schema or Channel records, registered)."""
    data, starts, offs, cids, chunk_of = _indexed(batch)
    arr = np.frombuffer(data, dtype=np.uint8)
    stops = starts + np.array([len(d) for d in batch.datas], np.int64)
    rec = gather_as(arr, offs, RECORD)[:, 0]   # the 31-byte message record headers
    length = rec["length"].astype(np.int64)
    ends = offs + 9 + length
    if (rec["op"] != _MESSAGE).any() or (rec["channel"] != cids).any() or (length < 22).any() \
            or (ends > stops[chunk_of]).any() or (ends[:-1] > offs[1:]).any():
        raise _NotClean("message indexes disagree with the chunk")
    for a, b in _gaps(starts, stops, offs, ends, chunk_of):
        records, error = _walk(data, a, b)
        if error or _messages_from_walk(scan, data, records):
            raise _NotClean("messages the indexes do not list")
    (n0, c0), (n1, c1) = batch.chunks[0], batch.chunks[-1]
    origin = f"Chunk #{n0} at byte {c0.position}" + (f" to Chunk #{n1} at byte {c1.position}" if n1 != n0 else "")
    return MessageBlock(buffer=arr, channel_id=rec["channel"].astype(np.int64), log_time_ns=rec["log_time"].astype(np.int64),
                        payload_start=offs + RECORD.itemsize, payload_length=length - 22, origin=origin, position=c0.position)


def _decode_chunks(scan: _Scan, layout: _Layout, decode: Callable[[MessageBlock, dict, dict], Any],
                   done: Callable[[int], None]) -> tuple[list[Any], int, int]:
    """Decode the chunks in batches: (decode's results, messages, chunks without a CRC);
    ``done(end)`` is told after each batch that the file's bytes before ``end`` are read."""
    results, batch, messages, unchecked = [], _Batch(), 0, 0

    def release() -> None:
        nonlocal batch, messages
        block = _located(scan, batch)
        last = batch.chunks[-1][1]
        batch = _Batch()
        done(last.position + 9 + len(last.body))
        if not block.channel_id.size:
            return
        if not _known(scan, block):
            raise _NotClean("a channel without its Channel or Schema record")
        messages += block.channel_id.size
        results.append(decode(block, dict(scan.schemas), dict(scan.channels)))

    for number, chunk in enumerate(layout.chunks, 1):
        data, has_crc = _decompress(chunk.body)  # _Damaged: the scanner reports it
        unchecked += not has_crc
        batch.datas.append(data)
        batch.chunks.append((number, chunk))
        batch.size += len(data)
        if batch.size >= BATCH_BYTES:
            release()
    if batch.chunks:
        release()
    return results, messages, unchecked


def _forget(mapped: mmap.mmap, end: int) -> None:
    """Drop the mapped file's pages before byte ``end`` from the process's resident memory
    (they are read again if touched): the compressed chunks of a long log otherwise stay
    resident until the whole file is decoded (57 MiB for a 240 s 1 kHz log)."""
    if hasattr(mmap, "MADV_DONTNEED"):
        mapped.madvise(mmap.MADV_DONTNEED, 0, end - end % mmap.PAGESIZE)


def scan_clean(path: str, decode: Callable[[MessageBlock, dict, dict], Any]) -> tuple[list[Any], ReadReport, list[str], dict[int, Channel], dict[int, Schema]] | None:
    """Read an undamaged, indexed MCAP file fast; None if it needs the recovering scanner.

    Parameters and results as for :func:`hopperid.ingest.recover.scan_mcap`, which gives
    the same results for every file this function reads.
    """
    scan = _Scan(path=str(path))
    with open(path, "rb") as f:
        if os.fstat(f.fileno()).st_size == 0:
            return None
        mapped = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)  # closed once unused
    try:
        layout = _layout(scan, memoryview(mapped))
        _check_summary(layout)
        results, messages, unchecked = _decode_chunks(scan, layout, decode, functools.partial(_forget, mapped))
    except HopperidError:   # decode's own error (a malformed JSON block): the scanner would raise it again
        raise
    except (_NotClean, _Damaged, McapError, struct.error, UnicodeDecodeError, ValueError, EOFError):
        return None
    if messages == 0 or (layout.statistics_count >= 0 and layout.statistics_count != messages):
        return None
    warnings = [f"{path}: {unchecked} chunks have no CRC: their contents could not be verified"] if unchecked else []
    return results, ReadReport(source=str(path), messages_read=messages), warnings, scan.channels, scan.schemas
