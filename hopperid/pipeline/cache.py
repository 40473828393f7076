"""A content-keyed cache of :class:`~hopperid.pipeline.results.TestResult`.

The key is the sha256 of: the sha256 of every log file (with its path, since the
document records it), of the setup and model files' content, of the settings that change
the result (everything but ``pipeline.out``, ``pipeline.logs`` patterns, ``[campaign]`` and
``[review]``), the hopperid version and a digest of hopperid's source files (so editing
the code invalidates the cache during development). Entries are pickles
(``<dir>/<key>.pkl``, written atomically): ``review_inputs`` is opaque to the pipeline.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import json
import os
import pickle
import warnings
from collections.abc import Sequence
from pathlib import Path

from hopperid.ingest import load_setup
from hopperid.pipeline.outputs import file_sha256
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings

_IGNORED = ("campaign", "review")
_IGNORED_PIPELINE = ("out", "logs")


def hopperid_version() -> str:
    """The installed hopperid version ("unknown" when not installed)."""
    try:
        return importlib.metadata.version("hopperid")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """sha256 over hopperid's ``*.py`` files (relative path and content), sorted."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def model_file(settings: PipelineSettings) -> Path:
    """The model file: ``[pipeline] model`` or else the setup's ``[rig] model``."""
    return settings.pipeline.model or load_setup(settings.pipeline.setup).model


def settings_that_matter(settings: PipelineSettings) -> dict:
    """The settings as a dict without the keys that do not change a test's result."""
    raw = dataclasses.asdict(settings)
    for key in _IGNORED:
        raw.pop(key, None)
    for key in _IGNORED_PIPELINE:
        raw["pipeline"].pop(key, None)
    return raw


def cache_key(settings: PipelineSettings, logs: Sequence[Path]) -> str:
    """The hex sha256 cache key of one test (see the module docstring)."""
    parts = {
        "version": hopperid_version(),
        "source": source_digest(),
        "settings": settings_that_matter(settings),
        "logs": [[str(p), file_sha256(p)] for p in logs],
        "setup": file_sha256(settings.pipeline.setup),
        "model": file_sha256(model_file(settings)),
    }
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def load_cached(cache_dir: str | Path, key: str) -> TestResult | None:
    """The cached result for ``key``, or None (a missing or unreadable entry is a miss)."""
    path = Path(cache_dir) / f"{key}.pkl"
    if not path.exists():
        return None
    try:
        with open(path, "rb") as fh:
            result = pickle.load(fh)
    except Exception as exc:  # a damaged entry: recompute  # noqa: BLE001
        warnings.warn(f"cache entry {path} is unreadable ({exc}); recomputing", stacklevel=2)
        return None
    return result if isinstance(result, TestResult) else None


def store_cached(cache_dir: str | Path, key: str, result: TestResult) -> Path | None:
    """Store ``result`` under ``key``; return the entry, or None when it cannot be pickled
    or written (a full or read-only disk: the cache is an aid, never an error)."""
    directory = Path(cache_dir)
    path = directory / f"{key}.pkl"
    tmp = directory / f".{key}.{os.getpid()}.tmp"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as fh:
            pickle.dump(result, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        _remove(tmp)
        warnings.warn(f"result not cached: it cannot be pickled ({exc})", stacklevel=2)
        return None
    except OSError as exc:
        _remove(tmp)
        warnings.warn(f"result not cached: cannot write {directory} "
                      f"({exc.strerror or exc})", stacklevel=2)
        return None
    return path


def _remove(path: Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass
