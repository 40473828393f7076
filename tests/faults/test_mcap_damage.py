"""MCAP damage: every message that can be read is read, the rest counted exactly.

The oracle is the mcap library's view of the intact file (tests/ingest/test_recover.py's
chunk table). With the summary intact (a damaged record header in the data section), the
Statistics record gives the total, so ``messages_read + messages_lost`` must equal it and
``complete`` must be false; a cut file has no summary (lost: -1, unknown).
"""

from __future__ import annotations

import functools
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.errors import LogFormatError
from hopperid.ingest.mcap_file import read_mcap
from tests.ingest.rig_files import write_rig_file
from tests.faults.conftest import FAST, THOROUGH
from tests.ingest.test_recover import _chunks, _expected, _got



@functools.cache
def _file(chunk_size: int = 256 * 1024, compression: str = "zstd"):
    path = Path(tempfile.mkdtemp()) / "rig.mcap"
    write_rig_file(str(path), samples=700, seed=11, chunk_size=chunk_size,
                   compression=compression)
    chunks = _chunks(path)
    assert len(chunks) >= 4
    return path.read_bytes(), chunks


def _read(tmp_path: Path, data: bytes):
    path = tmp_path / "damaged.mcap"
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_mcap(str(path))


def _total(chunks) -> int:
    return sum(len(v) for *_, t in chunks for v in t.values())


@FAST
@given(which=st.integers(0, 10**6), byte=st.integers(0, 8), value=st.integers(1, 255))
def test_damaged_chunk_header_is_recovered_or_counted(tmp_path, which, byte, value):
    """A flipped opcode or length byte of any chunk record: the summary's chunk index
    finds that chunk and every later one; nothing is lost unaccounted, nothing invented."""
    data, chunks = _file()
    k = which % len(chunks)
    damaged = bytearray(data)
    damaged[chunks[k][0] + byte] ^= value
    rec = _read(tmp_path, bytes(damaged))
    report = rec.reads[0]
    got, truth = _got(rec), _expected(chunks, lambda j: True)
    assert all(set(v) <= set(truth[t]) for t, v in got.items())
    assert not report.complete
    assert report.messages_lost >= 0
    assert report.messages_read + report.messages_lost == _total(chunks)
    assert report.messages_read == sum(len(v) for v in got.values())
    assert got == _expected(chunks, lambda j: True)    # the header only: all recoverable


@FAST
@given(which=st.integers(0, 10**6), where=st.floats(0.0, 0.999))
def test_flipped_chunk_data_loses_exactly_that_chunk(tmp_path, which, where):
    data, chunks = _file()
    k = which % len(chunks)
    _, _, a, b, _ = chunks[k]
    damaged = bytearray(data)
    damaged[a + int(where * (b - a))] ^= 0xFF
    rec = _read(tmp_path, bytes(damaged))
    report = rec.reads[0]
    assert _got(rec) == _expected(chunks, lambda j: j != k)
    assert report.messages_lost == sum(len(v) for v in chunks[k][4].values())
    assert not report.complete


def _cut_inside_a_chunk(tmp_path, fraction, compression, which):
    """Streaming decompression of the cut chunk: its complete messages, after those of
    the chunks before it, each stream's stamps increasing (a killed logger)."""
    data, chunks = _file(compression=compression)
    k = which % len(chunks)
    start, end = chunks[k][0], chunks[k][1]
    cut = start + 9 + int(fraction * (end - start - 9))
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rec = read_mcap(str(path))
        except LogFormatError as exc:        # too little of the first chunk to decode
            assert k == 0 and "cut.mcap" in str(exc)
            return
    before = _expected(chunks, lambda j: j < k)
    inside = chunks[k][4]
    for stream in rec.streams:
        stamps = stream.stamp_ns.tolist()
        n_before = len(before.get(stream.topic, ()))
        assert stamps[:n_before] == sorted(before.get(stream.topic, ()))   # in file order
        assert stamps[n_before:] == sorted(inside.get(stream.topic, ()))[: len(stamps) - n_before]
        assert np.all(np.diff(stream.stamp_ns) > 0), stream.topic
    assert rec.reads[0].messages_lost == -1 and not rec.reads[0].complete


CUT = given(fraction=st.floats(0.05, 0.95), compression=st.sampled_from(["zstd", "lz4", "none"]),
            which=st.integers(0, 10**6))
test_cut_inside_a_chunk_keeps_its_complete_messages_in_order = FAST(CUT(_cut_inside_a_chunk))
test_cut_inside_a_chunk_thorough = pytest.mark.slow(THOROUGH(CUT(_cut_inside_a_chunk)))


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_cut_inside_the_last_chunk_keeps_the_order(tmp_path, compression):
    """The commonest damage: the logger killed while writing its last chunk."""
    _cut_inside_a_chunk(tmp_path, 0.5, compression, len(_file(compression=compression)[1]) - 1)


