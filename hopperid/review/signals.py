"""Raw signals as strip charts over time [s]: per log one static 2D scene, a plot per stream
and quantity, with gaps and clipped samples marked.

A log is one view of three entities (``signals/<log>/frame``, ``/data``, ``/marks``), not a
time-series view per stream: the web viewer's load time grows with the views (14 time-series
views were the largest part of it). The plots are static, so they read on every timeline;
scroll to zoom. The gap log of a stream is on the ``time`` timeline
(``signals/<log>/<topic>/events``).

What no one can see is not sent: each curve is its min/max envelope
(:func:`hopperid.review.plot2d.curves`; every drawn point is a sample, the extremes of every
bucket are kept), so vibration is never averaged away. The raw samples stay in the results
(``review-inputs.npz``).

A channel whose mean dominates its variation (an accelerometer axis reading gravity) is
plotted as its dynamic part, ``value - mean``; the legend states the mean removed. Axis
colours are x red, y green, z blue in every plot (as the 3D sensor axes).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from hopperid.formatting import format_value
from hopperid.review.inputs import StreamTrace
from hopperid.review.paths import TIME, log_path, split_channel, stream_path
from hopperid.review.plot2d import Labels, Lines, Plot, axes, cell_origin, curves, legend, log_plot, scene_bounds

CLIP_COLOUR = (230, 40, 40)
GAP_COLOUR = (255, 160, 0)
AXIS_COLOURS = {"x": (220, 40, 40), "y": (30, 160, 60), "z": (40, 90, 230)}
OTHER_COLOURS = ((120, 60, 170), (20, 20, 20), (150, 110, 0))
#: Strip charts per row, their box size and the scene distance between boxes (room for the
#: titles and the legend right of each box).
COLUMNS = 2
STRIP_WIDTH, STRIP_HEIGHT = 320.0, 60.0
PITCH = (470.0, 135.0)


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


def channel_colour(channel: str, c: int) -> tuple[int, int, int]:
    """x red, y green, z blue; other channels distinct fixed colours."""
    return AXIS_COLOURS.get(split_channel(channel)[1], OTHER_COLOURS[c % len(OTHER_COLOURS)])


def series_name(trace: StreamTrace, c: int, offset: float) -> str:
    """``x``, ``z - 9.81 (mean)``: the channel's axis (its quantity and unit head the plot)."""
    leaf = split_channel(trace.channels[c])[1]
    return f"{leaf} - {format_value(offset)} (mean)" if offset else leaf


def quantity_groups(trace: StreamTrace) -> dict[str, list[int]]:
    """The stream's channels by quantity (``linear_acceleration``: x, y, z), in order."""
    groups: dict[str, list[int]] = {}
    for c, channel in enumerate(trace.channels):
        groups.setdefault(split_channel(channel)[0], []).append(c)
    return groups


def strip_cells(traces: Sequence[StreamTrace]) -> list[tuple[int, list[int]]]:
    """``(stream, channels)`` of every strip chart of one log: a plot per stream and quantity."""
    return [(k, members) for k, trace in enumerate(traces) for members in quantity_groups(trace).values()]


def _finite_range(values: np.ndarray) -> tuple[float, float]:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return -1.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0)
    return lo - pad, hi + pad


def strip_plot(traces: Sequence[StreamTrace], cell: int) -> Plot:
    """Strip chart ``cell`` of one log: time [s] over the log's span, the quantity's values
    (less their dominant means) over their range."""
    k, members = strip_cells(traces)[cell]
    trace = traces[k]
    spans = [(float(t.time_s.min()), float(t.time_s.max())) for t in traces if t.time_s.size]
    t0, t1 = (min(a for a, _ in spans), max(b for _, b in spans)) if spans else (0.0, 0.0)
    values = trace.values[members] - np.array([[dynamic_offset(trace.values[c])] for c in members])
    unit = trace.units[members[0]]
    quantity = split_channel(trace.channels[members[0]])[0]
    bottom = cell >= len(strip_cells(traces)) - COLUMNS   # the time axis is named under the last row
    return Plot((t0, t1 if t1 > t0 else t0 + 1.0), _finite_range(values), "time [s]" if bottom else "",
                f"{quantity} [{unit}]" if unit else quantity, width=STRIP_WIDTH, height=STRIP_HEIGHT,
                origin=cell_origin(cell, COLUMNS, PITCH))


def strip_bounds(traces: Sequence[StreamTrace]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of one log's view (every strip chart, its titles and legend)."""
    plots = [strip_plot(traces, c) for c in range(len(strip_cells(traces)))]
    (x0, x1), y = scene_bounds(plots)
    return (x0, x1 + 0.35 * STRIP_WIDTH), y


def log_gaps(rec: rr.RecordingStream, trace: StreamTrace) -> None:
    """A text-log line per gap of ``trace`` on the ``time`` timeline."""
    if not trace.gap_index.size:
        return
    times = trace.time_s[trace.gap_index - 1]
    text = [f"gap: {m} samples missing after t = {t:.6f} s (sample {i})"
            for m, t, i in zip(trace.gap_missing, times, trace.gap_index)]
    rr.send_columns(f"{stream_path(trace.log, trace.topic)}/events", indexes=[time_index(times)],
                    columns=rr.TextLog.columns(text=text, level=["WARN"] * len(text)), recording=rec)


def log_signals(rec: rr.RecordingStream, traces: Sequence[StreamTrace]) -> None:
    """One log's streams (``traces``, all of one log) as strip charts in one scene, with
    gaps (orange, on the top edge at the last sample before each gap) and clipped samples
    (red, at their values), and each stream's gap log."""
    frame, labels, data = Lines(), Labels(), Lines()
    marks, mark_colours = [], []
    for cell, (k, members) in enumerate(strip_cells(traces)):
        trace, plot = traces[k], strip_plot(traces, cell)
        axes(plot, frame, labels, trace.topic)
        offsets = [dynamic_offset(trace.values[c]) for c in members]
        colours = [channel_colour(trace.channels[c], c) for c in members]
        for c, offset, colour in zip(members, offsets, colours):
            curves(plot, data, [(trace.time_s, trace.values[c] - offset)], colour, 1.0)
            clipped = trace.clipped_index[c]
            if clipped.size:
                marks.append(plot.scene(trace.time_s[clipped], trace.values[c, clipped] - offset))
                mark_colours += [CLIP_COLOUR] * clipped.size
        legend(plot, frame, labels, [series_name(trace, c, o) for c, o in zip(members, offsets)], colours,
               at=(1.09, 0.9), step=0.3)
        if trace.gap_index.size:
            before = trace.time_s[trace.gap_index - 1]
            marks.append(plot.scene(before, np.full(before.size, plot.y_range[1])))
            mark_colours += [GAP_COLOUR] * before.size
    log_plot(rec, log_path(traces[0].log), frame, labels, data)
    if marks:
        rr.log(f"{log_path(traces[0].log)}/marks", rr.Points2D(np.vstack(marks), colors=mark_colours, radii=-3.0,
                                                              draw_order=30.0), static=True, recording=rec)
    for trace in traces:
        log_gaps(rec, trace)


def logs(traces: Sequence[StreamTrace]) -> dict[str, list[StreamTrace]]:
    """The streams by log, in order."""
    out: dict[str, list[StreamTrace]] = {}
    for trace in traces:
        out.setdefault(trace.log, []).append(trace)
    return out
