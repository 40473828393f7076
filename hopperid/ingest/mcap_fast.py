"""The fast path for an undamaged, indexed MCAP file (the common case).

The top-level records are walked with ``struct`` (a few hundred chunks and message
indexes, not one step per message; chunk bodies are skipped), then each chunk is read,
decompressed and CRC-checked, and its messages are located from the chunk's MessageIndex
records, checked against the bytes with numpy in one gather per chunk (opcode, length,
channel and log time of every message record). Batches of chunks are then handed to the
decoder as :class:`~hopperid.ingest.recover.MessageBlock` s, as the recovering scanner
does.

Anything unusual (a record cut short, an invalid opcode, messages outside chunks, a chunk
without message indexes or whose indexes disagree with its bytes, a chunk that does not
decompress or whose CRC does not match, a summary or statistics record that disagrees
with the chunks, a channel without its Channel record) makes :func:`scan_clean` return
None: the caller then reads the file with :func:`hopperid.ingest.recover.scan_mcap`,
which reports and counts the damage. A file read here is undamaged and complete, so its
:class:`ReadReport` is the plain one the scanner gives a clean file.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, BinaryIO

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Schema

from hopperid.ingest.cut_chunk import CODECS, codec
from hopperid.ingest.recording import ReadReport
from hopperid.ingest.recover import MAGIC, MessageBlock, _Damaged, _known, _merge, _messages_from_walk, _parse_index, _register, _Scan, _walk

try:  # ISA-L's crc32 (the same CRC-32 as zlib's) is about 5x faster
    from isal.isal_zlib import crc32
except ImportError:  # pragma: no cover - isal is a dependency; zlib gives the same values
    from zlib import crc32

#: One message record's header: opcode, record length, channel id, sequence, log and
#: publish times (packed, 31 bytes; the payload follows).
RECORD = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])
#: Decompressed bytes decoded at once (several chunks joined): fewer, larger numpy steps.
BATCH_BYTES = 4 * 2**20
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _INDEX, _CHUNK_INDEX, _STATS, _FOOTER = 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x0B, 0x02


class _NotClean(Exception):
    """Internal: the file needs the recovering scanner."""


@dataclass
class _ChunkRecord:
    position: int
    length: int  # of the body [bytes]
    indexes: list[tuple[int, np.ndarray]] = field(default_factory=list)


@dataclass
class _Layout:
    chunks: list[_ChunkRecord] = field(default_factory=list)
    summary_chunks: dict[int, int] = field(default_factory=dict)
    statistics_count: int = -1


def _top_record(scan: _Scan, layout: _Layout, op: int, body: bytes, pos: int, open_chunk: bool) -> None:
    if op == _MESSAGE or op == 0 or 0x10 <= op < 0x80:
        raise _NotClean(f"record {op:#04x} at byte {pos}")
    if op == _INDEX and open_chunk:
        layout.chunks[-1].indexes.append(_parse_index(body))
    elif op in (_SCHEMA, _CHANNEL):
        _register(scan, op, body)
    elif op == _CHUNK_INDEX:
        start, length = struct.unpack_from("<QQ", body, 16)
        layout.summary_chunks[start] = length
    elif op == _STATS:
        (layout.statistics_count,) = struct.unpack_from("<Q", body, 0)


def _layout(scan: _Scan, f: BinaryIO, size: int) -> _Layout:
    """Walk the top-level records from the magic to the footer, reading every body but the
    chunks' (schemas and channels are registered into ``scan``); raises
    :class:`_NotClean` on anything unusual."""
    head = f.read(8)
    f.seek(max(size - 8, 0))
    if size < 8 + 9 + 20 + 8 or head != MAGIC or f.read(8) != MAGIC:
        raise _NotClean("no MCAP magic at both ends")
    layout, pos, open_chunk = _Layout(), 8, False
    f.seek(pos)
    while True:
        header = f.read(9)
        if pos + 9 > size - 8 or len(header) < 9:
            raise _NotClean("no footer")
        op, length = header[0], struct.unpack_from("<Q", header, 1)[0]
        end = pos + 9 + length
        if end > size - 8:
            raise _NotClean(f"record at byte {pos} runs past the end")
        if op == _FOOTER:
            if end != size - 8:
                raise _NotClean("footer not at the end")
            return layout
        if op == _CHUNK:
            layout.chunks.append(_ChunkRecord(pos, length))
            f.seek(end)
        else:
            _top_record(scan, layout, op, f.read(length), pos, open_chunk)
        open_chunk = op == _CHUNK or (open_chunk and op == _INDEX)
        pos = end


def _check_summary(layout: _Layout) -> None:
    walked = {c.position: c.length + 9 for c in layout.chunks}
    if any(walked.get(start) != length for start, length in layout.summary_chunks.items()):
        raise _NotClean("the summary's chunk index disagrees with the chunks")


def _inflate(body: bytes) -> tuple[bytes, bool]:
    """A chunk record's decompressed records, size- and CRC-checked; and whether it has a CRC.

    Body layout: message start/end time, uncompressed size (u64 each), CRC (u32),
    compression (u32 length + string), records (u64 length + bytes).
    """
    usize, crc, clen = struct.unpack_from("<QII", body, 16)
    compression = body[32: 32 + clen].decode()
    (dlen,) = struct.unpack_from("<Q", body, 32 + clen)
    raw = memoryview(body)[40 + clen: 40 + clen + dlen]
    if 40 + clen + dlen > len(body) or compression not in ("", *CODECS):
        raise _NotClean("chunk records past the record, or an unknown compression")
    try:
        if compression == "zstd":
            data = codec("zstd").ZstdDecompressor().decompress(raw, max_output_size=usize)
        else:
            data = codec("lz4").decompress(raw) if compression == "lz4" else bytes(raw)
    except ImportError:
        raise
    except Exception as exc:  # zstandard.ZstdError, lz4's RuntimeError: the scanner reports it
        raise _NotClean(str(exc)) from None
    if len(data) != usize or (crc and crc32(data) != crc):
        raise _NotClean("chunk size or CRC mismatch")
    return data, bool(crc)


def _record_windows(arr: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """The 31-byte message record headers at ``offsets`` (all in range), as :data:`RECORD`."""
    windows = np.lib.stride_tricks.as_strided(arr, shape=(arr.size - RECORD.itemsize + 1, RECORD.itemsize), strides=(1, 1), writeable=False)
    return windows[offsets].view(RECORD)[:, 0]


def _indexed_block(scan: _Scan, chunk: _ChunkRecord, body: bytes, number: int) -> tuple[MessageBlock, bool]:
    """The chunk's messages from its indexes, checked against its bytes; and whether it has a CRC."""
    data, has_crc = _inflate(body)
    arr = np.frombuffer(data, dtype=np.uint8)
    if not chunk.indexes:
        raise _NotClean("a chunk without message indexes")
    offs = np.concatenate([o for _, o in chunk.indexes]).astype(np.int64)
    cids = np.repeat(np.array([c for c, _ in chunk.indexes], np.int64), [o.size for _, o in chunk.indexes])
    order = np.argsort(offs, kind="stable")
    offs, cids = offs[order], cids[order]
    if offs.size == 0 or offs[0] < 0 or offs[-1] + RECORD.itemsize > arr.size:
        raise _NotClean("message indexes out of the chunk")
    rec = _record_windows(arr, offs)
    length = rec["length"].astype(np.int64)
    ends = offs + 9 + length
    if (rec["op"] != _MESSAGE).any() or (rec["channel"] != cids).any() or (length < 22).any() \
            or ends[-1] > arr.size or (ends[:-1] > offs[1:]).any():
        raise _NotClean("message indexes disagree with the chunk")
    starts, stops = np.concatenate(([0], ends)), np.concatenate((offs, [arr.size]))
    for a, b in zip(*(x[starts < stops].tolist() for x in (starts, stops))):  # bytes no index covers
        records, error = _walk(data, a, b)
        if error or _messages_from_walk(scan, data, records):
            raise _NotClean("messages the indexes do not list")
    block = MessageBlock(buffer=arr, channel_id=rec["channel"].astype(np.int64), log_time_ns=rec["log_time"].astype(np.int64),
                         payload_start=offs + RECORD.itemsize, payload_length=length - 22,
                         origin=f"Chunk #{number} at byte {chunk.position}", position=chunk.position)
    return block, has_crc