def test_cut_in_the_middle_of_the_first_chunk_recovers_messages(tmp_path):
    data, chunks = _file()
    start, end = chunks[0][0], chunks[0][1]
    rec = _read(tmp_path, data[: (start + end) // 2])
    n = rec.reads[0].messages_read
    assert 0 < n < sum(len(v) for v in chunks[0][4].values())
    assert any("is cut short" in w and f"{n} complete messages" in w for w in rec.warnings)


def _cli(capsys, path) -> tuple[int, str]:
    from hopperid.cli import main

    code = main(["ingest", str(path), "--json"])
    return code, capsys.readouterr().err


def _any_byte(tmp_path, capsys, position, value, cut):
    """``hopperid ingest`` on a file cut or changed at any byte: exit 0 with the damage
    reported, or exit 2 with one line naming the file; never an exception."""
    data, _ = _file()
    pos = int(position * (len(data) - 1))
    damaged = bytearray(data[:pos] if cut else data)
    if not cut:
        damaged[pos] = value
    path = tmp_path / "any.mcap"
    path.write_bytes(bytes(damaged))
    code, err = _cli(capsys, path)
    assert code in (0, 2)
    if code == 2:
        assert err.count("\n") == 1 and "any.mcap" in err


ANY_BYTE = given(position=st.floats(0.0, 1.0), value=st.integers(0, 255), cut=st.booleans())
test_cli_on_any_damaged_byte_has_no_traceback = FAST(ANY_BYTE(_any_byte))
test_cli_on_any_damaged_byte_thorough = pytest.mark.slow(THOROUGH(ANY_BYTE(_any_byte)))
test_damaged_chunk_header_thorough = pytest.mark.slow(THOROUGH(
    given(which=st.integers(0, 10**6), byte=st.integers(0, 8), value=st.integers(1, 255))(
        test_damaged_chunk_header_is_recovered_or_counted.hypothesis.inner_test)))


def test_bundled_hammer_log_cut_by_a_killed_logger(tmp_path, capsys):
    """``head -c 1200000 hammer.mcap``: the cut chunk's messages come last (the bug: first,
    a negative duration, stamps going backward, identify refusing the recovered log)."""
    import json

    from hopperid.cli import main
    from tests.faults.conftest import DATA

    cut = tmp_path / "cut.mcap"
    cut.write_bytes((DATA / "logs" / "hammer.mcap").read_bytes()[:1_200_000])
    assert main(["ingest", str(cut), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert all(24.0 < s["duration_s"] < 25.0 for s in doc["streams"])
    assert not any("backward" in w for w in doc["warnings"])
    assert main(["identify", str(cut), "--setup", str(DATA / "setup.toml")]) == 0
    out, err = capsys.readouterr()
    assert "hammer, H1, references hammer, 7 modes" in out and "UserWarning" not in err


def _statistics_at(data: bytes) -> int:
    """Byte of the Statistics record's message count (in the summary section)."""
    import struct

    (pos,) = struct.unpack_from("<Q", data, len(data) - 37 + 9)
    while data[pos] != 0x0B:
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return pos + 9


@pytest.mark.parametrize("keep_crc", [True, False])
def test_a_corrupted_statistics_record_counts_nothing_lost(tmp_path, keep_crc):
    """A flipped byte of the message count gave ``complete: yes`` with 16777216 lost."""
    data, chunks = _file()
    damaged = bytearray(data)
    damaged[_statistics_at(data) + 3] ^= 0x01
    if not keep_crc:                         # a writer without the summary CRC
        damaged[len(data) - 37 + 25: len(data) - 37 + 29] = b"\0\0\0\0"
    rec = _read(tmp_path, bytes(damaged))
    report = rec.reads[0]
    assert report.messages_read == _total(chunks) and report.messages_lost == 0
    assert any(("summary section's CRC does not match" if keep_crc else
                "the record is wrong, nothing counts as lost") in w for w in rec.warnings)


def test_two_recordings_concatenated_are_refused(tmp_path):
    data, _ = _file()
    path = tmp_path / "two.mcap"
    path.write_bytes(data + data)
    with pytest.raises(LogFormatError, match=rf"two\.mcap: holds a second MCAP recording after "
                                             rf"the first ends at byte {len(data)}"):
        read_mcap(str(path))


def test_bytes_after_the_end_of_the_recording_are_damage(tmp_path):
    data, chunks = _file()
    rec = _read(tmp_path, data + b"\0" * 100)
    assert not rec.reads[0].complete and rec.reads[0].messages_read == _total(chunks)
    assert any("100 bytes follow the end of the recording" in w for w in rec.warnings)
