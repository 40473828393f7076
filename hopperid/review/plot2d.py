"""Line plots drawn as 2D scenes: axes, ticks, titles, legend and curves, static.

A rerun time-series view plots against the active timeline only, so a plot over frequency
or over the iteration would show empty on the ``time`` timeline. These plots are
:class:`rerun.LineStrips2D` in a 2D view instead: readable on every timeline. A plot maps
data ``(x, y)`` into a ``width x height`` box of scene units (y up on screen: the scene's
y axis points down, so y is negated); line widths and label sizes are in UI points.

One view is two entities whatever it holds (the viewer's load time grows with the
number of chunks): ``<root>/frame`` (grid, box, legend lines and every text) and
``<root>/data`` (every curve, in drawing order).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

AXES_COLOUR, GRID_COLOUR, TEXT_COLOUR = (70, 70, 70), (215, 215, 215), (20, 20, 20)
#: A curve longer than twice this is drawn as its min/max envelope over this many buckets.
CURVE_BUCKETS = 400


@dataclass(frozen=True)
class Plot:
    """One plot's data ranges and scene box.

    Attributes
    ----------
    x_range, y_range : tuple of 2 float
        Data limits (log10 of the data for a log axis).
    x_label, y_label : str
        Axis titles, with units.
    width, height : float
        Scene size of the plotting box.
    y_log : bool
        y is drawn as log10 (ticks labelled in data units).
    origin : tuple of 2 float
        Scene position of the box's lower left corner (stack plots in one view).
    integer_x : bool
        Ticks on whole numbers only (iterations).
    y_title_above : bool
        The y title heads the axis (clear of long tick labels); else it is left of the axis,
        mid-height (a short title of a flat plot).
    """

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    x_label: str
    y_label: str
    width: float = 160.0
    height: float = 100.0
    y_log: bool = False
    origin: tuple[float, float] = (0.0, 0.0)
    integer_x: bool = False
    y_title_above: bool = True

    def scene(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Scene points (n, 2) of data ``x``, ``y``; y clipped to the plot's range."""
        y = np.log10(np.maximum(np.asarray(y, float), 1e-300)) if self.y_log else np.asarray(y, float)
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        sx = (np.asarray(x, float) - x0) / (x1 - x0) * self.width
        sy = (np.clip(y, y0, y1) - y0) / (y1 - y0) * self.height
        return np.column_stack([self.origin[0] + sx, self.origin[1] - sy])

    def data(self, scene: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Data ``(x, y)`` of scene points (the inverse of :meth:`scene` inside the range)."""
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        x = x0 + (scene[:, 0] - self.origin[0]) / self.width * (x1 - x0)
        y = y0 + (self.origin[1] - scene[:, 1]) / self.height * (y1 - y0)
        return x, (10 ** y if self.y_log else y)

    def bounds(self, pad: float = 0.16) -> tuple[tuple[float, float], tuple[float, float]]:
        """Scene x and y ranges that hold the box, its tick labels and titles."""
        x, y = self.origin
        left = 1.2 if self.y_title_above else 2.0
        return ((x - pad * left * self.width, x + (1 + pad * 0.4) * self.width),
                (y - (1 + pad * 2.3) * self.height, y + pad * 1.6 * self.height))


def cell_origin(cell: int, columns: int, pitch: tuple[float, float]) -> tuple[float, float]:
    """Scene origin of plot ``cell`` (row-major, ``columns`` a row, ``pitch`` apart) in a
    scene of small multiples."""
    row, col = divmod(cell, columns)
    return (col * pitch[0], row * pitch[1])


def scene_bounds(plots: Sequence[Plot]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene x and y ranges that hold every plot of ``plots`` with its labels."""
    boxes = np.array([p.bounds() for p in plots])   # (plot, axis, lo/hi)
    return ((float(boxes[:, 0, 0].min()), float(boxes[:, 0, 1].max())),
            (float(boxes[:, 1, 0].min()), float(boxes[:, 1, 1].max())))


@dataclass
class Lines:
    """Strips with a colour and a width [UI points] each."""

    strips: list[np.ndarray] = field(default_factory=list)
    colours: list[tuple[int, ...]] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)

    def add(self, strips: Sequence[np.ndarray], colour: tuple[int, ...], width: float) -> Lines:
        self.strips += [np.asarray(s, float) for s in strips]
        self.colours += [colour] * len(strips)
        self.widths += [width] * len(strips)
        return self


@dataclass
class Labels:
    """Texts at scene points, each with a colour."""

    points: list[np.ndarray] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    colours: list[tuple[int, ...]] = field(default_factory=list)

    def add(self, points: np.ndarray, texts: Sequence[str], colour: tuple[int, ...] | Sequence) -> Labels:
        points = np.asarray(points, float).reshape(-1, 2)
        self.points += list(points)
        self.texts += list(texts)
        self.colours += list(colour) if isinstance(colour, list) else [colour] * len(points)
        return self


