"""Raw signals on the ``time`` timeline, with gaps and clipped samples marked."""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import StreamTrace
from hopperid.review.paths import TIME, channel_path, split_channel, stream_path

CLIP_COLOUR = (230, 40, 40)
GAP_COLOUR = (255, 160, 0)


def time_index(time_s: np.ndarray) -> rr.TimeColumn:
    """The ``time`` index of samples at ``time_s`` [s], rounded to whole ns (rerun truncates floats)."""
    return rr.TimeColumn(TIME, duration=np.rint(np.asarray(time_s) * 1e9).astype("timedelta64[ns]"))


def _groups(trace: StreamTrace) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for c, channel in enumerate(trace.channels):
        groups.setdefault(split_channel(channel)[0], []).append(c)
    return groups


def log_channel(rec: rr.RecordingStream, trace: StreamTrace, c: int) -> None:
    """One channel as a line series, in bulk, and its clipped samples as red crosses."""
    path = channel_path(trace.log, trace.topic, trace.channels[c])
    unit = f" [{trace.units[c]}]" if trace.units[c] else ""
    rr.log(path, rr.SeriesLines(names=f"{split_channel(trace.channels[c])[1]}{unit}"), static=True, recording=rec)
    rr.send_columns(path, indexes=[time_index(trace.time_s)],
                    columns=rr.Scalars.columns(scalars=trace.values[c]), recording=rec)
    clipped = trace.clipped_index[c]
    if clipped.size:
        rr.log(f"{path}_clipped", rr.SeriesPoints(names=f"{trace.channels[c]} clipped", colors=CLIP_COLOUR,
                                                   markers="cross", marker_sizes=4.0), static=True, recording=rec)
        rr.send_columns(f"{path}_clipped", indexes=[time_index(trace.time_s[clipped])],
                        columns=rr.Scalars.columns(scalars=trace.values[c, clipped]), recording=rec)


def log_gaps(rec: rr.RecordingStream, trace: StreamTrace) -> None:
    """Gaps: an orange marker per quantity plot (at the last sample before the gap) and a
    text-log line per gap on the ``time`` timeline."""
    if not trace.gap_index.size:
        return
    before = trace.gap_index - 1
    times = trace.time_s[before]
    for group, members in _groups(trace).items():
        path = f"{channel_path(trace.log, trace.topic, trace.channels[members[0]]).rsplit('/', 1)[0]}/gaps"
        rr.log(path, rr.SeriesPoints(names="gap", colors=GAP_COLOUR, markers="down", marker_sizes=6.0),
               static=True, recording=rec)
        rr.send_columns(path, indexes=[time_index(times)],
                        columns=rr.Scalars.columns(scalars=trace.values[members[0], before]), recording=rec)
    text = [f"gap: {m} samples missing after t = {t:.6f} s (sample {i})"
            for m, t, i in zip(trace.gap_missing, times, trace.gap_index)]
    rr.send_columns(f"{stream_path(trace.log, trace.topic)}/events", indexes=[time_index(times)],
                    columns=rr.TextLog.columns(text=text, level=["WARN"] * len(text)), recording=rec)


def log_stream(rec: rr.RecordingStream, trace: StreamTrace) -> None:
    """Every channel of one stream, its gaps and its clipped samples."""
    for c in range(len(trace.channels)):
        log_channel(rec, trace, c)
    log_gaps(rec, trace)


def quantity_groups(trace: StreamTrace) -> tuple[str, ...]:
    """Entity paths of the stream's quantity groups (one time-series plot each)."""
    return tuple(channel_path(trace.log, trace.topic, trace.channels[m[0]]).rsplit("/", 1)[0]
                 for m in _groups(trace).values())


def sample_count(trace: StreamTrace) -> int:
    """Scalars logged for the stream (for benchmarks)."""
    return int(np.prod(trace.values.shape))
