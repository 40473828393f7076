"""A linear MCAP scanner that keeps every complete message before any damage.

The scanner walks the top-level records from the start of the file without needing the
summary; it decompresses each chunk, checks its CRC, and locates the message records of
the chunk with numpy from the chunk's MessageIndex records (walking the records by hand
only where an index is missing or does not cover the chunk). A record cut short, an
impossible opcode or length, a chunk whose CRC does not match or that cannot be
decompressed stop the scan or skip the chunk, and are reported with their byte offset;
the decoders never see partial data.
"""

from __future__ import annotations

import os
import struct
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from io import BytesIO
from typing import Any

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Channel, Schema

from hopperid.errors import LogFormatError
from hopperid.ingest.cut_chunk import CODECS, codec, cut_chunk_data
from hopperid.ingest.recording import ReadReport

try:  # ISA-L's crc32 (the same CRC-32 as zlib's) is about 5x faster
    from isal.isal_zlib import crc32
except ImportError:  # pragma: no cover - isal is a dependency; zlib gives the same values
    from zlib import crc32

MAGIC = b"\x89MCAP0\r\n"
OPCODES = {
    0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message",
    0x06: "Chunk", 0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment",
    0x0A: "AttachmentIndex", 0x0B: "Statistics", 0x0C: "Metadata", 0x0D: "MetadataIndex",
    0x0E: "SummaryOffset", 0x0F: "DataEnd",
}
#: Decompressed bytes decoded at once (several chunks joined).
BATCH_BYTES = 2 * 2**20
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _INDEX, _STATS, _FOOTER = 0x03, 0x04, 0x05, 0x06, 0x07, 0x0B, 0x02


class _Damaged(Exception):
    """Internal: a record that cannot be read (message says why; ``record`` names it)."""

    def __init__(self, message: str, record: str = "", past_end: bool = False) -> None:
        super().__init__(message)
        self.record = record
        self.past_end = past_end


@dataclass(frozen=True)
class MessageBlock:
    """The message records of one chunk (or of a run of unchunked messages).

    Attributes
    ----------
    buffer : ndarray of uint8
        The (decompressed) bytes holding the records.
    channel_id, log_time_ns, payload_start, payload_length : ndarray, shape (messages,)
        Per message, in file order; ``payload_start`` indexes ``buffer``.
    origin : str
        e.g. ``"Chunk #3 at byte 1234"``.
    position : int
        Byte offset of its (first) record in the file: blocks are decoded in this order.
    """

    buffer: np.ndarray
    channel_id: np.ndarray
    log_time_ns: np.ndarray
    payload_start: np.ndarray
    payload_length: np.ndarray
    origin: str
    position: int = 0


@dataclass
class _Scan:
    path: str
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    results: list[Any] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    messages: int = 0
    lost: int = 0
    damaged: bool = False
    complete: bool = False
    stop: tuple[int, str, str] = (-1, "", "")
    statistics_count: int = -1
    data_end: bool = False
    chunk_offsets: set[int] = field(default_factory=set)
    lost_exact: bool = False
    bad_chunks: dict[int, int] = field(default_factory=dict)
    expected_chunks: dict[int, int] = field(default_factory=dict)
    cut_chunk: tuple[int, bytes] | None = None
    deferred: list[MessageBlock] = field(default_factory=list)
    queued: list[MessageBlock] = field(default_factory=list)
    unchecked: int = 0


def _gather_bytes(buf: np.ndarray, pos: np.ndarray, width: int) -> np.ndarray:
    """Bytes ``buf[pos:pos+width]`` per position, (len(pos), width); out-of-range bytes read as the last byte."""
    idx = np.asarray(pos, dtype=np.int64)[:, None] + np.arange(width, dtype=np.int64)
    return buf[np.clip(idx, 0, buf.size - 1)] if buf.size else np.zeros(idx.shape, np.uint8)