def envelope_index(values: np.ndarray, buckets: int) -> np.ndarray:
    """Sample indices of the min/max envelope: per bucket of consecutive samples its argmin
    and argmax, in time order, with the first and last sample (every index when there are
    at most ``2 * buckets``). Non-finite samples are never chosen over finite ones."""
    n = values.size
    if n <= 2 * buckets:
        return np.arange(n)
    width = -(-n // buckets)
    rows = -(-n // width)
    padded = np.full(rows * width, np.nan)
    padded[:n] = values
    padded = padded.reshape(rows, width)
    finite = np.isfinite(padded)
    lo = np.argmin(np.where(finite, padded, np.inf), axis=1)
    hi = np.argmax(np.where(finite, padded, -np.inf), axis=1)
    starts = np.arange(rows) * width
    picked = np.concatenate([starts + lo, starts + hi, [0, n - 1]])
    return np.unique(picked[picked < n])


def nice_ticks(lo: float, hi: float, count: int = 6) -> np.ndarray:
    """Round tick values (1-2-5 steps) within [lo, hi], about ``count`` of them."""
    raw = max(hi - lo, 1e-12) / count
    power = 10.0 ** np.floor(np.log10(raw))
    step = power * min((m for m in (1, 2, 5, 10) if m * power >= raw), default=10)
    return np.arange(np.ceil(lo / step) * step, hi + 1e-9 * step, step)


def axes(plot: Plot, frame: Lines, labels: Labels, title: str = "") -> None:
    """Add the box, grid, tick labels and axis titles of ``plot``."""
    (x0, x1), (y0, y1) = plot.x_range, plot.y_range
    xt = nice_ticks(x0, x1)
    if plot.integer_x:
        xt = np.unique(np.round(nice_ticks(x0, x1, 6) if x1 - x0 > 6 else np.arange(np.ceil(x0), x1 + 1e-9)))
    yt = np.arange(np.ceil(y0), np.floor(y1) + 1) if plot.y_log else nice_ticks(y0, y1, 6 if plot.height >= 40 else 3)
    to_data = (lambda v: 10.0 ** np.asarray(v)) if plot.y_log else (lambda v: np.asarray(v))
    lo, hi = to_data(y0), to_data(y1)
    frame.add([plot.scene([x, x], [lo, hi]) for x in xt] + [plot.scene([x0, x1], to_data([y, y])) for y in yt],
              GRID_COLOUR, 0.5)
    frame.add([plot.scene([x0, x1, x1, x0, x0], [lo, lo, hi, hi, lo])], AXES_COLOUR, 1.0)
    dx, dy = 0.035 * plot.width, max(0.05 * plot.height, 5.0)   # text keeps its room in a flat plot
    labels.add(plot.scene(xt, np.full(xt.size, lo)) + (0, dy), [f"{v:g}" for v in xt], AXES_COLOUR)
    labels.add(plot.scene(np.full(yt.size, x0), to_data(yt)) - (dx * 1.6, 0),
               [f"{10 ** v:.0e}" if plot.y_log else f"{v:g}" for v in yt], AXES_COLOUR)
    ox, oy = plot.origin
    top = oy - plot.height   # the y title heads its axis (clear of the tick labels), the title a row above
    y_at = (ox, top - 2.8 * dy) if plot.y_title_above else (ox - 0.21 * plot.width, oy - plot.height / 2)
    titles = [((ox + plot.width / 2, oy + 2.6 * dy), plot.x_label), (y_at, plot.y_label),
              ((ox + plot.width / 2, top - (5.4 if plot.y_title_above and plot.y_label else 2.4) * dy), title)]
    for at, text in titles:
        if text:
            labels.add(np.array(at), [text], TEXT_COLOUR)


def curves(plot: Plot, data: Lines, xy: Sequence[tuple[np.ndarray, np.ndarray]], colour: tuple[int, ...],
           width: float = 1.0) -> None:
    """Add curves ``(x, y)``; non-finite values break a line."""
    for x, y in xy:
        keep = envelope_index(np.asarray(y, float), CURVE_BUCKETS)   # no more than the screen shows
        x, y = np.asarray(x, float)[keep], np.asarray(y, float)[keep]
        pts = plot.scene(x, y)
        y_plot = np.log10(np.maximum(y, 1e-300)) if plot.y_log else y
        ok = np.isfinite(y) & np.isfinite(x) & (y_plot >= plot.y_range[0])   # below the axis: not drawn
        runs = np.split(np.arange(ok.size), np.flatnonzero(np.diff(ok.astype(int))) + 1)
        data.add([pts[r] for r in runs if r.size > 1 and ok[r[0]]], colour, width)


def legend(plot: Plot, frame: Lines, labels: Labels, names: Sequence[str], colours: Sequence[tuple[int, ...]],
           at: tuple[float, float] = (0.72, 0.93), step: float = 0.07, across: float = 0.0) -> None:
    """Add a legend: per name a short line with the name centred beneath it (the viewer
    centres a label under its point, on a background of its own), the first at ``at``
    (fractions of the box from its lower left: beyond 0..1 is outside the box), each next
    one ``step`` of the box's height lower and ``across`` of its width to the right."""
    ox, oy = plot.origin
    half = 0.025 * plot.width
    for k, (name, colour) in enumerate(zip(names, colours)):
        x, y = ox + plot.width * (at[0] + across * k), oy - plot.height * (at[1] - step * k)
        frame.add([np.array([[x - half, y], [x + half, y]])], colour, 2.5)
        labels.add(np.array([x, y + 0.015 * plot.height + 1.0]), [name], colour)


def log_plot(rec: rr.RecordingStream, root: str, frame: Lines, labels: Labels, data: Lines) -> None:
    """One plot view as two static entities: ``<root>/frame`` (grid, box, legend lines and
    every text) and ``<root>/data`` (the curves, over the frame)."""
    rr.log(f"{root}/frame", rr.LineStrips2D(frame.strips, colors=frame.colours, radii=[-w / 2 for w in frame.widths],
                                            draw_order=-10.0),
           rr.Points2D(np.array(labels.points).reshape(-1, 2), labels=labels.texts, colors=labels.colours, radii=-0.01,
                       show_labels=True, draw_order=20.0), static=True, recording=rec)
    rr.log(f"{root}/data", rr.LineStrips2D(data.strips, colors=data.colours, radii=[-w / 2 for w in data.widths],
                                           draw_order=0.0), static=True, recording=rec)
