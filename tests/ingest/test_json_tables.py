"""JSON-block MCAP and CSV / Parquet tables: schema, units, column grammar."""

import json

import numpy as np
import pytest
from mcap.writer import Writer

from hopperid.errors import LogFormatError
from hopperid.ingest import get_stream, read_log
from hopperid.ingest.json_mcap import JSON_SCHEMA, SCHEMA_NAME


def _json_mcap(path, blocks, topic="/rig/imu/s1"):
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema(SCHEMA_NAME, "jsonschema", json.dumps(JSON_SCHEMA).encode())
        cid = w.register_channel(topic, "json", sid)
        for i, b in enumerate(blocks):
            w.add_message(cid, log_time=i, publish_time=i, data=json.dumps(b).encode())
        w.finish()


def test_json_blocks_with_rate_and_unit_conversion_are_recorded(tmp_path):
    block = {"t0_ns": 1000, "sample_rate_hz": 3.0, "channels": ["linear_acceleration.z", "wrench.force.x"],
             "units": ["g", "mN"], "values": [[1.0, 0.5, 0.0], [1000.0, 2000.0, 3000.0]]}
    second = dict(block, t0_ns=1000 + 1_000_000_000)
    _json_mcap(tmp_path / "j.mcap", [block, second])
    rec = read_log(tmp_path / "j.mcap")
    s = get_stream(rec, "/rig/imu/s1")
    np.testing.assert_array_equal(s.stamp_ns[:3], [1000, 1000 + 333_333_333, 1000 + 666_666_667])
    assert s.samples == 6 and s.units == ("m/s^2", "N")
    np.testing.assert_allclose(s.values[0, :3], [9.80665, 4.903325, 0.0])
    np.testing.assert_allclose(s.values[1, :3], [1.0, 2.0, 3.0])
    assert any("from g to m/s^2" in h for h in rec.history) and any("from mN to N" in h for h in rec.history)
    assert s.checks.sample_rate_hz == pytest.approx(3.0, rel=1e-6)


@pytest.mark.parametrize("unit", ["furlong", "rad/s"])
def test_wrong_or_unknown_unit_names_file_topic_and_channel(tmp_path, unit):
    block = {"stamps_ns": [1, 2], "channels": ["linear_acceleration.x"], "units": [unit], "values": [[1.0, 2.0]]}
    _json_mcap(tmp_path / "bad.mcap", [block])
    with pytest.raises(LogFormatError, match=rf"bad\.mcap, topic /rig/imu/s1.*channel linear_acceleration\.x: unknown or wrong unit '{unit}'"):
        read_log(tmp_path / "bad.mcap")


def test_malformed_json_block_is_a_clear_error(tmp_path):
    _json_mcap(tmp_path / "bad.mcap", [{"stamps_ns": [1], "channels": ["a"], "units": [""], "values": [[1.0]], "extra": 1}])
    with pytest.raises(LogFormatError, match=r"bad\.mcap.*unknown keys \['extra'\]"):
        read_log(tmp_path / "bad.mcap")


def test_csv_shared_time_default_topic_and_units(tmp_path):
    path = tmp_path / "bench.csv"
    path.write_text("time_s,ax [g],/rig/force:wrench.force.x [N]\n0.0,1,5\n0.001,0.5,6\n0.002,,7\n")
    rec = read_log(path)
    a, f = get_stream(rec, "/bench"), get_stream(rec, "/rig/force")
    np.testing.assert_array_equal(a.stamp_ns, [0, 1_000_000, 2_000_000])
    assert a.channels == ("ax",) and a.units == ("m/s^2",) and a.message_type == "table"
    assert np.isnan(a.values[0, 2]) and a.checks.nonfinite[0].count == 1  # empty cell with a time: NaN
    assert f.message_type == "geometry_msgs/msg/WrenchStamped"
    assert any("derived stamp_ns from time_s" in h for h in rec.history)


def test_csv_rows_with_values_but_no_time_are_counted(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("/a:stamp_ns,/a:data [V]\n1,1.0\n,2.0\n3,3.0\n")
    rec = read_log(path)
    assert get_stream(rec, "/a").samples == 2
    assert any("1 rows have values but no time" in w for w in rec.warnings)


@pytest.mark.parametrize("header,message", [
    ("time_s,ax\n", r"column 'ax' is neither a time column"),
    ("/a:data [V]\n", r"no time column for topic /a"),
    ("time_s,stamp_ns,a [V]\n", r"two time columns"),
])
def test_csv_column_grammar_errors_name_the_file_and_column(tmp_path, header, message):
    path = tmp_path / "t.csv"
    path.write_text(header + ",".join(["1"] * header.count(",")) + ",1\n")
    with pytest.raises(LogFormatError, match=rf"t\.csv: .*{message}"):
        read_log(path)


def test_unreadable_file_is_a_clear_error(tmp_path):
    path = tmp_path / "x.bin"
    path.write_bytes(b"\x00\x01")
    with pytest.raises(LogFormatError, match=r"x\.bin: not an MCAP, Parquet or CSV file"):
        read_log(path)


def test_malformed_json_block_in_a_clean_file_is_raised_by_the_fast_path(tmp_path, monkeypatch):
    import hopperid.ingest.mcap_file as mcap_file

    def scanner(*args, **kwargs):
        raise AssertionError("the recovering scanner re-read a clean file to raise the same error")

    monkeypatch.setattr(mcap_file, "scan_mcap", scanner)
    _json_mcap(tmp_path / "bad.mcap", [{"stamps_ns": [1], "channels": ["a"], "units": [""], "values": [[1.0]], "extra": 1}])
    with pytest.raises(LogFormatError, match=r"bad\.mcap.*unknown keys \['extra'\]"):
        read_log(tmp_path / "bad.mcap")
