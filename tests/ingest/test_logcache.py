"""The decoded-log cache serves exactly what reading gives, and only for that very file."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from hopperid.ingest import read_log
from hopperid.ingest.logcache import DIRNAME, ENV, cache_key, read_log_cached

DATA = Path(__file__).parents[2] / "data" / "logs"


def assert_same(a, b):
    assert a.sources == b.sources and a.warnings == b.warnings and a.history == b.history and a.reads == b.reads
    assert len(a.streams) == len(b.streams)
    for x, y in zip(a.streams, b.streams):
        assert (x.topic, x.message_type, x.encoding, x.channels, x.units, x.source) == \
            (y.topic, y.message_type, y.encoding, y.channels, y.units, y.source)
        for name in ("stamp_ns", "time_s", "values"):
            u, v = getattr(x, name), getattr(y, name)
            assert u.dtype == v.dtype and np.array_equal(u, v, equal_nan=True), name
        assert repr(x.checks) == repr(y.checks)  # repr: nan full scales compare equal


@pytest.fixture
def log(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    path = tmp_path / "chirp.mcap"
    shutil.copy(DATA / "chirp.mcap", path)
    return path


def test_a_hit_is_the_recording_bit_for_bit(log):
    fresh = read_log(log)
    first = read_log_cached(log)
    entries = list((log.parent / DIRNAME).iterdir())
    assert len(entries) == 1 and entries[0].suffix == ".npz"
    second = read_log_cached(log)
    assert_same(fresh, first)
    assert_same(fresh, second)


def test_a_changed_file_is_read_again(log):
    read_log_cached(log)
    # the same length, one sample changed in the last chunk's compressed bytes would break
    # the CRC; instead append a harmless byte after the footer: new content, new key
    key = cache_key(log)
    with open(log, "ab") as f:
        f.write(b"\0")
    assert cache_key(log) != key
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        fresh, cached = read_log(log), read_log_cached(log)
    assert_same(fresh, cached)
    assert len(list((log.parent / DIRNAME).iterdir())) == 2


def test_never_served_for_a_different_file(log, tmp_path):
    other = tmp_path / "other" / "chirp.mcap"
    other.parent.mkdir()
    shutil.copy(DATA / "hammer.mcap", other)
    read_log_cached(log)
    # plant the chirp's entry under the name the hammer's entry would have
    (entry,) = (log.parent / DIRNAME).iterdir()
    (other.parent / DIRNAME).mkdir()
    shutil.copy(entry, other.parent / DIRNAME / entry.name.replace(cache_key(log)[:32], cache_key(other)[:32]))
    assert_same(read_log(other), read_log_cached(other))


def test_full_scales_are_part_of_the_key(log):
    scales = {"/rig/force": {"wrench.force.x": 1e-3}}  # everything clips
    read_log_cached(log)
    assert_same(read_log(log, full_scale=scales), read_log_cached(log, full_scale=scales))


def test_off_and_unwritable_folders_just_read(log, tmp_path, monkeypatch):
    monkeypatch.setenv(ENV, "off")
    assert_same(read_log(log), read_log_cached(log))
    assert not (log.parent / DIRNAME).exists()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(ENV, str(blocker / "cache"))
    assert_same(read_log(log), read_log_cached(log))


def test_a_damaged_entry_is_ignored(log):
    read_log_cached(log)
    (entry,) = (log.parent / DIRNAME).iterdir()
    entry.write_bytes(entry.read_bytes()[:1000])
    assert_same(read_log(log), read_log_cached(log))
