"""Damaged MCAP files: every message of every complete chunk, a clear report, no crash.

The oracle is the mcap library's own view of the intact file: which chunk holds which
messages, and where each chunk ends.
"""

import functools
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk

from hopperid.errors import LogFormatError
from hopperid.ingest.mcap_file import read_mcap
from tests.ingest.rig_files import write_rig_file

#: Hypothesis examples per property: a few in the default suite, many under ``-m slow``.
FAST = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
THOROUGH = settings(max_examples=120, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def _chunks(path):
    """[(start offset, end offset, data start, data end, {topic: sorted log times})] from mcap."""
    out = []
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        topics = {c.id: c.topic for c in summary.channels.values()}
        for ci in summary.chunk_indexes:
            f.seek(ci.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            times = {}
            for r in breakup_chunk(chunk, validate_crc=True):
                if isinstance(r, Message):
                    times.setdefault(topics[r.channel_id], []).append(r.log_time)
            end = ci.chunk_start_offset + ci.chunk_length
            out.append((ci.chunk_start_offset, end, end - len(chunk.data), end, times))
    return out


@functools.cache
def _small():
    path = Path(tempfile.mkdtemp()) / "small.mcap"
    write_rig_file(str(path), samples=120, seed=5, chunk_size=8 * 1024)
    chunks = _chunks(path)
    assert len(chunks) >= 5
    return path.read_bytes(), chunks


@pytest.fixture
def small():
    """(file bytes, chunks) of a small rig file of several chunks (built once)."""
    return _small()


def _expected(chunks, keep):
    times = {}
    for k, (*_, t) in enumerate(chunks):
        if keep(k):
            for topic, v in t.items():
                times.setdefault(topic, []).extend(v)
    return {topic: sorted(v) for topic, v in times.items()}


def _got(rec):
    return {s.topic: sorted(s.stamp_ns.tolist()) for s in rec.streams if s.samples}


def _read(tmp_path, data):
    path = tmp_path / "damaged.mcap"
    path.write_bytes(data)
    return path, read_mcap(str(path))


def _cut_anywhere(tmp_path, fraction):
    data, chunks = _small()
    cut = int(fraction * len(data))
    expected = _expected(chunks, lambda k: chunks[k][1] <= cut)
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    if not expected:
        with pytest.raises(LogFormatError, match=r"cut\.mcap.*(byte \d+|magic)"):
            read_mcap(str(path))
        return
    rec = read_mcap(str(path))
    assert _got(rec) == expected
    report = rec.reads[0]
    if cut < len(data):
        assert not report.complete and report.stopped_at_byte >= 0 and report.reason
        assert report.messages_recovered == sum(len(v) for v in expected.values())
        assert any("reading stopped at byte" in w and "recovered" in w for w in rec.warnings)
    else:
        assert report.complete and report.stopped_at_byte == -1


CUT = given(fraction=st.floats(0.0, 1.0))
test_cut_anywhere_keeps_every_complete_chunk = FAST(CUT(_cut_anywhere))
test_cut_anywhere_thorough = pytest.mark.slow(THOROUGH(CUT(_cut_anywhere)))


def _flipped_byte(tmp_path, which, where):
    data, chunks = _small()
    k = which % len(chunks)
    _, _, a, b, _ = chunks[k]
    pos = a + int(where * (b - a))
    damaged = bytearray(data)
    damaged[pos] ^= 0xFF
    _, rec = _read(tmp_path, bytes(damaged))
    lost = [w for w in rec.warnings if f"Chunk #{k + 1} at byte {chunks[k][0]}" in w]
    assert len(lost) == 1 and ("CRC" in lost[0] or "decompress" in lost[0])
    assert _got(rec) == _expected(chunks, lambda j: j != k)
    n = sum(len(v) for v in chunks[k][4].values())
    assert rec.reads[0].messages_lost == n and not rec.reads[0].complete


FLIP = given(which=st.integers(0, 10**6), where=st.floats(0.0, 0.999))
test_flipped_byte_in_chunk_data_loses_that_chunk_only = FAST(FLIP(_flipped_byte))
test_flipped_byte_thorough = pytest.mark.slow(THOROUGH(FLIP(_flipped_byte)))


def _any_byte(tmp_path, pos, value):
    data, chunks = _small()
    damaged = bytearray(data)
    damaged[pos % len(data)] = value
    try:
        _, rec = _read(tmp_path, bytes(damaged))
    except LogFormatError as exc:
        assert "damaged.mcap" in str(exc)
        return
    truth = _expected(chunks, lambda k: True)
    for topic, stamps in _got(rec).items():  # a message read is a message written (or its header byte changed)
        assert len(stamps) <= len(truth.get(topic, ()))


EXAMPLES = [example(pos=74907, value=128),  # a summary chunk index's length: read bounded by the file
            example(pos=74905, value=1),
            example(pos=70783, value=128),  # a summary chunk index's start offset: past the end, not sought
            example(pos=70781, value=1)]


def ANY_BYTE(test):  # noqa: N802  (a decorator, as CUT and FLIP)
    """``test`` given any byte position and value, the known hard cases first."""
    return given(pos=st.integers(8, 10**9), value=st.integers(0, 255))(
        functools.reduce(lambda f, e: e(f), EXAMPLES, functools.wraps(test)(lambda *a, **k: test(*a, **k))))


test_any_corrupted_byte_never_crashes_nor_invents_messages = FAST(ANY_BYTE(_any_byte))
test_any_corrupted_byte_thorough = pytest.mark.slow(THOROUGH(ANY_BYTE(_any_byte)))


def test_no_summary_after_data_end(tmp_path, small):
    data, chunks = small
    end = data.rfind(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00")  # DataEnd record: opcode 0x0f, length 4
    _, rec = _read(tmp_path, data[: end + 13])
    assert _got(rec) == _expected(chunks, lambda k: True)
    assert not rec.reads[0].complete and rec.reads[0].messages_lost == 0


def test_garbage_and_non_mcap_files_raise_clear_errors(tmp_path):
    rng = np.random.default_rng(0)
    path = tmp_path / "junk.mcap"
    path.write_bytes(b"\x89MCAP0\r\n" + rng.bytes(5000))
    with pytest.raises(LogFormatError, match=r"junk\.mcap: damaged MCAP file, no message recoverable: stopped at byte 8"):
        read_mcap(str(path))
    path.write_bytes(b"hello")
    with pytest.raises(LogFormatError, match="not an MCAP file"):
        read_mcap(str(path))


def test_garbage_appended_after_chunks_keeps_everything_before(tmp_path, small):
    data, chunks = small
    cut = chunks[2][1]
    _, rec = _read(tmp_path, data[:cut] + b"\x00" * 100)
    assert _got(rec) == _expected(chunks, lambda k: k <= 2)
    assert "invalid record opcode 0x00" in rec.reads[0].reason and rec.reads[0].stopped_at_byte == cut or rec.reads[0].stopped_at_byte > cut


def test_read_log_warns_once_about_a_damaged_file(tmp_path):
    from hopperid.ingest import read_log

    data, chunks = _small()
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: chunks[3][1] + 5])
    with pytest.warns(UserWarning, match=r"cut\.mcap: damaged or incomplete: .* at byte \d+; recovered \d+ messages"):
        rec = read_log(path)
    assert rec.reads[0].messages_recovered == sum(len(v) for v in _expected(chunks, lambda k: k <= 3).values())


def test_a_missing_decompressor_is_an_import_error_not_damage(tmp_path, small, monkeypatch):
    data, _ = small
    monkeypatch.setitem(__import__("sys").modules, "zstandard", None)
    with pytest.raises(ImportError, match="pip install zstandard"):
        _read(tmp_path, data)
