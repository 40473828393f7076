"""Writer -> each format -> reader returns every sample, bit-identical."""

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from hopperid.ingest import get_stream, read_log, write_log
from tests.ingest.rig_files import synthetic_recording

FORMATS = [("ros2", "mcap"), ("json", "mcap"), ("csv", "csv"), ("parquet", "parquet")]


def _bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


@pytest.mark.parametrize("fmt,ext", FORMATS)
def test_every_sample_comes_back_bit_identical(tmp_path, fmt, ext):
    rec = synthetic_recording()
    path = tmp_path / f"log.{ext}"
    write_log(rec, path, format=fmt)
    back = read_log(path)
    assert back.topics == rec.topics
    for a in rec.streams:
        b = get_stream(back, a.topic)
        assert (b.message_type, b.channels, b.units) == (a.message_type, a.channels, a.units)
        np.testing.assert_array_equal(b.stamp_ns, a.stamp_ns)
        np.testing.assert_array_equal(_bits(b.values), _bits(a.values))
    assert back.reads[0].complete and back.warnings == ()


@pytest.mark.parametrize("fmt,ext", FORMATS)
def test_nan_and_inf_survive_and_are_counted(tmp_path, fmt, ext):
    rec = synthetic_recording(samples=50)
    s = rec.streams[0]
    values = s.values.copy()
    values[1, 7], values[2, 9], values[2, 10] = np.nan, np.inf, -np.inf
    from dataclasses import replace

    from hopperid.ingest import make_stream
    s2 = make_stream(s.topic, s.message_type, s.encoding, s.stamp_ns, s.channels, s.units, values, s.source)
    rec = replace(rec, streams=(s2,) + rec.streams[1:])
    path = tmp_path / f"log.{ext}"
    write_log(rec, path, format=fmt)
    b = get_stream(read_log(path), s.topic)
    np.testing.assert_array_equal(b.values, values)  # nan == nan here
    counts = {c.channel: (c.count, c.first_index) for c in b.checks.nonfinite}
    assert counts["linear_acceleration.y"] == (1, 7) and counts["linear_acceleration.z"] == (2, 9)


def test_own_mcap_is_read_by_mcap_ros2_decoder(tmp_path):
    rec = synthetic_recording(samples=200)
    path = tmp_path / "log.mcap"
    write_log(rec, path)
    seen = {}
    with open(path, "rb") as f:
        for _, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen.setdefault(channel.topic, []).append((message.log_time, msg))
    imu = get_stream(rec, "/rig/imu/s1")
    got = seen["/rig/imu/s1"]
    assert len(got) == imu.samples
    np.testing.assert_array_equal([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in got], imu.stamp_ns)
    np.testing.assert_array_equal([m.linear_acceleration.z for _, m in got], imu.values[2])
    np.testing.assert_array_equal([m.angular_velocity.x for _, m in got], imu.values[3])
    force = seen["/rig/force"]
    np.testing.assert_array_equal([m.wrench.force.x for _, m in force], get_stream(rec, "/rig/force").values[0])
    np.testing.assert_array_equal([m.data for _, m in seen["/rig/voltage"]], get_stream(rec, "/rig/voltage").values[0])


def test_own_mcap_is_read_by_rerun(tmp_path):
    rr = pytest.importorskip("rerun")
    rec = synthetic_recording(samples=300)
    path = tmp_path / "log.mcap"
    write_log(rec, path)
    rows = []
    for chunk in rr.chunk.McapReader(str(path), decoders=["ros2msg"]).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/rig/imu/s1" and "Scalars:scalars" in batch.schema.names:
            rows += batch.column("Scalars:scalars").to_pylist()
    imu = get_stream(rec, "/rig/imu/s1")
    got = np.array(rows).T  # rerun orders gyroscope xyz, then accelerometer xyz
    assert got.shape == (6, imu.samples)
    np.testing.assert_array_equal(got[3:], imu.values[:3])
    np.testing.assert_array_equal(got[:3], imu.values[3:])


def test_write_log_rejects_unknown_format(tmp_path):
    with pytest.raises(ValueError, match="cannot tell the format"):
        write_log(synthetic_recording(samples=5), tmp_path / "log.bin")


@pytest.mark.parametrize("fmt,ext", FORMATS)
def test_streams_of_different_rates_and_lengths_share_a_file(tmp_path, fmt, ext):
    from hopperid.ingest import Recording, make_stream

    a = make_stream("/rig/imu/s1", "sensor_msgs/msg/Imu", "ros2", 10**9 + np.arange(30) * 10**6,
                    ["linear_acceleration.z"], ["m/s^2"], np.linspace(9.0, 10.0, 30)[None, :], "m")
    b = make_stream("/rig/force", "geometry_msgs/msg/WrenchStamped", "ros2", 10**9 + 5 + np.arange(7) * 4 * 10**6,
                    ["wrench.force.x"], ["N"], np.arange(7.0)[None, :], "m")
    write_log(Recording(sources=("m",), streams=(a, b)), tmp_path / f"log.{ext}", format=fmt)
    back = read_log(tmp_path / f"log.{ext}")
    for s in (a, b):
        got = get_stream(back, s.topic)
        np.testing.assert_array_equal(got.stamp_ns, s.stamp_ns)
        np.testing.assert_array_equal(got.values, s.values)


def test_split_logs_merge_into_one_stream_with_history(tmp_path):
    from hopperid.ingest import read_logs

    rec = synthetic_recording(samples=100)
    first, second = (type(rec)(sources=rec.sources, streams=tuple(
        type(s)(**{**s.__dict__, "stamp_ns": s.stamp_ns[sl], "time_s": s.time_s[sl], "values": s.values[:, sl]})
        for s in rec.streams)) for sl in (slice(0, 60), slice(60, 100)))
    write_log(first, tmp_path / "a.mcap")
    write_log(second, tmp_path / "b.mcap")
    merged = read_logs([tmp_path / "a.mcap", tmp_path / "b.mcap"])
    for s in rec.streams:
        got = get_stream(merged, s.topic)
        np.testing.assert_array_equal(got.stamp_ns, s.stamp_ns)
        np.testing.assert_array_equal(_bits(got.values), _bits(s.values))
        assert got.checks.gaps == 0 and got.checks.backward == 0
    assert any(h.startswith("joined /rig/imu/s1 from") and "(60 samples)" in h for h in merged.history)
    assert len(merged.reads) == 2
