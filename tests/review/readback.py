"""Read a review recording back: rows per entity, as numpy, via ``rerun.chunk.RrdReader``."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr


def read_entities(path: Path) -> dict[str, list[pa.RecordBatch]]:
    """Record batches of the recording's data chunks, by entity path (leading ``/`` dropped)."""
    out: dict[str, list[pa.RecordBatch]] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).store().stream():
        out[str(chunk.entity_path).lstrip("/")].append(chunk.to_record_batch())
    return dict(out)


def column(batches: list[pa.RecordBatch], name: str) -> list:
    """Every row of one column, concatenated over the entity's chunks, as Python values."""
    rows: list = []
    for b in batches:
        if name in b.schema.names:
            rows.extend(b.column(name).to_pylist())
    return rows


def index(batches: list[pa.RecordBatch], timeline: str) -> np.ndarray:
    """The index column of ``timeline`` [ns for durations, integers for sequences]."""
    vals = [b.column(timeline).cast(pa.int64()).to_numpy() for b in batches if timeline in b.schema.names]
    return np.concatenate(vals) if vals else np.zeros(0, np.int64)


def tensor(row: list) -> np.ndarray:
    """One TensorData row read back (``[{"shape", "names", "buffer"}]``) as an array."""
    cell = row[0]
    return np.asarray(cell["buffer"], dtype=np.float64).reshape(cell["shape"])
