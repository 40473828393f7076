"""Our MCAP writer against the mcap library's Writer: the same file, byte for byte."""

import functools
import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from hopperid.errors import StreamError
from hopperid.ingest import Recording, get_stream, make_stream, read_log
from hopperid.ingest.json_mcap import JSON_SCHEMA, SCHEMA_NAME, encode_blocks
from hopperid.ingest.mcap_file import CHANNELS_KEY
from hopperid.ingest import mcap_write
from hopperid.ingest.mcap_write import McapChannel, McapMessages, write_mcap
from hopperid.ingest.recording import KNOWN_CHANNELS
from hopperid.ingest.ros2 import encode_cdr
from hopperid.ingest.writers import ROS2MSG, write_json_mcap, write_ros2_mcap
from tests.ingest.rig_files import T0_NS, synthetic_recording


def _library_mcap(recording, path, fmt, chunk_size, block_samples=1000):
    """The reference: the writers as they were, one ``Writer.add_message`` per message in
    log-time order (ties: stream order, then sample order)."""
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="ros2" if fmt == "ros2" else "", library="hopperid")
        schema_ids, ids, stamps, payloads = {}, [], [], []
        if fmt == "json":
            json_schema = writer.register_schema(SCHEMA_NAME, "jsonschema", json.dumps(JSON_SCHEMA).encode())
        for s in recording.streams:
            if fmt == "json":
                ids.append(writer.register_channel(s.topic, "json", json_schema))
                blocks = encode_blocks(s.stamp_ns, s.channels, s.units, s.values, s.message_type, block_samples)
                stamps.append(np.asarray([t for t, _ in blocks], np.int64))
                payloads.append([p for _, p in blocks])
                continue
            if s.message_type not in schema_ids:
                schema_ids[s.message_type] = writer.register_schema(s.message_type, "ros2msg", ROS2MSG[s.message_type].encode())
            full = s.channels == tuple(c for c, _ in KNOWN_CHANNELS[s.message_type])
            ids.append(writer.register_channel(s.topic, "cdr", schema_ids[s.message_type], {} if full else {CHANNELS_KEY: ",".join(s.channels)}))
            rows = encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values, s.topic.rstrip("/").rsplit("/", 1)[-1])
            payloads.append([r.tobytes() for r in rows])
            stamps.append(s.stamp_ns)
        which = np.concatenate([np.full(t.size, k) for k, t in enumerate(stamps)])
        sample = np.concatenate([np.arange(t.size) for t in stamps])
        times = np.concatenate(stamps)
        for k, i, t in zip(*(a[np.argsort(times, kind="stable")].tolist() for a in (which, sample, times))):
            writer.add_message(channel_id=ids[k], log_time=t, publish_time=t, sequence=i & 0xFFFFFFFF, data=payloads[k][i])
        writer.finish()


