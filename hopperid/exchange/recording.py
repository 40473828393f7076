"""Universal files of time histories as a :class:`~hopperid.ingest.Recording`.

``hopperid ingest FILE.uff`` reports them as it reports logs: each file is one stream
(topic ``uff:<file name>``) whose channels are the datasets' node/direction labels
(``"12+Z"``), values in SI, stamps from the time axis; datasets hopperid does not use are
named in the recording's warnings, as are repeated channel labels.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.exchange.functions import time_histories
from hopperid.exchange.read import read_uff
from hopperid.ingest.recording import ReadReport, Recording, make_stream, merge_recordings

#: Message type of a universal file's time-history stream.
UFF_TIME = "uff/58 time history"


def uff_recording(path: str | Path) -> Recording:
    """The time histories of one universal file as a one-stream recording.

    Parameters
    ----------
    path : str or Path

    Raises
    ------
    LogFormatError
        Not a universal file, no time history, or time axes that differ (the message
        names the file and dataset).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        uff = read_uff(path)
        history = time_histories(uff.functions)
    stamps = np.rint(np.asarray(history.time_s) * 1e9).astype(np.int64)
    stream = make_stream(f"uff:{Path(path).name}", UFF_TIME, "uff", stamps,
                         [d.label for d in history.channels], list(history.units),
                         np.asarray(history.values, dtype=float), str(path))
    notes = tuple(str(w.message) for w in caught)
    report = ReadReport(str(path), int(len(history.channels)), 0, True, -1, "", "", 0)
    return Recording((str(path),), (stream,), notes + stream.checks.warnings,
                     (f"read {len(history.channels)} time histories (dataset 58, function "
                      f"type 1) of {path}",), (report,))


def uff_recordings(paths: Sequence[str | Path]) -> Recording:
    """:func:`uff_recording` of each file, merged."""
    return merge_recordings([uff_recording(p) for p in paths])