def gather_as(buf: np.ndarray, pos: np.ndarray, dtype: str | np.dtype, count: int = 1) -> np.ndarray:
    """``count`` consecutive little-endian ``dtype`` values at each byte position ``pos``.

    Gathers rows of a strided window view of the buffer (one fancy-indexing step per
    position, whatever the alignment); positions out of range read clipped bytes.

    Returns
    -------
    ndarray, shape (len(pos), count)
    """
    dt = np.dtype(dtype)
    width = dt.itemsize * count
    pos = np.asarray(pos, dtype=np.int64)
    if pos.size == 0:
        return np.zeros((0, count), dt)
    if pos.min() < 0 or pos.max() + width > buf.size:
        return _gather_bytes(buf, pos, width).view(dt).reshape(pos.size, count)
    windows = np.lib.stride_tricks.as_strided(buf, shape=(buf.size - width + 1, width), strides=(1, 1), writeable=False)
    return windows[pos].view(dt)


def _walk(buf: bytes, start: int, stop: int) -> tuple[list[tuple[int, int, int]], str]:
    """Records (opcode, offset, length) tiling ``buf[start:stop]``; the error text if they do not."""
    out, pos = [], start
    while pos < stop:
        if pos + 9 > stop:
            return out, f"record header cut at chunk byte {pos}"
        op = buf[pos]
        (length,) = struct.unpack_from("<Q", buf, pos + 1)
        if pos + 9 + length > stop:
            return out, f"record at chunk byte {pos} runs past the end ({length} bytes)"
        out.append((op, pos, length))
        pos += 9 + length
    return out, ""


def _register(scan: _Scan, op: int, body: bytes) -> None:
    stream = ReadDataStream(BytesIO(body))
    if op == _SCHEMA:
        s = Schema.read(stream)
        scan.schemas[s.id] = s
    else:
        c = Channel.read(stream)
        scan.channels[c.id] = c


def _messages_from_walk(scan: _Scan, buf: bytes, records: list[tuple[int, int, int]]) -> list[int]:
    """Register schema/channel records; return the offsets of message records."""
    offsets = []
    for op, off, length in records:
        if op in (_SCHEMA, _CHANNEL):
            _register(scan, op, buf[off + 9: off + 9 + length])
        elif op == _MESSAGE:
            if length < 22:
                raise _Damaged(f"message record at chunk byte {off} is too short ({length} bytes)")
            offsets.append(off)
    return offsets


def _indexed_offsets(scan: _Scan, data: bytes, arr: np.ndarray, indexes: list[tuple[int, np.ndarray]]) -> np.ndarray | None:
    """Message offsets from the chunk's indexes, checked against the bytes; None if they disagree."""
    if not indexes:
        return None
    offs = np.concatenate([o for _, o in indexes]).astype(np.int64)
    cids = np.concatenate([np.full(o.size, c, np.int64) for c, o in indexes])
    order = np.argsort(offs, kind="stable")
    offs, cids = offs[order], cids[order]
    if offs.size == 0 or offs[-1] + 31 > arr.size or offs[0] < 0:
        return None
    lengths = gather_as(arr, offs + 1, "<u8")[:, 0].astype(np.int64)
    ends = offs + 9 + lengths
    if (arr[offs] != _MESSAGE).any() or (gather_as(arr, offs + 9, "<u2")[:, 0] != cids).any():
        return None
    if (lengths < 22).any() or ends[-1] > arr.size or (ends[:-1] > offs[1:]).any():
        return None
    starts = np.concatenate(([0], ends))
    stops = np.concatenate((offs, [arr.size]))
    extra = []
    for a, b in zip(*(x[starts < stops] for x in (starts, stops))):  # bytes no index covers
        records, error = _walk(data, int(a), int(b))
        if error:
            return None
        extra += _messages_from_walk(scan, data, records)
    return np.sort(np.concatenate((offs, np.asarray(extra, np.int64)))) if extra else offs


_LOCAL = threading.local()  # each thread's zstd decompression context


def _zstd() -> Any:
    """This thread's zstd decompression context, reused for every chunk (making one per
    chunk costs more than decompressing a small chunk; a context serves one thread at a
    time). The module is looked up each time, so a missing package is always an
    ImportError (never damage)."""
    module = codec("zstd")
    if getattr(_LOCAL, "module", None) is not module:
        _LOCAL.module, _LOCAL.context = module, module.ZstdDecompressor()
    return _LOCAL.context