def _recording(samples=700):
    """Imu, Imu (accelerations only), Wrench, Float64 at 1 kHz; a Float64 at 1/7 of the
    rate on the same stamps (ties); a Float64 at an unrelated rate; an empty Float64."""
    rec = synthetic_recording(samples=samples)
    base = rec.streams[0].stamp_ns
    ties = make_stream("/rig/slow", "std_msgs/msg/Float64", "ros2", base[::7], ["data"], ["V"],
                       np.arange(base[::7].size, dtype=float)[None, :], "m")
    odd_stamps = T0_NS + np.arange(samples // 3) * 2_999_999 + 17
    odd = make_stream("/rig/odd", "std_msgs/msg/Float64", "ros2", odd_stamps, ["data"], ["V"],
                      np.linspace(-1, 1, odd_stamps.size)[None, :], "m")
    empty = make_stream("/rig/empty", "std_msgs/msg/Float64", "ros2", np.zeros(0, np.int64), ["data"], ["V"], np.zeros((1, 0)), "m")
    return Recording(sources=rec.sources, streams=(*rec.streams, ties, odd, empty))


CASES = [("ros2", 1), ("ros2", 4096), ("ros2", 64 * 1024), ("ros2", 1024 * 1024), ("json", 1), ("json", 4096), ("json", 1024 * 1024)]


@pytest.mark.parametrize("fmt,chunk_size", CASES)
def test_file_is_byte_for_byte_the_mcap_library_writers(tmp_path, fmt, chunk_size):
    rec = _recording()
    ours = tmp_path / "ours.mcap"
    write = write_ros2_mcap if fmt == "ros2" else functools.partial(write_json_mcap, block_samples=30)
    write(rec, ours, chunk_size=chunk_size)
    _library_mcap(rec, tmp_path / "library.mcap", fmt, chunk_size, block_samples=30)
    assert ours.read_bytes() == (tmp_path / "library.mcap").read_bytes()
    with open(ours, "rb") as f:
        summary = make_reader(f).get_summary()
    if fmt == "ros2" and chunk_size == 4096:
        assert summary.statistics.chunk_count > 10           # several chunks were compared


@pytest.mark.parametrize("chunk_size", [1, 4096, 1024 * 1024])
def test_records_gathered_byte_by_byte_are_the_library_file_too(tmp_path, monkeypatch, chunk_size):
    # ROS 2 payloads have one size per channel: their records are copied row by row,
    # unless a channel's sizes vary (JSON blocks); then by the byte gather, here forced
    monkeypatch.setattr(mcap_write, "_payload_rows", lambda messages: None)
    rec = _recording()
    write_ros2_mcap(rec, tmp_path / "ours.mcap", chunk_size=chunk_size)
    _library_mcap(rec, tmp_path / "library.mcap", "ros2", chunk_size)
    assert (tmp_path / "ours.mcap").read_bytes() == (tmp_path / "library.mcap").read_bytes()


@pytest.mark.parametrize("fmt", ["ros2", "json"])
def test_mcap_reader_and_ours_read_every_message_back(tmp_path, fmt):
    rec = _recording()
    path = tmp_path / "log.mcap"
    (write_ros2_mcap if fmt == "ros2" else write_json_mcap)(rec, path, chunk_size=8192)
    with open(path, "rb") as f:
        got = [(c.topic, m.log_time, m.publish_time, m.sequence, m.data) for _, c, m in make_reader(f).iter_messages()]
    if fmt == "ros2":
        want = [(s.topic, int(t), int(t), i, r.tobytes()) for s in rec.streams
                for i, (t, r) in enumerate(zip(s.stamp_ns, encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values,
                                                                      s.topic.rsplit("/", 1)[-1])))]
        assert sorted(got, key=lambda g: (g[1], g[0], g[3])) == sorted(want, key=lambda g: (g[1], g[0], g[3]))
    assert [g[1] for g in got] == sorted(g[1] for g in got)
    back = read_log(path)
    for s in rec.streams:
        if s.samples:
            b = get_stream(back, s.topic)
            np.testing.assert_array_equal(b.stamp_ns, s.stamp_ns)
            np.testing.assert_array_equal(b.values.view(np.uint64), s.values.view(np.uint64))


def test_no_messages_is_the_library_file_too(tmp_path):
    empty = make_stream("/rig/empty", "std_msgs/msg/Float64", "ros2", np.zeros(0, np.int64), ["data"], ["V"], np.zeros((1, 0)), "m")
    rec = Recording(sources=("m",), streams=(empty,))
    write_ros2_mcap(rec, tmp_path / "ours.mcap")
    _library_mcap(rec, tmp_path / "library.mcap", "ros2", 1024 * 1024)
    assert (tmp_path / "ours.mcap").read_bytes() == (tmp_path / "library.mcap").read_bytes()


def test_bad_messages_are_refused_naming_the_channel(tmp_path):
    with open(tmp_path / "x.mcap", "wb") as f:
        with pytest.raises(StreamError, match="channel 1: 2 log times, 1 sizes"):
            write_mcap(f, profile="", library="t", schemas=[], channels=[McapChannel("/a", "json", 0)],
                       messages=[McapMessages(np.array([1, 2]), np.zeros(3, np.uint8), np.array([3]))])
        with pytest.raises(StreamError, match="1 channels but messages for 0"):
            write_mcap(f, profile="", library="t", schemas=[], channels=[McapChannel("/a", "json", 0)], messages=[])
        with pytest.raises(StreamError, match=r"channel 1 \(/a\): schema id 2 but 0 schemas"):
            write_mcap(f, profile="", library="t", schemas=[], channels=[McapChannel("/a", "json", 2)],
                       messages=[McapMessages(np.array([1]), np.zeros(3, np.uint8), np.array([3]))])
        with pytest.raises(StreamError, match="MCAP ids are 16 bits"):
            write_mcap(f, profile="", library="t", schemas=[], channels=[McapChannel("/a", "json", 0)] * 65536, messages=[])
