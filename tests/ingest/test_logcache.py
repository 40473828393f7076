"""The decoded-log cache serves exactly what reading gives, and only for that very file
(by whatever path), from one cache folder."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from hopperid.ingest import read_log
from hopperid.ingest.logcache import ENV, cache_folder, cache_key, read_log_cached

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
    """A copy of the bundled chirp log; the cache folder in ``tmp_path/cache`` (XDG)."""
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = tmp_path / "logs" / "chirp.mcap"
    path.parent.mkdir()
    shutil.copy(DATA / "chirp.mcap", path)
    return path


def entries() -> list[Path]:
    return sorted(cache_folder().iterdir())


def test_a_hit_is_the_recording_bit_for_bit(log):
    fresh = read_log(log)
    first = read_log_cached(log)
    assert cache_folder() == log.parents[1] / "cache" / "hopperid" / "logs"
    assert len(entries()) == 1 and entries()[0].suffix == ".npz"
    assert list(log.parent.iterdir()) == [log]   # nothing written beside the log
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
    assert len(entries()) == 2


def test_never_served_for_a_different_file(log, tmp_path):
    other = tmp_path / "other" / "chirp.mcap"
    other.parent.mkdir()
    shutil.copy(DATA / "hammer.mcap", other)
    read_log_cached(log)
    # plant the chirp's entry under the name the hammer's entry would have
    (entry,) = entries()
    shutil.copy(entry, entry.parent / entry.name.replace(cache_key(log)[:32], cache_key(other)[:32]))
    assert_same(read_log(other), read_log_cached(other))


def test_full_scales_are_part_of_the_key(log):
    scales = {"/rig/force": {"wrench.force.x": 1e-3}}  # everything clips
    read_log_cached(log)
    assert_same(read_log(log, full_scale=scales), read_log_cached(log, full_scale=scales))


def test_off_and_unwritable_folders_just_read(log, tmp_path, monkeypatch):
    monkeypatch.setenv(ENV, "off")
    assert_same(read_log(log), read_log_cached(log))
    assert cache_folder() is None and not (tmp_path / "cache").exists()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(ENV, str(blocker / "cache"))
    assert_same(read_log(log), read_log_cached(log))


def test_a_damaged_entry_is_ignored(log):
    read_log_cached(log)
    (entry,) = entries()
    entry.write_bytes(entry.read_bytes()[:1000])
    assert_same(read_log(log), read_log_cached(log))


def test_one_entry_for_every_spelling_of_a_path_each_named_as_asked(log, monkeypatch):
    """A relative and an absolute path (and a copy elsewhere) share one entry; each
    Recording names the path it was asked for, as reading that path does."""
    monkeypatch.chdir(log.parent)
    relative = Path("chirp.mcap")
    absolute = read_log_cached(log)
    assert len(entries()) == 1
    served = read_log_cached(relative)
    assert len(entries()) == 1
    assert_same(read_log(relative), served)
    assert_same(read_log(log), absolute)
    assert served.sources == ("chirp.mcap",) and absolute.sources == (str(log),)
