"""The DAQ chain as the ingest stage sees it: rest values, LSB, clipping, drops, offsets,
determinism and the round trip through every format."""

from dataclasses import replace

import numpy as np
import pytest

from hopperid.ingest import get_stream, read_log, write_log
from hopperid.rig import ACCELEROMETER, RigOptions, simulate_test, with_ideal
from hopperid.rig.simulate import START_NS

RATE = 200.0


def _short(model, setup, test="chirp", **kw):
    kw.setdefault("duration_s", 20.0)
    kw.setdefault("band_hz", (2.0, 40.0))
    return simulate_test(model, setup, test, rate_hz=RATE, **kw)


def test_at_rest_upright_z_reads_plus_g_raw(model, setup):
    rec, _ = _short(model, setup, options=replace(with_ideal(), amplitude_n=0.0))
    for sensor in setup.sensors:
        values = get_stream(rec, sensor.topic).values
        for k, axis in enumerate(sensor.axes):
            expected = model.gravity_m_s2 if axis == "z" else 0.0
            np.testing.assert_allclose(values[k], expected, atol=1e-12, err_msg=f"{sensor.name} {axis}")
        np.testing.assert_allclose(values[3:], 0.0, atol=1e-15)   # gyros at rest


def test_noisy_rest_has_the_noise_density_asked_for(model, setup):
    rec, _ = _short(model, setup, duration_s=60.0, options=replace(RigOptions(), amplitude_n=0.0))
    z = get_stream(rec, "/rig/imu/s1").values[2]
    assert np.mean(z) == pytest.approx(model.gravity_m_s2, abs=1e-3)
    # white within the passband: density^2 x 0.45 rate (filter cut-off, 0.4-0.5 x rate),
    # plus the quantization noise LSB^2 / 12
    sigma = np.sqrt(ACCELEROMETER.noise_density ** 2 * 0.45 * RATE + ACCELEROMETER.lsb ** 2 / 12)
    assert np.std(z) == pytest.approx(sigma, rel=0.05)


def test_values_are_whole_lsbs_of_the_declared_range(model, setup):
    rec, truth = _short(model, setup)
    for stream in rec.streams:
        for k, info in enumerate(truth.stream(stream.topic).channels):
            assert info["lsb"] == pytest.approx(2 * info["full_scale"] / 2 ** info["bits"])
            codes = stream.values[k] / info["lsb"]
            np.testing.assert_allclose(codes, np.rint(codes), rtol=0, atol=1e-6)
    steps = np.unique(np.abs(np.diff(get_stream(rec, "/rig/imu/s1").values[0])))
    assert steps[steps > 0].min() == pytest.approx(ACCELEROMETER.lsb)


def test_clipping_at_full_scale_is_reported_by_the_ingest_checks(model, setup, tmp_path):
    rec, truth = _short(model, setup, options=replace(RigOptions(), amplitude_n=3.0))
    rod = truth.stream("/rig/imu/rod").channels[0]
    assert rod["clipped"] > 0
    path = tmp_path / "clip.mcap"
    write_log(rec, path)
    full_scale = {s.topic: {c["name"]: c["full_scale"] for c in s.channels} for s in truth.streams}
    back = get_stream(read_log(path, full_scale=full_scale), "/rig/imu/rod")
    assert back.checks.clipped[0].count == rod["clipped"]
    assert np.max(np.abs(back.values[0])) == rod["full_scale"]
    assert any("clipped" in w for w in back.checks.warnings)


def test_dropped_messages_are_the_gaps_the_reader_counts(model, setup, tmp_path):
    rec, truth = _short(model, setup, seed=3, drop_fraction=0.02)
    path = tmp_path / "drops.mcap"
    write_log(rec, path)
    back = read_log(path)
    for s in truth.streams:
        assert s.dropped == round(0.02 * 20 * RATE)
        assert get_stream(back, s.topic).checks.gaps == s.dropped
        assert get_stream(back, s.topic).samples == 20 * RATE - s.dropped


def test_clock_offset_shifts_the_stamps(model, setup):
    rec, truth = _short(model, setup, clock_offsets_s={"/rig/force": 0.0123})
    force, s1 = get_stream(rec, "/rig/force"), get_stream(rec, "/rig/imu/s1")
    np.testing.assert_array_equal(force.stamp_ns - s1.stamp_ns, 12_300_000)
    assert s1.stamp_ns[0] == START_NS and truth.stream("/rig/force").clock_offset_s == 0.0123


def test_same_seed_same_bytes_other_seed_other_bytes(model, setup, tmp_path):
    paths = []
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        rec, _ = _short(model, setup, "random", seed=seed, duration_s=5.0, drop_fraction=0.01)
        paths.append(tmp_path / f"{name}.mcap")
        write_log(rec, paths[-1])
    a, b, c = (p.read_bytes() for p in paths)
    assert a == b and a != c


@pytest.mark.parametrize("fmt,ext", [("ros2", "mcap"), ("json", "mcap"), ("csv", "csv"), ("parquet", "parquet")])
def test_rig_log_round_trips_through_every_format(model, setup, tmp_path, fmt, ext):
    rec, _ = _short(model, setup, "hammer", duration_s=15.0, drop_fraction=0.01, clock_offsets_s={"/rig/hammer": 0.002})
    path = tmp_path / f"log.{ext}"
    write_log(rec, path, format=fmt)
    back = read_log(path)
    assert set(back.topics) == set(rec.topics) and "/rig/force" not in back.topics
    for a in rec.streams:
        b = get_stream(back, a.topic)
        assert b.channels == a.channels and b.units == a.units
        np.testing.assert_array_equal(b.stamp_ns, a.stamp_ns)
        np.testing.assert_array_equal(b.values.view(np.uint64), a.values.view(np.uint64))


def test_a_sweep_log_has_no_hammer_stream(model, setup):
    rec, truth = _short(model, setup)
    assert "/rig/hammer" not in rec.topics and "/rig/force" in rec.topics
    assert truth.excitation["name"] == "magnet"


def test_hammer_direction_excites_every_mode(model, setup):
    from hopperid.model import assemble, modal_analysis

    rec, truth = _short(model, setup, "hammer", duration_s=15.0)
    shapes = modal_analysis(assemble(model)).shapes
    q = np.asarray(truth.excitation["generalized_force"])
    assert np.all(np.abs(shapes.T @ q) > 1e-3)
    # the logged force vector is the applied one: along the direction, peak near the nominal
    force = get_stream(rec, "/rig/hammer").values
    k = np.argmax(np.linalg.norm(force, axis=0))
    np.testing.assert_allclose(force[:, k] / np.linalg.norm(force[:, k]), truth.excitation["direction"], atol=1e-3)  # force noise
