"""The fast path for clean MCAP files (``ingest.mcap_fast``) against the recovering scanner.

Files from mcap's own writer with other chunk sizes, compressions, without CRCs, message
indexes or chunks, and with another message order, are read both ways: the fast path must
give the very same Recording where it applies, and hand every other file (and every
damaged one) to the scanner, which counts the damage.
"""

from __future__ import annotations

import dataclasses
import struct
import warnings

import numpy as np
import pytest
from mcap.writer import CompressionType, IndexType, Writer

from hopperid.ingest import mcap_file, read_log
from hopperid.ingest.mcap_fast import scan_clean
from hopperid.ingest.ros2 import encode_cdr
from hopperid.ingest.writers import ROS2MSG
from tests.ingest.rig_files import synthetic_recording

WRITERS = {  # name: (Writer options, the fast path applies, time-ordered messages)
    "zstd, 1 MiB chunks": ({}, True, True),
    "lz4, 4 KiB chunks": ({"compression": CompressionType.LZ4, "chunk_size": 4096}, True, True),
    "no compression, no CRC": ({"compression": CompressionType.NONE, "enable_crcs": False, "chunk_size": 20000}, True, True),
    "topic after topic": ({"chunk_size": 8192}, True, False),
    "no message indexes": ({"index_types": IndexType.NONE, "chunk_size": 8192}, False, True),
    "no chunks": ({"use_chunking": False}, False, True),
    "no summary": ({"repeat_channels": False, "repeat_schemas": False, "use_statistics": False, "use_summary_offsets": False,
                    "index_types": IndexType.MESSAGE}, True, True),
}


def _write(path, options: dict, time_ordered: bool) -> None:
    rec = synthetic_recording(samples=700)
    with open(path, "wb") as f:
        w = Writer(f, **options)
        w.start("ros2", "test")
        events = []
        for s in rec.streams:
            sid = w.register_schema(s.message_type, "ros2msg", ROS2MSG[s.message_type].encode())
            cid = w.register_channel(s.topic, "cdr", sid)
            rows = encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values, f"frame{cid}")
            events += [(int(t), cid, i, row.tobytes()) for i, (t, row) in enumerate(zip(s.stamp_ns.tolist(), rows))]
        for t, cid, i, data in sorted(events) if time_ordered else events:
            w.add_message(cid, log_time=t, data=data, publish_time=t, sequence=i)
        w.finish()


def _same(a, b) -> None:
    assert a.warnings == b.warnings and a.reads == b.reads and a.history == b.history
    assert len(a.streams) == len(b.streams)
    for x, y in zip(a.streams, b.streams):
        for f in dataclasses.fields(x):
            u, v = getattr(x, f.name), getattr(y, f.name)
            assert (np.array_equal(u, v) and u.dtype == v.dtype) if isinstance(u, np.ndarray) else u == v, f.name


@pytest.mark.parametrize("name", WRITERS)
def test_fast_path_equals_the_scanner(name, tmp_path, monkeypatch):
    options, fast, time_ordered = WRITERS[name]
    path = str(tmp_path / "log.mcap")
    _write(path, options, time_ordered)
    taken = scan_clean(path, lambda b, s, c: b.channel_id.size)
    assert (taken is not None) == fast
    if taken is not None:
        assert sum(taken[0]) == taken[1].messages_read == 4 * 700
    got = mcap_file.read_mcap(path)
    monkeypatch.setattr(mcap_file, "scan_clean", lambda *a: None)
    _same(got, mcap_file.read_mcap(path))
    assert got.reads[0].complete and got.reads[0].messages_read == 4 * 700
    assert any("have no CRC" in w for w in got.warnings) == (name == "no compression, no CRC")


def _records(data: bytes) -> dict[int, int]:
    """Top-level record opcode -> the byte offset of its last record (a walk from the magic)."""
    out, pos = {}, 8
    while pos + 9 <= len(data) - 8:
        out[data[pos]] = pos
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return out


def _damage(data: bytearray, how: str) -> bytearray:
    records = _records(bytes(data))
    if how == "cut":
        return data[: len(data) * 2 // 3]
    if how == "flipped byte in a chunk":
        data[records[0x06] + 200] ^= 0xFF
    elif how == "garbage opcode":
        data[records[0x06]] = 0x55
    elif how == "statistics count":
        data[records[0x0B] + 9] ^= 1  # the Statistics record's message count
    return data


@pytest.mark.parametrize("how", ["cut", "flipped byte in a chunk", "garbage opcode", "statistics count"])
def test_damage_goes_to_the_scanner(how, tmp_path):
    path = tmp_path / "log.mcap"
    _write(str(path), {"compression": CompressionType.NONE, "chunk_size": 8192}, True)
    path.write_bytes(bytes(_damage(bytearray(path.read_bytes()), how)))
    assert scan_clean(str(path), lambda b, s, c: None) is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = read_log(path)
    assert rec.warnings  # the scanner says what it found
    assert rec.reads[0].complete == (how == "statistics count")


def test_threads_reading_at_once_read_what_one_reads(tmp_path):
    """Each thread decompresses with its own zstd context (a context serves one thread at a
    time), as when a threaded Dask campaign reads several logs at once."""
    from concurrent.futures import ThreadPoolExecutor

    paths = []
    for k in range(4):
        paths.append(str(tmp_path / f"log{k}.mcap"))
        _write(paths[-1], {"chunk_size": 4096}, True)
    alone = mcap_file.read_mcap(paths[0])
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(mcap_file.read_mcap, paths * 3))
    for got in together:
        assert got.reads[0].complete and got.reads[0].messages_read == 4 * 700
        assert all(np.array_equal(a.values, b.values) for a, b in zip(got.streams, alone.streams))


@pytest.mark.parametrize("name", ["lz4, 4 KiB chunks", "no compression, no CRC", "topic after topic"])
@pytest.mark.parametrize("scanner", [False, True])
def test_parts_joined_as_they_come_equal_those_joined_at_the_end(name, scanner, tmp_path, monkeypatch):
    """A topic's parts are joined into blocks once they hold JOIN_BYTES (a long log's
    memory): with small batches and blocks of a few parts, on both paths, the Recording is
    the one of joining every part at the end."""
    options, _, time_ordered = WRITERS[name]
    path = str(tmp_path / "log.mcap")
    _write(path, options, time_ordered)
    for scanner_module in ("mcap_fast", "recover"):
        monkeypatch.setattr(f"hopperid.ingest.{scanner_module}.BATCH_BYTES", 4096)
    if scanner:
        monkeypatch.setattr(mcap_file, "scan_clean", lambda *a: None)
    joined = []
    real_concat = mcap_file._concat_parts   # every join of parts of one layout
    monkeypatch.setattr(mcap_file, "_concat_parts", lambda parts: joined.append(len(parts)) or real_concat(parts))
    monkeypatch.setattr(mcap_file, "JOIN_BYTES", 2**62)
    at_the_end = mcap_file.read_mcap(path)
    assert len(joined) == 4 and min(joined) > 3   # each topic's parts, once
    joined.clear()
    monkeypatch.setattr(mcap_file, "JOIN_BYTES", 3000)
    as_they_come = mcap_file.read_mcap(path)
    assert len(joined) > 2 * 4   # blocks joined along the way, then each topic's blocks
    _same(as_they_come, at_the_end)
    assert as_they_come.reads[0].messages_read == 4 * 700
