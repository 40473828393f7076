"""One consistent set of outputs in a folder, or none.

A run writes its files into a staging folder inside the output folder, then moves them into
place and records them (name and sha256) in the marker ``.outputs.json``. While files are
being moved the marker says ``"state": "moving"`` and lists every name of the old and the
new set, so a run killed at any moment leaves a folder that the next run recognises as
incomplete and rewrites, deleting every file of the earlier set that the new one does not
have (no stale ``frf_1.png``). A folder counts as up to date only when the marker is
complete and every file still has its recorded hash.

The folder must be empty, or one this module wrote (it has the marker), unless ``force``;
a file of ours that was changed since (its hash differs) is refused too, and no output may
be an input of the run.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path

from hopperid.errors import OutputError

#: Records which cache key the files in an output folder were written from, and their hashes.
OUTPUTS_MARKER = ".outputs.json"
STAGING_PREFIX = ".staging-"
#: The run's cache folder inside an output folder (kept across runs, never an output).
CACHE_DIR = ".cache"


def file_sha256(path: str | Path) -> str:
    """Hex sha256 of a file's bytes (the outputs' hashes, the cache key's inputs, the
    results' log hashes)."""
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def read_marker(out_dir: Path) -> dict | None:
    """The marker's content, or None when there is none (or it is unreadable)."""
    try:
        raw = json.loads((out_dir / OUTPUTS_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return raw if isinstance(raw, dict) else None


def _write_marker(out_dir: Path, content: dict) -> None:
    tmp = out_dir / f"{STAGING_PREFIX}marker-{os.getpid()}.tmp"
    tmp.write_text(json.dumps(content, indent=1), encoding="utf-8")
    os.replace(tmp, out_dir / OUTPUTS_MARKER)


def up_to_date(out_dir: Path, key: str, plots: bool) -> dict[str, Path] | None:
    """The files of the complete set written from cache ``key`` (with plots, when ``plots``),
    if every one still has its recorded hash; else None."""
    raw = read_marker(out_dir)
    if not key or raw is None or raw.get("state") != "complete" or raw.get("key") != key:
        return None
    if plots and not raw.get("plots", False):
        return None
    files = {name: out_dir / rel for name, rel in raw.get("files", {}).items()}
    hashes = raw.get("sha256", {})
    for rel in raw.get("files", {}).values():
        path = out_dir / rel
        if not path.is_file() or file_sha256(path) != hashes.get(rel):
            return None
    return files


def _ours(raw: dict | None) -> dict[str, set[str]]:
    """Name -> hashes the marker knows for it (the old and the new set while moving)."""
    known: dict[str, set[str]] = {}
    for rel, digest in (raw or {}).get("sha256", {}).items():
        known.setdefault(rel, set()).add(digest)
    for rel, digests in (raw or {}).get("previous", {}).items():
        known.setdefault(rel, set()).update(digests)
    return known


def check_out_dir(out_dir: Path, inputs: Iterable[Path], force: bool, option: str) -> None:
    """Refuse ``out_dir`` if it is a file, an input, or a non-empty folder we did not write.

    Raises
    ------
    OutputError
        Named by ``option`` (e.g. ``--out``), unless ``force`` for a foreign folder.
    """
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: {option} is a file, not a folder")
    resolved = {Path(p).resolve() for p in inputs}
    if out_dir.resolve() in resolved:
        raise OutputError(f"{out_dir}: {option} is an input of the run")
    if force or not out_dir.is_dir() or read_marker(out_dir) is not None:
        return

    foreign = sorted(p.name for p in out_dir.iterdir()
                     if p.name != CACHE_DIR and not p.name.startswith(STAGING_PREFIX))
    if foreign:
        raise OutputError(f"{out_dir}: {option} is a non-empty folder that hopperid did not "
                          f"write (it holds {', '.join(foreign[:3])}"
                          f"{', ...' if len(foreign) > 3 else ''}); choose another folder "
                          "or pass --force")


def _check_swap(out_dir: Path, names: set[str], raw: dict | None, inputs: set[Path],
                force: bool) -> None:
    known = _ours(raw)
    for rel in sorted(names):
        path = out_dir / rel
        if path.resolve() in inputs:
            raise OutputError(f"{path}: an output of the run is also one of its inputs; "
                              "choose another output folder")
        if force or not path.exists():
            continue
        if rel not in known:
            raise OutputError(f"{path}: exists and hopperid did not write it; move it or "
                              "pass --force")
        if file_sha256(path) not in known[rel]:
            raise OutputError(f"{path}: changed since hopperid wrote it; move it or pass "
                              "--force")


def _owner_alive(path: Path) -> bool:
    """Whether the process that named a staging entry (``.staging-<pid>-...``, or
    ``.staging-marker-<pid>.tmp``) still runs (then it is another run's, in use)."""
    parts = path.name[len(STAGING_PREFIX):].replace(".", "-").split("-")
    pid = next((int(p) for p in parts if p.isdigit()), None)
    if pid is None or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):
        return False
    except OSError:                  # another user's process: alive
        return True
    return True


def remove_leftovers(out_dir: Path) -> None:
    """Delete the staging folders and temporary markers a killed run left in ``out_dir``
    (not those of a run still going: two runs into one folder, the loser lost its files)."""
    for old in out_dir.glob(f"{STAGING_PREFIX}*"):
        if _owner_alive(old):
            continue
        if old.is_dir():
            shutil.rmtree(old, ignore_errors=True)
        else:
            old.unlink(missing_ok=True)


def write_output_set(out_dir: Path, write: Callable[[Path], dict[str, Path]], key: str,
                     plots: bool, inputs: Iterable[Path] = (), force: bool = False
                     ) -> dict[str, Path]:
    """Write a set of outputs with ``write(folder) -> {name: path}`` and move it into place.

    Returns
    -------
    dict of str to Path
        The files in ``out_dir``.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_leftovers(out_dir)
    stage = out_dir / f"{STAGING_PREFIX}{os.getpid()}-{uuid.uuid4().hex[:12]}"
    stage.mkdir()
    try:
        staged = write(stage)
        rel = {name: str(p.relative_to(stage)) for name, p in staged.items()}
        hashes = {r: file_sha256(stage / r) for r in rel.values()}
        raw = read_marker(out_dir)
        old = _ours(raw)
        stale = set(old) - set(hashes)
        _check_swap(out_dir, set(hashes) | stale, raw, {Path(p).resolve() for p in inputs},
                    force)
        _write_marker(out_dir, {"state": "moving", "key": key, "plots": plots, "files": rel,
                                "sha256": hashes,
                                "previous": {r: sorted(h) for r, h in old.items()}})
        for name in stale:
            (out_dir / name).unlink(missing_ok=True)
        for r in rel.values():
            (out_dir / r).parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / r, out_dir / r)
        _write_marker(out_dir, {"state": "complete", "key": key, "plots": plots,
                                "files": rel, "sha256": hashes})
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return {name: out_dir / r for name, r in rel.items()}