def _decompress(body: bytes | memoryview) -> tuple[bytes, bool]:
    """A chunk record's decompressed records, size- and CRC-checked; and whether it has a
    CRC. Raises :class:`_Damaged` (or ImportError for a missing decompressor).

    Body layout: message start/end time, uncompressed size (u64 each), CRC (u32),
    compression (u32 length + string), records (u64 length + bytes).
    """
    start, end, usize, crc = struct.unpack_from("<QQQI", body, 0)
    (clen,) = struct.unpack_from("<I", body, 28)
    compression = bytes(body[32: 32 + clen]).decode("utf-8", errors="replace")
    (dlen,) = struct.unpack_from("<Q", body, 32 + clen)
    if 40 + clen + dlen > len(body):
        raise _Damaged(f"chunk data length {dlen} exceeds the record")
    raw = body[40 + clen: 40 + clen + dlen]
    module = codec(compression) if compression in CODECS else None  # missing: not damage
    try:
        if compression == "zstd":
            data = _zstd().decompress(raw, max_output_size=usize)
        elif compression == "lz4":
            data = module.decompress(raw)
        elif compression == "":
            data = raw
        else:
            raise _Damaged(f"unsupported chunk compression {compression!r}")
    except _Damaged:
        raise
    except Exception as exc:  # zstandard.ZstdError, lz4 RuntimeError
        raise _Damaged(f"chunk cannot be decompressed ({type(exc).__name__}: {exc})") from None
    if len(data) != usize:
        raise _Damaged(f"chunk decompresses to {len(data)} bytes, header says {usize}")
    if crc and crc32(data) != crc:
        raise _Damaged(f"chunk CRC mismatch (stored {crc:#010x}, computed {crc32(data):#010x})")
    return data, bool(crc)


def _block(data: bytes, offsets: np.ndarray, origin: str, position: int = 0) -> MessageBlock:
    arr = np.frombuffer(data, dtype=np.uint8)
    offsets = np.asarray(offsets, dtype=np.int64)
    lengths = gather_as(arr, offsets + 1, "<u8")[:, 0].astype(np.int64)
    return MessageBlock(
        buffer=arr,
        channel_id=gather_as(arr, offsets + 9, "<u2")[:, 0].astype(np.int64),
        log_time_ns=gather_as(arr, offsets + 15, "<u8")[:, 0].astype(np.int64),
        payload_start=offsets + 31,
        payload_length=lengths - 22,
        origin=origin,
        position=position,
    )


