"""``read_log``: one entry point for MCAP (ROS 2 CDR, JSON blocks), CSV and Parquet logs."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

from hopperid.errors import LogFormatError
from hopperid.ingest.mcap_file import read_mcap
from hopperid.ingest.recording import Recording, merge_recordings
from hopperid.memory import release_freed_heap
from hopperid.ingest.recover import MAGIC

_PARQUET_MAGIC = b"PAR1"


def log_kind(path: str | Path) -> str:
    """Tell a log's format: ``"mcap"``, ``"parquet"`` or ``"csv"``.

    Parameters
    ----------
    path : str or Path
        Judged by its first bytes (MCAP / Parquet magic), else its extension.

    Raises
    ------
    LogFormatError
        None of the three.
    """
    with open(path, "rb") as f:
        head = f.read(8)
    if head.startswith(MAGIC[:5]):  # b"\x89MCAP", any version
        return "mcap"
    if head.startswith(_PARQUET_MAGIC):
        return "parquet"
    suffix = Path(path).suffix.lower()
    if suffix in (".csv", ".txt"):
        return "csv"
    raise LogFormatError(f"{path}: not an MCAP, Parquet or CSV file (first bytes {head[:8]!r}, extension {suffix!r})")


def read_log(path: str | Path, *, full_scale: Mapping[str, Mapping[str, float]] | None = None) -> Recording:
    """Read one log file into a :class:`Recording`, whatever its format.

    Parameters
    ----------
    path : str or Path
        An MCAP file (ROS 2 CDR or JSON-block channels), a CSV or a Parquet table.
    full_scale : mapping, optional
        ``{topic: {channel: full scale}}`` used by the clipping check (channel's unit,
        e.g. m/s^2); see :func:`hopperid.ingest.setup.full_scales`.

    Returns
    -------
    Recording
        Raw values as logged, in file order, with checks, warnings and the read report.

    Raises
    ------
    LogFormatError
        Unknown format, malformed content, or a damaged file with nothing recoverable.
    """
    kind = log_kind(path)
    if kind == "mcap":
        recording = read_mcap(str(path), full_scale=full_scale)
    else:
        from hopperid.ingest.tables import read_table  # pandas: only for tables

        recording = read_table(str(path), full_scale=dict(full_scale or {}))
    warn_incomplete(recording, stacklevel=3)
    release_freed_heap()   # the decoding's transients, before the stages that follow
    return recording


def warn_incomplete(recording: Recording, stacklevel: int = 2) -> None:
    """Warn once per damaged or incomplete file read into ``recording``."""
    for report in recording.reads:
        if not report.complete:
            warnings.warn(f"{report.source}: damaged or incomplete: {report.reason} at byte {report.stopped_at_byte}; "
                          f"recovered {report.messages_recovered} messages (see Recording.warnings)", stacklevel=stacklevel)


def read_logs(paths: Sequence[str | Path], *, full_scale: Mapping[str, Mapping[str, float]] | None = None) -> Recording:
    """Read several logs and merge them (see :func:`merge_recordings`).

    Parameters
    ----------
    paths : sequence of str or Path
    full_scale : mapping, optional
        As for :func:`read_log`.
    """
    return merge_recordings([read_log(p, full_scale=full_scale) for p in paths])
