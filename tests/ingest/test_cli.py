"""``hopperid ingest``: the summary per stream, --json, --setup checks, exit codes."""

import json

from hopperid.cli import main
from tests.ingest.rig_files import write_rig_file
from tests.ingest.test_setup import EXAMPLE


def test_json_summary_counts_gaps_and_names_sources(tmp_path, capsys):
    path = tmp_path / "rig.mcap"
    truth = write_rig_file(str(path), samples=400, drop_fraction=0.05, seed=9)
    assert main(["ingest", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [s["topic"] for s in doc["streams"]] == list(truth.stamp_ns)
    for s in doc["streams"]:
        assert s["samples"] == truth.stamp_ns[s["topic"]].size and s["gaps"] == truth.dropped[s["topic"]] == 20
        assert sum(g["missing"] for g in s["gap_locations"]) == 20 and s["source"] == str(path)
        assert abs(s["sample_rate_hz"] - 1000.0) < 0.01
        assert set(s) >= {"message_type", "duration_s", "duplicates", "backward", "nonfinite", "clipped"}
    assert doc["read"]["messages_read"] == truth.messages and doc["read"]["complete"] is True


def test_text_summary_and_setup_warnings(tmp_path, capsys):
    path = tmp_path / "rig.mcap"
    write_rig_file(str(path), samples=50)
    setup = tmp_path / "setup.toml"
    setup.write_text(EXAMPLE)
    assert main(["ingest", str(path), "--setup", str(setup)]) == 0
    out = capsys.readouterr().out
    assert "/rig/imu/s1" in out and "sensor_msgs/msg/Imu" in out and "1000.0000" in out
    # a sweep log drives the magnet: the setup's hammer topic is not expected in it
    assert "excitation hammer" not in out and "excitation magnet" not in out
    assert "warning: topic /rig/imu/s2 in the logs is not in the setup" in out
    without = EXAMPLE.replace('topic = "/rig/force"', 'topic = "/rig/shaker"')
    assert without != EXAMPLE
    setup.write_text(without)
    assert main(["ingest", str(path), "--setup", str(setup)]) == 0
    out = capsys.readouterr().out   # no excitation of the setup in the log: say so
    assert "warning: excitation magnet: topic /rig/shaker is not in the logs" in out


def test_damaged_file_reports_recovery_and_garbage_exits_2(tmp_path, capsys):
    path = tmp_path / "rig.mcap"
    write_rig_file(str(path), samples=300, chunk_size=16 * 1024)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert main(["ingest", str(path)]) == 0
    out = capsys.readouterr().out
    assert "files complete: no; recovered" in out and "reading stopped at byte" in out
    path.write_bytes(data[:100])
    assert main(["ingest", str(path)]) == 2
    err = capsys.readouterr().err
    assert "hopperid ingest: error:" in err and "rig.mcap" in err and "no message recoverable" in err
