"""The ROS 2 MCAP reader against files written by mcap_ros2.writer, with known truth."""

import numpy as np
import pytest
from mcap.writer import IndexType, Writer
from mcap_ros2.writer import Writer as Ros2Writer

from hopperid.ingest import get_stream, read_log
from hopperid.ingest.ros2 import encode_cdr
from hopperid.ingest.writers import ROS2MSG
from tests.ingest.rig_files import FORCE_TOPIC, IMU_TOPICS, write_rig_file


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    path = tmp_path_factory.mktemp("rig") / "rig.mcap"
    truth = write_rig_file(str(path), samples=3000, drop_fraction=0.02, seed=7, chunk_size=256 * 1024)
    return path, truth


def test_counts_stamps_values_and_dropped_messages_are_exact(rig):
    path, truth = rig
    rec = read_log(path)
    assert rec.topics == IMU_TOPICS + (FORCE_TOPIC,)
    assert rec.reads[0].messages_read == truth.messages and rec.reads[0].complete
    for s in rec.streams:
        np.testing.assert_array_equal(s.stamp_ns, truth.stamp_ns[s.topic])
        np.testing.assert_array_equal(s.values, truth.values[s.topic])
        assert s.checks.gaps == truth.dropped[s.topic] == 60
        assert abs(s.checks.sample_rate_hz - 1000.0) < 0.01
        for g in s.checks.gap_locations:  # every gap sits where the stamps jump
            assert s.stamp_ns[g.index] - s.stamp_ns[g.index - 1] == (g.missing + 1) * 1_000_000
    assert get_stream(rec, FORCE_TOPIC).units == ("N",) * 3 + ("N m",) * 3
    assert get_stream(rec, IMU_TOPICS[0]).units == ("m/s^2",) * 3 + ("rad/s",) * 3


def test_accelerometers_keep_gravity(rig):
    path, _ = rig
    s = get_stream(read_log(path), IMU_TOPICS[0])
    assert abs(np.mean(s.values[2]) - 9.81) < 0.1  # specific force: +9.81 m/s^2 up at rest


def _write_raw(path, schema_name, schema_text, payloads, stamps, index_types=IndexType.ALL, crcs=True):
    with open(path, "wb") as f:
        w = Writer(f, index_types=index_types, chunk_size=4096, enable_crcs=crcs)
        w.start(profile="ros2")
        sid = w.register_schema(schema_name, "ros2msg", schema_text.encode())
        cid = w.register_channel("/t", "cdr", sid)
        for p, t in zip(payloads, stamps):
            w.add_message(cid, log_time=int(t), publish_time=int(t), data=p)
        w.finish()


def test_payload_off_the_fixed_layout_goes_to_the_generic_decoder(tmp_path):
    rng = np.random.default_rng(2)
    stamps = 10**18 + np.arange(20) * 10**6
    values = rng.normal(size=(6, 20))
    rows = encode_cdr("sensor_msgs/msg/Imu", stamps, [f"linear_acceleration.{a}" for a in "xyz"] + [f"angular_velocity.{a}" for a in "xyz"], values, "imu")
    payloads = [r.tobytes() + (b"\0" * 8 if i % 3 == 0 else b"") for i, r in enumerate(rows)]  # 7 longer payloads
    _write_raw(tmp_path / "x.mcap", "sensor_msgs/msg/Imu", ROS2MSG["sensor_msgs/msg/Imu"], payloads, stamps)
    rec = read_log(tmp_path / "x.mcap")
    s = get_stream(rec, "/t")
    np.testing.assert_array_equal(s.values, values)
    np.testing.assert_array_equal(s.stamp_ns, stamps)
    assert any("7 messages did not match the fixed" in w for w in rec.warnings)


def test_missing_message_indexes_fall_back_to_walking_the_chunk(tmp_path):
    stamps = 10**18 + np.arange(500) * 10**6
    values = np.arange(500.0)[None, :]
    rows = encode_cdr("std_msgs/msg/Float64", stamps, ["data"], values, "")
    _write_raw(tmp_path / "x.mcap", "std_msgs/msg/Float64", "float64 data\n", [r.tobytes() for r in rows], stamps, IndexType.NONE, crcs=False)
    rec = read_log(tmp_path / "x.mcap")
    s = get_stream(rec, "/t")
    assert any("chunks have no CRC" in w for w in rec.warnings)
    np.testing.assert_array_equal(s.values, values)
    np.testing.assert_array_equal(s.stamp_ns, stamps)  # Float64 has no header: log times


def test_other_types_are_flattened_by_the_generic_decoder(tmp_path):
    path = tmp_path / "x.mcap"
    text = "std_msgs/Header header\ngeometry_msgs/Vector3 vector\nint32[2] counts\nstring note\n" + "=" * 80 + "\n" + ROS2MSG["geometry_msgs/msg/WrenchStamped"].split("=" * 80 + "\n", 1)[1]
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        schema = w.register_msgdef("demo_msgs/msg/Sample", text)
        for i in range(5):
            msg = {"header": {"stamp": {"sec": 100 + i, "nanosec": 5}, "frame_id": "a"},
                   "vector": {"x": 1.0 * i, "y": 2.0, "z": 3.0}, "counts": [i, -i], "note": "n"}
            w.write_message("/demo", schema, msg, log_time=1, publish_time=1)
        w.finish()
    s = get_stream(read_log(path), "/demo")
    assert s.message_type == "demo_msgs/msg/Sample"
    assert s.channels == ("vector.x", "vector.y", "vector.z", "counts[0]", "counts[1]")
    np.testing.assert_array_equal(s.values[0], np.arange(5.0))
    np.testing.assert_array_equal(s.values[4], -np.arange(5.0))
    np.testing.assert_array_equal(s.stamp_ns, (100 + np.arange(5)) * 10**9 + 5)


def test_missing_topic_error_lists_topics(rig):
    from hopperid.errors import StreamError
    with pytest.raises(StreamError, match=r"no stream '/nope'.*topics: /rig/imu/s1"):
        get_stream(read_log(rig[0]), "/nope")


@pytest.mark.slow
def test_full_size_file_420k_messages(tmp_path):
    truth = write_rig_file(str(tmp_path / "big.mcap"), samples=60_000, drop_fraction=0.001, seed=11)
    rec = read_log(tmp_path / "big.mcap")
    assert rec.reads[0].messages_read == truth.messages == 7 * (60_000 - 60)
    for s in rec.streams:
        assert s.samples == truth.stamp_ns[s.topic].size
        assert s.checks.gaps == truth.dropped[s.topic] == 60
        assert abs(s.checks.sample_rate_hz - 1000.0) < 0.01
        np.testing.assert_array_equal(s.values, truth.values[s.topic])


def test_unparseable_schema_is_counted_not_raised(tmp_path):
    _write_raw(tmp_path / "x.mcap", "demo_msgs/msg/X", "flt64 %% data\n", [b"\0\1\0\0" + b"\0" * 8] * 3, [1, 2, 3])
    rec = read_log(tmp_path / "x.mcap")
    assert rec.reads[0].messages_read == 0 and get_stream(rec, "/t").samples == 0
    assert any("3 messages not decoded" in w and "cannot be parsed" in w for w in rec.warnings)
