"""CSV and Parquet tables (through pandas) <-> recordings.

Column names (docs/formats.md):

- ``stamp_ns`` (int) or ``time_s`` (float): the time of every channel without its own;
- ``TOPIC:stamp_ns`` / ``TOPIC:time_s``: the time of that topic's channels;
- ``TOPIC:FIELD [UNIT]``, e.g. ``/rig/imu/s1:linear_acceleration.x [m/s^2]``; without
  ``TOPIC:`` the topic is ``/`` + the file's stem.

A row belongs to a topic where the topic's time cell is filled: topics of different
lengths or rates share a table, the shorter padded with empty cells. An empty channel
cell in a row with a time is NaN.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from hopperid.errors import LogFormatError
from hopperid.ingest.recording import KNOWN_CHANNELS, ReadReport, Recording, Stream, make_stream
from hopperid.ingest.units import to_si

_CHANNEL = re.compile(r"^(?:(?P<topic>[^:\[\]]+):)?(?P<field>[^:\[\]]+?)\s*\[(?P<unit>[^\]]*)\]$")
_TIME = ("stamp_ns", "time_s")


def _parse_columns(columns: list[str], path: str) -> tuple[dict[str, str], dict[str, list[tuple[str, str, str]]]]:
    """Map topic -> its time column ("" key: the shared one), topic -> [(column, field, unit)]."""
    default_topic = "/" + Path(path).stem
    times: dict[str, str] = {}
    chans: dict[str, list[tuple[str, str, str]]] = {}
    for col in columns:
        topic, _, last = col.rpartition(":")
        if last in _TIME:
            if topic in times:
                raise LogFormatError(f"{path}: two time columns for {topic or 'the table'}: {times[topic]!r} and {col!r}")
            times[topic] = col
            continue
        m = _CHANNEL.match(col)
        if m is None:
            raise LogFormatError(f"{path}: column {col!r} is neither a time column ({', '.join(_TIME)}) nor 'TOPIC:FIELD [UNIT]'")
        chans.setdefault(m["topic"] or default_topic, []).append((col, m["field"], m["unit"].strip()))
    for topic in chans:
        if topic not in times and "" not in times:
            raise LogFormatError(f"{path}: no time column for topic {topic} (need stamp_ns, time_s or {topic}:stamp_ns)")
    return times, chans


def _stamps(frame: pd.DataFrame, col: str) -> tuple[np.ndarray, np.ndarray, str]:
    """Stamps [ns] of the filled rows, the filled-row mask, and a history note."""
    s = frame[col]
    mask = s.notna().to_numpy()
    if col.endswith("stamp_ns"):
        return s[mask].astype("int64").to_numpy(), mask, ""
    t = s[mask].astype("float64").to_numpy()
    return np.rint(t * 1e9).astype(np.int64), mask, f"derived stamp_ns from {col} (rounded to the nearest ns)"


def _message_type(fields: list[str]) -> str:
    for mtype, known in KNOWN_CHANNELS.items():
        if set(fields) <= {c for c, _ in known}:
            return mtype
    return "table"


def _topic_stream(frame: pd.DataFrame, topic: str, tcol: str, cols: list[tuple[str, str, str]], path: str, enc: str, full_scale: dict) -> tuple[Stream, list[str], list[str]]:
    stamps, mask, note = _stamps(frame, tcol)
    values, units, history = [], [], [f"{topic}: {note}"] if note else []
    for col, field, unit in cols:
        v, u, n = to_si(frame[col].to_numpy(dtype=np.float64, na_value=np.nan)[mask], field, unit, f"{path}, topic {topic}")
        values.append(v)
        units.append(u)
        history += [f"{topic}: {n}"] if n else []
    orphans = int((frame[[c for c, _, _ in cols]].notna().any(axis=1).to_numpy() & ~mask).sum())
    warnings = [f"{path}: {topic}: {orphans} rows have values but no time in {tcol}; left out"] if orphans else []
    fields = [f for _, f, _ in cols]
    fs = [full_scale.get(topic, {}).get(f, np.nan) for f in fields]
    s = make_stream(topic, _message_type(fields), enc, stamps, fields, units, np.array(values).reshape(len(fields), -1), path, fs)
    return s, warnings + list(s.checks.warnings), history


def exact_floats() -> dict[str, str]:
    """``read_csv`` options that read every ``%.17g`` float back bit for bit: before pandas
    3.1 the default C parser is 1 ulp off on about a third of them (seen with pandas 3.0.6
    on numpy 2.0.0), so the ``round_trip`` parser; from 3.1 the default is exact and
    ``float_precision`` deprecated."""
    major, minor = (int(part) for part in pd.__version__.split(".")[:2])
    return {} if (major, minor) >= (3, 1) else {"float_precision": "round_trip"}


def _load(path: str, enc: str) -> pd.DataFrame:
    try:
        if enc == "csv":
            header = list(pd.read_csv(path, nrows=0).columns)
            dtypes = {c: ("Int64" if c.endswith("stamp_ns") else "float64") for c in header}
            return pd.read_csv(path, dtype=dtypes, **exact_floats())
        # int64 columns as nullable Int64: padded stamp cells must not turn stamps into floats
        return pq.read_table(path).to_pandas(types_mapper={pa.int64(): pd.Int64Dtype()}.get)
    except (ValueError, TypeError, OSError, pd.errors.ParserError) as exc:
        if isinstance(exc, (FileNotFoundError, IsADirectoryError, PermissionError)):
            raise
        raise LogFormatError(f"{path}: cannot read as {enc} ({type(exc).__name__}: {exc})") from None


def read_table(path: str, *, full_scale: dict | None = None) -> Recording:
    """Read a CSV or Parquet table into a recording (column grammar above).

    The format is told from the content (Parquet's ``PAR1`` magic), whatever the name.

    Parameters
    ----------
    path : str
    full_scale : dict, optional
        ``{topic: {channel: full scale}}`` for the clipping check.

    Raises
    ------
    LogFormatError
        Unparseable file, a column name outside the grammar, no time for a topic,
        an unknown unit.
    """
    path = str(path)
    with open(path, "rb") as fh:     # by content, as docs/formats.md says, not by name
        enc = "parquet" if fh.read(4) == b"PAR1" else "csv"
    frame = _load(path, enc)
    if frame.shape[0] == 0:
        raise LogFormatError(f"{path}: the {enc} table has no rows (only its header): "
                             "nothing to read")
    times, chans = _parse_columns([str(c) for c in frame.columns], path)
    streams, warnings, history = [], [], []
    for topic, cols in chans.items():
        s, w, h = _topic_stream(frame, topic, times.get(topic, times.get("")), cols, path, enc, full_scale or {})
        streams.append(s)
        warnings += w
        history += h
    report = ReadReport(source=path, messages_read=int(frame.shape[0]))
    return Recording(sources=(path,), streams=tuple(streams), warnings=tuple(warnings), history=tuple(history), reads=(report,))


def recording_to_frame(recording: Recording) -> pd.DataFrame:
    """One table for all streams of ``recording``.

    Parameters
    ----------
    recording : Recording

    Returns
    -------
    DataFrame
        A shared ``stamp_ns`` column when all stamps agree, else one ``TOPIC:stamp_ns``
        column per topic (nullable Int64); shorter topics padded with empty cells.
    """
    streams = recording.streams
    n = max((s.samples for s in streams), default=0)
    shared = len(streams) > 0 and all(np.array_equal(s.stamp_ns, streams[0].stamp_ns) for s in streams)
    cols: dict[str, object] = {}
    if shared:
        cols["stamp_ns"] = pd.array(streams[0].stamp_ns, dtype="Int64")
    for s in streams:
        pad = n - s.samples
        if not shared:
            cols[f"{s.topic}:stamp_ns"] = pd.array(list(s.stamp_ns.tolist()) + [None] * pad, dtype="Int64")
        for c, (ch, unit) in enumerate(zip(s.channels, s.units)):
            cols[f"{s.topic}:{ch} [{unit}]"] = np.concatenate([s.values[c], np.full(pad, np.nan)])
    return pd.DataFrame(cols)


def write_table(recording: Recording, path: str | Path, fmt: str) -> None:
    """Write a recording as a table.

    Parameters
    ----------
    recording : Recording
    path : str or Path
    fmt : {"csv", "parquet"}
        CSV floats are written as ``%.17g`` (lossless).
    """
    frame = recording_to_frame(recording)
    if fmt == "csv":
        frame.to_csv(path, index=False, float_format="%.17g")
    else:
        frame.to_parquet(path, index=False)
