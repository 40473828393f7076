"""Short, empty, NaN, mislabelled and mis-rated data: a one-line error naming file, topic and
field, or a warning that says what the data contradict; never a traceback.

The data are the bundled sweep log (read once), cut, scaled or spoiled per example.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.errors import HopperidError, IdentificationError, LogFormatError, StreamError
from hopperid.ingest import load_setup, read_log
from hopperid.ingest.recording import make_stream
from hopperid.ingest.writers import write_log
from hopperid.model import build_basis, read_model
from hopperid.measurement.checks import gravity_unit_warnings, match_force_rate
from hopperid.experiment.identify import identify_recordings
from hopperid.measurement.measurement import measurement_from_recording, sensor_map
from tests.faults.conftest import DATA, FAST

LOG = str(DATA / "logs" / "chirp.mcap")


@functools.cache
def _base():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        recording = read_log(LOG)
    setup = load_setup(DATA / "setup.toml")
    model = read_model(setup.model)
    return recording, setup, model, build_basis(model).chain


def _remake(stream, values=None, stamps=None, source=None):
    return make_stream(stream.topic, stream.message_type, stream.encoding,
                       stream.stamp_ns if stamps is None else stamps, stream.channels,
                       stream.units, stream.values if values is None else values,
                       stream.source if source is None else source)


def _map(recording, fn):
    return dataclasses.replace(recording, streams=tuple(fn(s) for s in recording.streams))


def _cut(recording, n):
    return _map(recording, lambda s: _remake(s, s.values[:, :n], s.stamp_ns[:n]))


@FAST
@given(n=st.integers(1, 499))
def test_short_record_is_refused_naming_the_log(n):
    recording, setup, model, _ = _base()
    with pytest.raises(IdentificationError, match=r"chirp\.mcap: the record is .* s long"):
        identify_recordings([_cut(recording, n)], setup, model)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_empty_table_is_refused(tmp_path, fmt):
    recording, *_ = _base()
    path = tmp_path / f"empty.{fmt}"
    write_log(_cut(recording, 0), path)
    with pytest.raises(LogFormatError, match=rf"empty\.{fmt}: the {fmt} table has no rows"):
        read_log(path)


@pytest.mark.parametrize("name", ["table.csv", "table", "table.dat"])
def test_parquet_told_by_its_magic_bytes(tmp_path, name):
    recording, *_ = _base()
    ref = tmp_path / "table.parquet"
    write_log(_cut(recording, 300), ref)
    renamed = tmp_path / name
    renamed.write_bytes(ref.read_bytes())
    a, b = read_log(ref), read_log(renamed)
    assert [s.topic for s in a.streams] == [s.topic for s in b.streams]
    for sa, sb in zip(a.streams, b.streams):
        np.testing.assert_array_equal(sa.values, sb.values)
        assert sb.encoding == "parquet"


@FAST
@given(which=st.integers(0, 10**6), field=st.integers(0, 2), where=st.floats(0, 0.999),
       bad=st.sampled_from([np.nan, np.inf, -np.inf]))
def test_nan_or_inf_names_file_topic_field_and_sample(which, field, where, bad):
    recording, setup, model, chain = _base()
    topics = [s.topic for s in setup.sensors] + [e.topic for e in setup.excitations
                                                 if e.topic in recording.topics]
    topic = topics[which % len(topics)]
    entry = next((s for s in setup.sensors if s.topic == topic), None)
    fields = entry.fields if entry else next(e.fields for e in setup.excitations
                                             if e.topic == topic)
    name = fields[field % len(fields)]

    def spoil(s):
        if s.topic != topic:
            return s
        v = s.values.copy()
        k = int(where * s.samples)
        v[s.channels.index(name), k] = bad
        return _remake(s, v)

    with pytest.raises(StreamError) as info:
        measurement_from_recording(_map(recording, spoil), setup, model, chain)
    text = str(info.value)
    assert "chirp.mcap" in text and topic in text and name in text and "at sample" in text


@FAST
@given(factor=st.sampled_from([1 / 9.80665, 9.80665, 1000.0, 1e-3]), which=st.integers(0, 5))
def test_unit_mislabel_is_warned_from_gravity(factor, which):
    recording, setup, model, chain = _base()
    sensor = setup.sensors[which % len(setup.sensors)]
    scaled = _map(recording, lambda s: _remake(s, s.values * factor)
                  if s.topic == sensor.topic else s)
    found = gravity_unit_warnings(scaled, setup, sensor_map(setup, model, chain).rest_m_s2)
    assert len(found) == 1 and sensor.topic in found[0] and "chirp.mcap" in found[0]
    assert "contradict the declared unit" in found[0]


@FAST
@given(factor=st.floats(0.8, 1.25))
def test_no_unit_warning_on_plausible_gravity(factor):
    recording, setup, model, chain = _base()
    scaled = _map(recording, lambda s: _remake(s, s.values * factor) if "imu" in s.topic else s)
    assert gravity_unit_warnings(scaled, setup, sensor_map(setup, model, chain).rest_m_s2) == []


def _force_at(recording, up: int, down: int):
    from scipy.signal import resample_poly

    def change(s):
        if s.topic != "/rig/force":
            return s
        v = resample_poly(s.values, up, down, axis=1)
        dt = (s.stamp_ns[1] - s.stamp_ns[0]) * down / up
        return _remake(s, v, (s.stamp_ns[0] + np.rint(np.arange(v.shape[1]) * dt)).astype(np.int64))
    return _map(recording, change)


def test_force_at_five_times_the_rate_is_resampled_band_limited():
    recording, setup, *_ = _base()
    fast = _force_at(recording, 5, 1)
    back, notes = match_force_rate(fast, setup.sensors[0].topic, ["/rig/force"])
    assert len(notes) == 1 and "resampled from 1000 Hz" in notes[0]
    a = next(s for s in recording.streams if s.topic == "/rig/force").values
    b = next(s for s in back.streams if s.topic == "/rig/force").values
    inner = slice(100, a.shape[1] - 100)               # away from the filter's end effects
    # the round trip loses only what lies near the Nyquist frequency (noise): < 1 %
    assert np.max(np.abs(a[:, inner] - b[:, inner])) < 1e-2 * np.max(np.abs(a))


def test_force_at_an_odd_rate_is_refused():
    recording, setup, *_ = _base()
    odd = _force_at(recording, 1000, 811)
    with pytest.raises(StreamError, match=r"chirp\.mcap: /rig/force is sampled at .* Hz, the "
                                          r"accelerometers"):
        match_force_rate(odd, setup.sensors[0].topic, ["/rig/force"])


def test_every_failure_is_a_hopperid_error():
    """The classes above raise package errors (exit 2 from the CLI), never bare ones."""
    assert issubclass(IdentificationError, HopperidError) and issubclass(StreamError, HopperidError)