def _chunk(scan: _Scan, body: bytes, origin: str, indexes: list[tuple[int, np.ndarray]],
           position: int = 0) -> MessageBlock | None:
    try:
        data, has_crc = _decompress(body)
        arr = np.frombuffer(data, dtype=np.uint8)
        offsets = _indexed_offsets(scan, data, arr, indexes)
        if offsets is None:
            records, error = _walk(data, 0, len(data))
            offsets = np.asarray(_messages_from_walk(scan, data, records), dtype=np.int64)
            if error:
                raise _Damaged(f"chunk records do not tile the chunk: {error}")
    except (_Damaged, McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
        known = sum(o.size for _, o in indexes)
        scan.lost = scan.lost + known if (indexes and scan.lost >= 0) else -1
        scan.damaged = True
        scan.warnings.append(f"{scan.path}: {origin}: {exc}; skipped its {known if indexes else 'unknown number of'} messages")
        scan.bad_chunks[position] = len(body)
        return None
    scan.unchecked += not has_crc
    return _block(data, offsets, origin, position)


def _known(scan: _Scan, block: MessageBlock) -> bool:
    """Every channel of the block has its Channel record (and Schema record, if any)."""
    for cid in np.unique(block.channel_id).tolist():
        channel = scan.channels.get(cid)
        if channel is None or (channel.schema_id != 0 and channel.schema_id not in scan.schemas):
            return False
    return True


def _merge(blocks: list[MessageBlock]) -> MessageBlock:
    """One block of several (their buffers joined, payload offsets shifted)."""
    if len(blocks) == 1:
        return blocks[0]
    shift = np.cumsum([0] + [b.buffer.size for b in blocks[:-1]])
    return MessageBlock(
        buffer=np.concatenate([b.buffer for b in blocks]),
        channel_id=np.concatenate([b.channel_id for b in blocks]),
        log_time_ns=np.concatenate([b.log_time_ns for b in blocks]),
        payload_start=np.concatenate([b.payload_start + k for b, k in zip(blocks, shift)]),
        payload_length=np.concatenate([b.payload_length for b in blocks]),
        origin=f"{blocks[0].origin} to {blocks[-1].origin}",
        position=blocks[0].position,
    )


def _release(scan: _Scan, decode: Callable[..., Any]) -> None:
    """Decode the queued blocks as one, now, or later if they use channels not yet seen
    (e.g. declared in a damaged chunk: the summary at the end repeats them). Order is kept."""
    if not scan.queued:
        return
    block, scan.queued = _merge(scan.queued), []
    if scan.deferred or not _known(scan, block):
        scan.deferred.append(block)
    else:
        scan.results.append((block.position, decode(block, scan.schemas, scan.channels)))


def _emit(scan: _Scan, block: MessageBlock | None, decode: Callable[..., Any]) -> None:
    """Queue a block; decode the queue once it holds ``BATCH_BYTES`` (fewer, larger numpy steps)."""
    if block is None or not block.channel_id.size:
        return
    scan.messages += int(block.channel_id.size)
    scan.queued.append(block)
    if sum(b.buffer.size for b in scan.queued) >= BATCH_BYTES:
        _release(scan, decode)


def _stop(scan: _Scan, pos: int, record: str, reason: str) -> None:
    scan.stop = (pos, record, reason)


def _parse_index(body: bytes) -> tuple[int, np.ndarray]:
    cid, nbytes = struct.unpack_from("<HI", body, 0)
    if 6 + nbytes > len(body) or nbytes % 16:
        raise _Damaged(f"message index of {nbytes} bytes does not fit its record")
    pairs = np.frombuffer(body, dtype="<u8", count=nbytes // 8, offset=6).reshape(-1, 2)
    return cid, pairs[:, 1].astype(np.int64)


@dataclass
class _Pending:
    """Unprocessed data: a chunk waiting for its message indexes, or loose messages."""

    chunk: bytes | None = None
    origin: str = ""
    position: int = 0
    indexes: list[tuple[int, np.ndarray]] = field(default_factory=list)
    loose: bytearray = field(default_factory=bytearray)
    loose_origin: str = ""
    loose_position: int = 0


def _flush(scan: _Scan, pending: _Pending, decode: Callable[..., Any]) -> None:
    if pending.chunk is not None:
        _emit(scan, _chunk(scan, pending.chunk, pending.origin, pending.indexes,
                           pending.position), decode)
    if pending.loose:
        data = bytes(pending.loose)
        records, _ = _walk(data, 0, len(data))
        _emit(scan, _block(data, np.asarray([r[1] for r in records], np.int64),
                           pending.loose_origin, pending.loose_position), decode)
    pending.chunk, pending.indexes, pending.loose = None, [], bytearray()


def _record(scan: _Scan, pending: _Pending, op: int, pos: int, header: bytes, body: bytes, n: int) -> None:
    """Handle one top-level record (the chunk is held until its indexes have been read)."""
    if op == _INDEX and pending.chunk is not None:
        pending.indexes.append(_parse_index(body))
        return
    if op == _MESSAGE:
        if len(body) < 22:
            raise _Damaged(f"message record of {len(body)} bytes is too short")
        if not pending.loose:
            pending.loose_origin, pending.loose_position = f"messages from byte {pos}", pos
        pending.loose += header + body
        return
    if op in (_SCHEMA, _CHANNEL):
        _register(scan, op, body)
    elif op == _CHUNK:
        pending.chunk, pending.origin, pending.position = body, f"Chunk #{n} at byte {pos}", pos
        scan.chunk_offsets.add(pos)
    elif op == _STATS:
        (scan.statistics_count,) = struct.unpack_from("<Q", body, 0)


def _next_header(f: Any, pos: int, size: int) -> tuple[int, int, bytes]:
    header = f.read(9)
    if len(header) < 9:
        raise _Damaged(f"file ends at byte {size} without a footer", "end of file")
    op, length = header[0], struct.unpack_from("<Q", header, 1)[0]
    if op == 0 or 0x10 <= op < 0x80:
        raise _Damaged(f"invalid record opcode {op:#04x} (garbage?)", f"record {op:#04x}")
    if pos + 9 + length > size:
        raise _Damaged(f"{OPCODES.get(op, 'record')} record of {length} bytes runs past the end of the file ({size} bytes): file cut short?", OPCODES.get(op, "record"),
                       past_end=True)
    return op, length, header


def _header_at(scan: _Scan, f: Any, pos: int, size: int) -> tuple[int, int, bytes]:
    """The record header at ``pos``; where the summary indexes a chunk, a damaged opcode or
    length is replaced by the index's (the chunk is then read and checked as usual)."""
    expected = scan.expected_chunks.get(pos)
    if expected is None:
        return _next_header(f, pos, size)
    header = f.read(9)
    if len(header) == 9 and header[0] == _CHUNK and \
            struct.unpack_from("<Q", header, 1)[0] == expected - 9:
        return _CHUNK, expected - 9, header
    if pos + expected > size:
        raise _Damaged(f"the summary's chunk at byte {pos} runs past the end of the file", "Chunk",
                       past_end=True)
    scan.damaged = True
    got = f"opcode {header[0]:#04x}, length {struct.unpack_from('<Q', header, 1)[0]}" \
        if len(header) == 9 else "cut"
    scan.warnings.append(f"{scan.path}: record header at byte {pos} is damaged ({got}); the "
                         f"summary's chunk index has a chunk of {expected} bytes there: read "
                         "as that chunk")
    return _CHUNK, expected - 9, bytes([_CHUNK]) + struct.pack("<Q", expected - 9)


def _missed_before(scan: _Scan, pos: int) -> bool:
    """A chunk of the summary lies before ``pos`` and after the last chunk the walk saw."""
    last = max(scan.chunk_offsets, default=-1)
    return any(last < c < pos for c in scan.expected_chunks)


def _walk_file(scan: _Scan, f: Any, size: int, decode: Callable[..., Any]) -> None:
    pos, chunks, pending = 8, 0, _Pending()
    while True:
        name, op = "record", -1
        try:
            op, length, header = _header_at(scan, f, pos, size)
            name = OPCODES.get(op, f"record {op:#04x}")
            body = f.read(length)
            if op not in (_INDEX, _MESSAGE):
                _flush(scan, pending, decode)
            if op == _CHUNK and _missed_before(scan, pos):
                _release(scan, decode)   # a missed chunk goes between: keep the file order
            chunks += op == _CHUNK
            _record(scan, pending, op, pos, header, body, chunks)
        except (_Damaged, McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
            _flush(scan, pending, decode)
            name = getattr(exc, "record", "") or name
            if name == "Chunk" and getattr(exc, "past_end", False):
                f.seek(pos + 9)
                scan.cut_chunk = (pos, f.read())
            _stop(scan, pos, name if name != "Chunk" else f"Chunk #{chunks + (op != _CHUNK)}", str(exc))
            return
        pos += 9 + length
        scan.data_end = scan.data_end or op == 0x0F
        if op == _FOOTER:
            scan.complete = f.read(8) == MAGIC
            if not scan.complete:
                _stop(scan, pos, "Footer", "no MCAP magic after the footer")
            return


@dataclass(frozen=True)
class _Summary:
    """What the summary section at the end of the file says (found from the footer)."""

    chunk_indexes: tuple[Any, ...]
    message_count: int


def _summary_records(scan: _Scan, data: bytes) -> _Summary:
    from mcap.records import ChunkIndex

    records, _ = _walk(data, 0, len(data))
    indexes, count = [], -1
    for op, off, length in records:
        body = data[off + 9: off + 9 + length]
        try:
            if op == 0x08:
                indexes.append(ChunkIndex.read(ReadDataStream(BytesIO(body))))
            elif op == _STATS:
                (count,) = struct.unpack_from("<Q", body, 0)
            elif op in (_SCHEMA, _CHANNEL):
                _register(scan, op, body)
        except (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError):
            continue
    return _Summary(tuple(sorted(indexes, key=lambda c: c.chunk_start_offset)), count)


def read_summary(scan: _Scan, f: Any, size: int) -> _Summary | None:
    """The summary section, located from the footer at the end of the file (None if absent).

    It survives damage earlier in the file: its chunk indexes locate every chunk and its
    Statistics record counts every message, so the messages lost can be counted exactly.
    """
    if size < 8 + 37 + 8:
        return None
    f.seek(size - 37)
    tail = f.read(37)
    if tail[29:] != MAGIC or tail[0] != _FOOTER or struct.unpack_from("<Q", tail, 1)[0] != 20:
        return None
    (start,) = struct.unpack_from("<Q", tail, 9)
    (crc,) = struct.unpack_from("<I", tail, 25)
    if not 8 <= start < size - 37:
        return None
    f.seek(start)
    data = f.read(size - 37 - start)
    if crc and crc32(data + tail[:25]) != crc:
        scan.warnings.append(f"{scan.path}: the summary section's CRC does not match "
                             f"(stored {crc:#010x}): its chunk index and counts are not used")
        return None
    summary = _summary_records(scan, data)
    return summary if summary.chunk_indexes or summary.message_count >= 0 else None


def _indexes_at(f: Any, offsets: dict[int, int]) -> list[tuple[int, np.ndarray]]:
    out = []
    size = os.fstat(f.fileno()).st_size
    for offset in offsets.values():
        if offset + 9 > size:  # a damaged offset (seeking far past the end fails)
            continue
        f.seek(offset)
        header = f.read(9)
        if len(header) < 9 or header[0] != _INDEX:
            continue
        try:
            length = min(struct.unpack_from("<Q", header, 1)[0], os.fstat(f.fileno()).st_size)  # a damaged length
            out.append(_parse_index(f.read(length)))
        except (_Damaged, struct.error, ValueError):
            continue
    return out


def _resync(scan: _Scan, f: Any, summary: _Summary, decode: Callable[..., Any]) -> None:
    """Read every chunk the summary indexes but the linear walk did not reach (after a
    damaged record) or did not see as a chunk (a damaged opcode); count what is lost."""
    for n, ci in enumerate(summary.chunk_indexes, 1):
        off = ci.chunk_start_offset
        if off in scan.chunk_offsets and scan.bad_chunks.get(off, ci.chunk_length - 9) == \
                ci.chunk_length - 9:
            continue
        scan.damaged = True
        origin = f"Chunk #{n} at byte {ci.chunk_start_offset} (found from the summary's chunk index)"
        if off + 9 > os.fstat(f.fileno()).st_size:  # a damaged offset: its messages count as lost
            scan.warnings.append(f"{scan.path}: {origin}: past the end of the file, not read")
            continue
        f.seek(off + 9)
        body = f.read(max(min(ci.chunk_length, os.fstat(f.fileno()).st_size) - 9, 0))  # a damaged length
        indexes = _indexes_at(f, ci.message_index_offsets)
        block = _chunk(scan, body, origin, indexes, off) if len(body) >= 40 else None
        if block is not None:
            scan.warnings.append(f"{scan.path}: {origin}: read again with the length the "
                                 f"index gives; {block.channel_id.size} messages recovered")
        _emit(scan, block, decode)
    if summary.message_count >= 0:
        scan.lost = summary.message_count - scan.messages
        scan.lost_exact = scan.lost >= 0
        if scan.lost < 0 or (scan.lost and not scan.damaged and scan.complete):
            scan.warnings.append(f"{scan.path}: the statistics record counts "
                                 f"{summary.message_count} messages, {scan.messages} were read"
                                 + (" from a file found whole: the record is wrong, nothing "
                                    "counts as lost" if scan.lost > 0 else ""))
            scan.lost, scan.lost_exact = 0, scan.lost > 0


def _partial_chunk(scan: _Scan, pos: int, body: bytes) -> MessageBlock | None:
    """The complete message records at the start of a chunk cut short by the end of the file."""
    origin = f"Chunk #{len(scan.chunk_offsets) + 1} at byte {pos}"
    try:
        data = cut_chunk_data(body)
        records, _ = _walk(data, 0, len(data))
        offsets = np.asarray(_messages_from_walk(scan, data, records), dtype=np.int64)
    except ImportError:
        raise  # a missing decompressor is the environment's fault, not the file's
    except Exception as exc:  # zstandard.ZstdError, lz4 RuntimeError, a damaged header  # noqa: BLE001
        scan.warnings.append(f"{scan.path}: {origin} is cut short and cannot be decompressed "
                             f"({type(exc).__name__}: {exc})")
        return None
    if offsets.size:
        scan.warnings.append(f"{scan.path}: {origin} is cut short: {offsets.size} complete "
                             f"messages decompressed from its first {len(body)} bytes (not "
                             "CRC-checked: the CRC covers the whole chunk)")
    return _block(data, offsets, origin, pos)      # placed by its byte, after the chunks before it


def _after_the_footer(scan: _Scan, f: Any, size: int) -> None:
    """Refuse a second recording after the first's end (two files concatenated: the
    second was ignored, the file called complete); other bytes there are damage."""
    if not scan.complete:
        return
    end = f.tell()
    if end >= size:
        return
    if f.read(len(MAGIC)) == MAGIC:
        raise LogFormatError(
            f"{scan.path}: holds a second MCAP recording after the first ends at byte {end} "
            f"(of {size}): two files concatenated? Split them (the first is the file's "
            f"first {end} bytes) and read each")
    scan.complete = False
    _stop(scan, end, "Footer", f"{size - end} bytes follow the end of the recording")


def scan_mcap(path: str, decode: Callable[[MessageBlock, dict, dict], Any]) -> tuple[list[Any], ReadReport, list[str], dict[int, Channel], dict[int, Schema]]:
    """Walk an MCAP file linearly, calling ``decode(block, schemas, channels)`` per chunk.

    Parameters
    ----------
    path : str
    decode : callable
        Called with each :class:`MessageBlock` (in file order) and the schemas and
        channels registered so far; its results are returned in order.

    Returns
    -------
    results : list
        ``decode``'s results, one per block with messages.
    report : ReadReport
    warnings : list of str
    channels, schemas : dict
        Every channel and schema record seen, by id.

    Raises
    ------
    LogFormatError
        The file is not MCAP, or it is damaged and no message could be recovered.
    """
    size = os.path.getsize(path)
    scan = _Scan(path=str(path))
    with open(path, "rb") as f:
        if f.read(8) != MAGIC:
            raise LogFormatError(f"{path}: not an MCAP file (no MCAP magic at byte 0)")
        summary = read_summary(scan, f, size)
        scan.expected_chunks = {c.chunk_start_offset: c.chunk_length
                                for c in (summary.chunk_indexes if summary else ())}
        f.seek(8)
        _walk_file(scan, f, size, decode)
        _after_the_footer(scan, f, size)
        _release(scan, decode)
        if summary is not None:
            _resync(scan, f, summary, decode)
        elif scan.cut_chunk is not None:
            _emit(scan, _partial_chunk(scan, *scan.cut_chunk), decode)
    _release(scan, decode)
    scan.results += [(b.position, decode(b, scan.schemas, scan.channels)) for b in scan.deferred]
    scan.results = [r for _, r in sorted(scan.results, key=lambda pr: pr[0])]
    damaged = scan.damaged or not scan.complete
    if scan.unchecked:
        scan.warnings.append(f"{path}: {scan.unchecked} chunks have no CRC: their contents could not be verified")
    pos, record, reason = scan.stop
    if damaged and scan.messages == 0:
        raise LogFormatError(f"{path}: damaged MCAP file, no message recoverable: stopped at byte {pos} ({record}): {reason}" + "".join(f"; {w}" for w in scan.warnings))
    if pos >= 0:
        scan.warnings.append(f"{path}: reading stopped at byte {pos} ({record}): {reason}; recovered {scan.messages} messages")
    if scan.complete and scan.statistics_count >= 0 and scan.statistics_count != scan.messages and not scan.damaged:
        scan.warnings.append(f"{path}: statistics record counts {scan.statistics_count} messages, {scan.messages} were read")
    report = ReadReport(
        source=str(path), messages_read=scan.messages, messages_recovered=scan.messages if damaged else 0,
        complete=not damaged, stopped_at_byte=pos, stopped_at_record=record, reason=reason,
        messages_lost=scan.lost if scan.lost_exact else
        -1 if (not scan.complete and not scan.data_end) or scan.lost < 0 else scan.lost,
    )
    return scan.results, report, scan.warnings, scan.channels, scan.schemas