def _decode_chunks(scan: _Scan, layout: _Layout, f: BinaryIO, decode: Callable[[MessageBlock, dict, dict], Any]) -> tuple[list[Any], int, int]:
    """Decode the chunks in batches: (decode's results, messages, chunks without a CRC)."""
    results, queued, messages, unchecked = [], [], 0, 0

    def release() -> None:
        block = _merge(queued)
        queued.clear()
        if not _known(scan, block):
            raise _NotClean("a channel without its Channel or Schema record")
        results.append(decode(block, dict(scan.schemas), dict(scan.channels)))

    for number, chunk in enumerate(layout.chunks, 1):
        f.seek(chunk.position + 9)
        block, has_crc = _indexed_block(scan, chunk, f.read(chunk.length), number)
        messages += block.channel_id.size
        unchecked += not has_crc
        queued.append(block)
        if sum(b.buffer.size for b in queued) >= BATCH_BYTES:
            release()
    if queued:
        release()
    return results, messages, unchecked


def scan_clean(path: str, decode: Callable[[MessageBlock, dict, dict], Any]) -> tuple[list[Any], ReadReport, list[str], dict[int, Channel], dict[int, Schema]] | None:
    """Read an undamaged, indexed MCAP file fast; None if it needs the recovering scanner.

    Parameters and results as for :func:`hopperid.ingest.recover.scan_mcap`, which gives
    the same results for every file this function reads.
    """
    scan = _Scan(path=str(path))
    try:
        with open(path, "rb") as f:
            layout = _layout(scan, f, os.fstat(f.fileno()).st_size)
            _check_summary(layout)
            results, messages, unchecked = _decode_chunks(scan, layout, f, decode)
    except (_NotClean, _Damaged, McapError, struct.error, UnicodeDecodeError, ValueError, EOFError):
        return None
    if messages == 0 or (layout.statistics_count >= 0 and layout.statistics_count != messages):
        return None
    warnings = [f"{path}: {unchecked} chunks have no CRC: their contents could not be verified"] if unchecked else []
    return results, ReadReport(source=str(path), messages_read=messages), warnings, scan.channels, scan.schemas
