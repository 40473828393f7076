"""Raw signals on the ``time`` timeline, with gaps and clipped samples marked.

What no one can see is not sent: a channel longer than ``2 * BUCKETS`` samples is logged as
its min/max envelope (each bucket of consecutive samples keeps its smallest and largest
sample, at their own times and in time order), so the drawn envelope is the data's at any
zoom down to a bucket. The raw samples stay in the results (``review-inputs.npz``). The
viewer's aggregation is min/max too: it never averages vibration away.

A channel whose mean dominates its variation (an accelerometer axis reading gravity) is
plotted as its dynamic part, ``value - mean``; the series name states the mean removed.
Axis colours are x red, y green, z blue in every plot (as the 3D sensor axes). A stream is
one plot (one view: the viewer's load time grows with views times entities); when it holds
several quantities (acceleration and angular velocity), the series are named by quantity
and the second quantity's colours are darker.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import StreamTrace
from hopperid.formatting import format_value
from hopperid.review.paths import TIME, channel_path, split_channel, stream_path
from hopperid.review.plot2d import envelope_index

CLIP_COLOUR = (230, 40, 40)
GAP_COLOUR = (255, 160, 0)
AXIS_COLOURS = {"x": (220, 40, 40), "y": (30, 160, 60), "z": (40, 90, 230)}
OTHER_COLOURS = ((120, 60, 170), (20, 20, 20), (150, 110, 0))
BUCKETS = 500


def time_index(time_s: np.ndarray) -> rr.TimeColumn:
    """The ``time`` index of samples at ``time_s`` [s], rounded to whole ns (rerun truncates floats)."""
    return rr.TimeColumn(TIME, duration=np.rint(np.asarray(time_s) * 1e9).astype("timedelta64[ns]"))


def dynamic_offset(values: np.ndarray) -> float:
    """The mean removed before plotting (0 unless it exceeds the standard deviation)."""
    finite = values[np.isfinite(values)]
    if finite.size < 2:
        return 0.0
    mean = float(finite.mean())
    return mean if abs(mean) > finite.std() else 0.0


def channel_colour(channel: str, c: int, group: int = 0) -> tuple[int, int, int]:
    """x red, y green, z blue; other channels distinct fixed colours; darker for the
    stream's second and later quantity ``group``."""
    colour = AXIS_COLOURS.get(split_channel(channel)[1], OTHER_COLOURS[c % len(OTHER_COLOURS)])
    return colour if group == 0 else tuple(int(v * 0.55) for v in colour)


def series_name(trace: StreamTrace, c: int, offset: float) -> str:
    """``x [m/s²]``, ``x - 9.81 [m/s²] (mean)``; prefixed by the quantity when the stream has several."""
    group, leaf = split_channel(trace.channels[c])
    leaf = f"{group} {leaf}" if len(_groups(trace)) > 1 and group != leaf else leaf
    unit = f" [{trace.units[c]}]" if trace.units[c] else ""
    return f"{leaf} - {format_value(offset)}{unit} (mean)" if offset else f"{leaf}{unit}"


def group_path(trace: StreamTrace, members: list[int]) -> str:
    """Entity of one quantity group (``.../linear_acceleration``): one plot, one series per axis."""
    return channel_path(trace.log, trace.topic, trace.channels[members[0]]).rsplit("/", 1)[0]


def log_group(rec: rr.RecordingStream, trace: StreamTrace, members: list[int], group: int = 0) -> None:
    """The channels of one quantity as the series of one entity (min/max aggregated): the
    samples kept are the union of every member's envelope, so each keeps its extremes."""
    path = group_path(trace, members)
    values = trace.values[members]
    offsets = np.array([dynamic_offset(v) for v in values])
    rr.log(path, rr.SeriesLines(names=[series_name(trace, c, o) for c, o in zip(members, offsets)],
                                colors=[channel_colour(trace.channels[c], c, group) for c in members],
                                aggregation_policy=rr.components.AggregationPolicy.MinMax), static=True, recording=rec)
    keep = np.unique(np.concatenate([envelope_index(v, BUCKETS) for v in values]))
    rr.send_columns(path, indexes=[time_index(trace.time_s[keep])],
                    columns=rr.Scalars.columns(scalars=(values[:, keep] - offsets[:, None]).T), recording=rec)
    for c, offset in zip(members, offsets):
        clipped = trace.clipped_index[c]
        if clipped.size:
            mark = f"{channel_path(trace.log, trace.topic, trace.channels[c])}_clipped"
            rr.log(mark, rr.SeriesPoints(names=f"{trace.channels[c]} clipped", colors=CLIP_COLOUR, markers="cross",
                                         marker_sizes=4.0), static=True, recording=rec)
            rr.send_columns(mark, indexes=[time_index(trace.time_s[clipped])],
                            columns=rr.Scalars.columns(scalars=trace.values[c, clipped] - offset), recording=rec)


def _groups(trace: StreamTrace) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for c, channel in enumerate(trace.channels):
        groups.setdefault(split_channel(channel)[0], []).append(c)
    return groups


def log_gaps(rec: rr.RecordingStream, trace: StreamTrace) -> None:
    """Gaps: an orange marker per quantity plot (at the last sample before the gap) and a
    text-log line per gap on the ``time`` timeline."""
    if not trace.gap_index.size:
        return
    before = trace.gap_index - 1
    times = trace.time_s[before]
    for members in _groups(trace).values():
        path = f"{group_path(trace, members)}/gaps"
        first = trace.values[members[0]]
        rr.log(path, rr.SeriesPoints(names="gap", colors=GAP_COLOUR, markers="down", marker_sizes=6.0),
               static=True, recording=rec)
        rr.send_columns(path, indexes=[time_index(times)],
                        columns=rr.Scalars.columns(scalars=first[before] - dynamic_offset(first)), recording=rec)
    text = [f"gap: {m} samples missing after t = {t:.6f} s (sample {i})"
            for m, t, i in zip(trace.gap_missing, times, trace.gap_index)]
    rr.send_columns(f"{stream_path(trace.log, trace.topic)}/events", indexes=[time_index(times)],
                    columns=rr.TextLog.columns(text=text, level=["WARN"] * len(text)), recording=rec)


def log_stream(rec: rr.RecordingStream, trace: StreamTrace) -> None:
    """Every channel of one stream (a plot per quantity), its gaps and its clipped samples."""
    for g, members in enumerate(_groups(trace).values()):
        log_group(rec, trace, members, g)
    log_gaps(rec, trace)


def quantity_groups(trace: StreamTrace) -> tuple[str, ...]:
    """Entity paths of the stream's quantity groups (one time-series plot each)."""
    return tuple(group_path(trace, m) for m in _groups(trace).values())


def sample_count(trace: StreamTrace) -> int:
    """Scalars logged for the stream (for benchmarks)."""
    return int(np.prod(trace.values.shape))
