"""A decoded-log cache: read a log once, serve its :class:`Recording` from an ``.npz``.

``hopperid ingest``, ``identify``, ``update`` and ``run`` on the same logs decode each file
once. Entries live in one cache folder (``$XDG_CACHE_HOME/hopperid/logs``, by default
``~/.cache/hopperid/logs``; never beside the user's logs), as ``<log name>.<key>.npz``, and
hold the stamps and values of every stream (exact bits) and, as JSON, everything else of
the Recording (checks, warnings, history, read reports). Honesty:

- the key is the sha256 of the file's *content* (hashed on every read, about 20 ms per
  30 MB), of the full scales of the clipping check, of the cache format and of the ingest
  package's source, so an entry is never served for a changed or different file or by a
  changed reader; the path is not in the key: a log reached by a relative and an absolute
  path, or copied elsewhere, has one entry;
- the Recording names the path as given: an entry stores the path it was read by, and one
  served for another path has that path's every occurrence (sources, read reports,
  streams, warnings, history) replaced by the path asked for, so that it is what reading
  that path gives;
- the entry stores its key and is used only if it matches;
- a missing, unreadable or foreign entry is ignored and rewritten; a folder that cannot be
  written just means no caching. Entries are written atomically (temp file + rename).

``HOPPERID_LOG_CACHE`` names another cache folder, or ``off`` to turn caching off.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.ingest.checks import ChannelCount, Gap, StreamChecks
from hopperid.ingest.readers import read_log, warn_incomplete
from hopperid.ingest.recording import ReadReport, Recording, Stream

FORMAT = 2
ENV = "HOPPERID_LOG_CACHE"
FullScale = Mapping[str, Mapping[str, float]]


@functools.lru_cache(maxsize=1)
def _reader_digest() -> str:
    """sha256 over the ingest package's source (a changed reader invalidates entries)."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()


def cache_key(path: str | Path, full_scale: FullScale | None = None) -> str:
    """The key of a log's entry: sha256 of its content, full scales and the reader."""
    with open(path, "rb") as f:
        content = hashlib.file_digest(f, "sha256").hexdigest()
    scales = json.dumps({t: dict(c) for t, c in (full_scale or {}).items()}, sort_keys=True)
    head = json.dumps([FORMAT, content, scales, _reader_digest()])
    return hashlib.sha256(head.encode()).hexdigest()


def cache_folder() -> Path | None:
    """The one folder of the entries: ``$HOPPERID_LOG_CACHE``, else
    ``$XDG_CACHE_HOME/hopperid/logs`` (``~/.cache/hopperid/logs``); None when caching is off."""
    where = os.environ.get(ENV, "")
    if where.lower() == "off":
        return None
    if where:
        return Path(where)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hopperid" / "logs"


def cache_path(path: str | Path, key: str) -> Path | None:
    """Where the entry of ``path`` with ``key`` lives (None: caching is off)."""
    folder = cache_folder()
    return None if folder is None else folder / f"{Path(path).name}.{key[:32]}.npz"


def _checks(d: dict[str, Any]) -> StreamChecks:
    return StreamChecks(**{
        **d, "gap_locations": tuple(Gap(**g) for g in d["gap_locations"]),
        "duplicate_indices": tuple(d["duplicate_indices"]), "backward_indices": tuple(d["backward_indices"]),
        "nonfinite": tuple(ChannelCount(**c) for c in d["nonfinite"]),
        "clipped": tuple(ChannelCount(**c) for c in d["clipped"]),
        "full_scale": tuple(d["full_scale"]), "warnings": tuple(d["warnings"]),
    })


def _to_arrays(recording: Recording, key: str, path: str) -> dict[str, np.ndarray]:
    streams = [{f.name: getattr(s, f.name) for f in dataclasses.fields(s) if f.name not in ("stamp_ns", "time_s", "values", "checks")}
               | {"checks": dataclasses.asdict(s.checks)} for s in recording.streams]
    meta = {"key": key, "path": path, "sources": recording.sources, "warnings": recording.warnings, "history": recording.history,
            "reads": [dataclasses.asdict(r) for r in recording.reads], "streams": streams}
    arrays = {"meta": np.frombuffer(json.dumps(meta).encode(), np.uint8)}
    for k, s in enumerate(recording.streams):
        arrays[f"stamp_ns_{k}"], arrays[f"values_{k}"] = s.stamp_ns, s.values
    return arrays


def _relabelled(value: Any, stored: str, path: str) -> Any:
    """``value`` with ``stored`` (the path the entry was read by) replaced by ``path`` in
    every string."""
    if isinstance(value, str):
        return value.replace(stored, path)
    if isinstance(value, list):
        return [_relabelled(v, stored, path) for v in value]
    if isinstance(value, dict):
        return {k: _relabelled(v, stored, path) for k, v in value.items()}
    return value


def _from_arrays(data: Mapping[str, np.ndarray], key: str, path: str) -> Recording | None:
    meta = json.loads(data["meta"].tobytes())
    if meta["key"] != key:
        return None
    if meta["path"] != path:   # what names the file: sources, reports, streams' source, texts
        meta |= {k: _relabelled(meta[k], meta["path"], path) for k in ("sources", "warnings", "history", "reads")}
        for st in meta["streams"]:
            st["source"] = _relabelled(st["source"], meta["path"], path)
            st["checks"]["warnings"] = _relabelled(st["checks"]["warnings"], meta["path"], path)
    streams = []
    for k, s in enumerate(meta["streams"]):
        stamp_ns = data[f"stamp_ns_{k}"]
        streams.append(Stream(**{**s, "channels": tuple(s["channels"]), "units": tuple(s["units"]), "stamp_ns": stamp_ns,
                                 "time_s": stamp_ns * 1e-9, "values": data[f"values_{k}"], "checks": _checks(s["checks"])}))
    return Recording(sources=tuple(meta["sources"]), streams=tuple(streams), warnings=tuple(meta["warnings"]),
                     history=tuple(meta["history"]), reads=tuple(ReadReport(**r) for r in meta["reads"]))


def _load(entry: Path, key: str, path: str) -> Recording | None:
    try:
        with np.load(entry, allow_pickle=False) as data:
            return _from_arrays(data, key, path)
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError):
        return None  # absent, damaged or foreign: read the log again


def _store(entry: Path, recording: Recording, key: str, path: str) -> None:
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=entry.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **_to_arrays(recording, key, path))
        os.replace(tmp, entry)
    except OSError:
        return  # a read-only folder: no caching


def read_log_cached(path: str | Path, *, full_scale: FullScale | None = None) -> Recording:
    """:func:`hopperid.ingest.read_log`, served from the decoded-log cache when it holds
    this very file (same content and full scales, by whatever path); otherwise read and
    stored.

    Parameters and result as for :func:`hopperid.ingest.read_log` (the same Recording, bit
    for bit, and the same warnings for damaged files).
    """
    key = cache_key(path, full_scale)
    entry = cache_path(path, key)
    cached = _load(entry, key, str(path)) if entry is not None else None
    if cached is not None:
        warn_incomplete(cached, stacklevel=3)
        return cached
    recording = read_log(path, full_scale=full_scale)
    if entry is not None:
        _store(entry, recording, key, str(path))
    return recording
