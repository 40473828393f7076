"""Dead channels and short records: a constant sensor axis is named and left out (three
modes were lost as "not resolved" and the identification failed on a zero variance); a
variance that cannot be estimated is explained by its cause, not by a function's name."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.cli import main
from hopperid.ingest import read_log
from hopperid.ingest.writers import write_log
from tests.faults.conftest import DATA, FEW, MANY

SETUP = str(DATA / "setup.toml")
HAMMER = read_log(DATA / "logs" / "hammer.mcap")
SENSORS = ["s1", "s2", "s3", "s4", "s5", "rod"]


def _write(tmp_path, streams, name="odd.mcap"):
    path = tmp_path / name
    write_log(dataclasses.replace(HAMMER, streams=tuple(streams)), path)
    return str(path)


def _dead(sensor: str, axes: list[int]):
    for s in HAMMER.streams:
        if s.topic == f"/rig/imu/{sensor}":
            v = s.values.copy()
            v[axes] = v[axes, :1]                       # stuck at its first reading
            s = dataclasses.replace(s, values=v)
        yield s


def _dead_axis_named(tmp_path_factory, capsys, sensor, axes):
    path = _write(tmp_path_factory.mktemp("dead"), _dead(sensor, axes))
    code = main(["identify", path, "--setup", SETUP])
    out, err = capsys.readouterr()
    for k in axes:
        assert f"left out dead channel {sensor}.{'xyz'[k]}: constant over the record" in err
    assert code == 0 and "error" not in err
    assert sum("left out dead channel" in line for line in err.splitlines()) == len(axes)


DEAD = given(sensor=st.sampled_from(SENSORS),
             axes=st.lists(st.integers(0, 2), min_size=1, max_size=3, unique=True))
test_a_dead_sensor_axis_is_named_and_left_out = FEW(DEAD(_dead_axis_named))
test_a_dead_sensor_axis_is_named_and_left_out_thorough = pytest.mark.slow(MANY(DEAD(_dead_axis_named)))


def test_a_dead_sensor_keeps_the_modes_of_the_others(tmp_path, capsys):
    assert main(["identify", _write(tmp_path, _dead("s3", [0, 1, 2])), "--setup", SETUP]) == 0
    assert "references hammer, 7 modes" in capsys.readouterr().out


def _first(seconds: float, topic: str | None = None):
    n = int(seconds * 200)
    for s in HAMMER.streams:
        if topic is None or s.topic == topic:
            s = dataclasses.replace(s, values=s.values[:, :n], stamp_ns=s.stamp_ns[:n],
                                    time_s=s.time_s[:n])
        yield s


def test_one_impact_is_named_as_the_cause(tmp_path, capsys):
    assert main(["identify", _write(tmp_path, _first(12.0)), "--setup", SETUP]) == 2
    err = capsys.readouterr().err
    assert "the estimate has 1 impact over the 12 s analysed" in err
    assert "identify_plscf" not in err and err.count("\n") == 1


def test_a_stream_ending_early_is_named_as_the_cause(tmp_path, capsys):
    path = _write(tmp_path, _first(20.0, "/rig/imu/s2"))
    assert main(["identify", path, "--setup", SETUP]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert "1 impact over the 20 s analysed" in err and "one ends early or starts late" in err


def test_no_dead_channel_on_a_clean_log():
    from hopperid.measurement.measurement import dead_channels

    outputs = np.vstack([s.values[:3] for s in HAMMER.streams if "imu" in s.topic])
    assert dead_channels(outputs, [f"c{k}" for k in range(outputs.shape[0])]) == {}


def _clipped_force(level_n: float):
    for s in HAMMER.streams:
        if s.topic == "/rig/hammer":
            s = dataclasses.replace(s, values=np.clip(s.values, -level_n, level_n))
        yield s


def _setup_with_force_range(tmp_path, full_scale_n: float) -> str:
    text = (DATA / "setup.toml").read_text().replace('"models/', f'"{DATA}/models/')
    marker = 'fields = ["wrench.force.x", "wrench.force.y", "wrench.force.z"]'
    assert marker in text
    path = tmp_path / "setup.toml"
    path.write_text(text.replace(marker, f"{marker}\nfull_scale_n = {full_scale_n}", 1))
    return str(path)


def _clipped_force_refused(tmp_path_factory, capsys, fraction):
    """1-2 samples an impact at the range: not seen before (no full scale for forces)."""
    tmp_path = tmp_path_factory.mktemp("clipped-force")
    peak = float(np.max(np.abs([s for s in HAMMER.streams if s.topic == "/rig/hammer"][0].values)))
    log = _write(tmp_path, _clipped_force(fraction * peak))
    setup = _setup_with_force_range(tmp_path, fraction * peak)
    assert main(["identify", log, "--setup", setup]) == 2
    err = capsys.readouterr().err
    assert "the force 'hammer' (/rig/hammer wrench.force." in err and "is clipped at" in err
    assert main(["ingest", log, "--setup", setup, "--json"]) == 0
    doc = __import__("json").loads(capsys.readouterr().out)
    force = next(s for s in doc["streams"] if s["topic"] == "/rig/hammer")
    assert sum(force["clipped"].values()) > 0


FORCE = given(fraction=st.floats(0.3, 0.95))
test_a_clipped_hammer_force_is_refused_naming_it = FEW(FORCE(_clipped_force_refused))
test_a_clipped_hammer_force_is_refused_thorough = pytest.mark.slow(MANY(FORCE(_clipped_force_refused)))


def test_a_force_within_its_declared_range_is_taken(tmp_path, capsys):
    setup = _setup_with_force_range(tmp_path, 1000.0)
    assert main(["identify", str(DATA / "logs" / "hammer.mcap"), "--setup", setup]) == 0
    assert "7 modes" in capsys.readouterr().out


def _clipped_axis(sensor: str, fraction: float) -> tuple[list, int, float]:
    """The hammer log with ``sensor``'s liveliest axis clipped at its declared range: a level
    above the other axes' largest reading and above the axis's own rest reading (gravity),
    ``fraction`` of the way to its peak. Returns (streams, axis, level [m/s^2])."""
    out, axis, level = [], -1, float("nan")
    for s in HAMMER.streams:
        if s.topic == f"/rig/imu/{sensor}":
            v = s.values.copy()
            peaks = np.abs(v[:3]).max(axis=1)
            axis = int(np.argmax(peaks))
            low = max(float(np.delete(peaks, axis).max()), abs(float(np.median(v[axis]))))
            level = low + fraction * (float(peaks[axis]) - low)
            v[axis] = np.clip(v[axis], -level, level)
            s = dataclasses.replace(s, values=v)
        out.append(s)
    return out, axis, level


def _setup_with_sensor_range(tmp_path, sensor: str, full_scale_m_s2: float) -> str:
    text = (DATA / "setup.toml").read_text().replace('"models/', f'"{DATA}/models/')
    marker = f'name = "{sensor}"\n'
    assert marker in text
    path = tmp_path / "setup.toml"
    path.write_text(text.replace(marker, f"{marker}full_scale_m_s2 = {full_scale_m_s2!r}\n", 1))
    return str(path)


def _clipped_axis_named_once(tmp_path_factory, capsys, sensor, fraction):
    """A channel at its range is not a linear response: it is left out, named once (as
    clipped, even when the clipping also flattens it), and no other channel with it."""
    tmp_path = tmp_path_factory.mktemp("clipped-axis")
    streams, axis, level = _clipped_axis(sensor, fraction)
    log = _write(tmp_path, streams)
    setup = _setup_with_sensor_range(tmp_path, sensor, level)
    assert main(["identify", log, "--setup", setup]) == 0
    err = capsys.readouterr().err
    named = [line for line in err.splitlines() if "left out" in line]
    assert len(named) == 1 and f"left out clipped channel {sensor}.{'xyz'[axis]}:" in named[0], err


AXIS = given(sensor=st.sampled_from(SENSORS), fraction=st.floats(0.2, 0.9))
test_a_clipped_accelerometer_axis_is_named_once_and_left_out = FEW(AXIS(_clipped_axis_named_once))
test_a_clipped_accelerometer_axis_thorough = pytest.mark.slow(MANY(AXIS(_clipped_axis_named_once)))


def test_a_channel_clipped_flat_is_named_once(tmp_path, capsys):
    """Clipped below its rest reading (gravity), s2.z reads its range throughout: clipped
    and constant, one channel, one line (it was named twice, as clipped and as dead)."""
    streams = []
    for s in HAMMER.streams:
        if s.topic == "/rig/imu/s2":
            v = s.values.copy()
            v[2] = np.clip(v[2], -7.5, 7.5)
            s = dataclasses.replace(s, values=v)
        streams.append(s)
    log = _write(tmp_path, streams)
    assert main(["identify", log, "--setup", _setup_with_sensor_range(tmp_path, "s2", 7.5)]) == 0
    named = [line for line in capsys.readouterr().err.splitlines() if "left out" in line]
    assert len(named) == 1 and "left out clipped channel s2.z: 10000 clipped samples" in named[0]
