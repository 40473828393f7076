"""Line plots drawn as 2D scenes: axes, ticks, titles, legend and curves, static.

A rerun time-series view plots against the active timeline only, so a plot over frequency
or over the iteration would show empty on the ``time`` timeline. These plots are
:class:`rerun.LineStrips2D` in a 2D view instead: readable on every timeline. A plot maps
data ``(x, y)`` into a ``width x height`` box of scene units (y up on screen: the scene's
y axis points down, so y is negated); line widths and label sizes are in UI points.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr

AXES_COLOUR, GRID_COLOUR = (70, 70, 70), (215, 215, 215)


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
    """

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    x_label: str
    y_label: str
    width: float = 160.0
    height: float = 100.0
    y_log: bool = False
    origin: tuple[float, float] = (0.0, 0.0)

    def scene(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Scene points (n, 2) of data ``x``, ``y``; y clipped to the plot's range."""
        y = np.log10(np.maximum(y, 1e-300)) if self.y_log else np.asarray(y, float)
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        sx = (np.asarray(x, float) - x0) / (x1 - x0) * self.width
        sy = (np.clip(y, y0, y1) - y0) / (y1 - y0) * self.height
        return np.column_stack([self.origin[0] + sx, self.origin[1] - sy])

    def bounds(self, pad: float = 0.16) -> tuple[tuple[float, float], tuple[float, float]]:
        """Scene x and y ranges that hold the box, its tick labels and titles."""
        x, y = self.origin
        return ((x - pad * 1.3 * self.width, x + (1 + pad * 0.4) * self.width),
                (y - (1 + pad) * self.height, y + pad * self.height))


def nice_ticks(lo: float, hi: float, count: int = 6) -> np.ndarray:
    """Round tick values (1-2-5 steps) within [lo, hi], about ``count`` of them."""
    raw = max(hi - lo, 1e-12) / count
    power = 10.0 ** np.floor(np.log10(raw))
    step = power * min((m for m in (1, 2, 5, 10) if m * power >= raw), default=10)
    return np.arange(np.ceil(lo / step) * step, hi + 1e-9 * step, step)


def _tick_label(v: float, log: bool) -> str:
    return f"{10 ** v:.0e}" if log else f"{v:g}"


def _ticks(plot: Plot) -> tuple[np.ndarray, np.ndarray]:
    xt = nice_ticks(*plot.x_range)
    yt = np.arange(np.ceil(plot.y_range[0]), np.floor(plot.y_range[1]) + 1) if plot.y_log else nice_ticks(*plot.y_range)
    return xt, yt


def log_axes(rec: rr.RecordingStream, root: str, plot: Plot, title: str = "") -> None:
    """Box, grid, tick labels and axis titles of ``plot`` under ``root/axes``."""
    (x0, x1), (y0, y1) = plot.x_range, plot.y_range
    xt, yt = _ticks(plot)
    y_data = (lambda v: 10 ** v) if plot.y_log else (lambda v: v)
    grid = [plot.scene([x, x], [y_data(y0), y_data(y1)]) for x in xt]
    grid += [plot.scene([x0, x1], [y_data(y), y_data(y)]) for y in yt]
    box = plot.scene([x0, x1, x1, x0, x0], [y_data(v) for v in (y0, y0, y1, y1, y0)])
    rr.log(f"{root}/axes/grid", rr.LineStrips2D(grid, colors=GRID_COLOUR, radii=-0.5, draw_order=-10.0),
           static=True, recording=rec)
    rr.log(f"{root}/axes/box", rr.LineStrips2D([box], colors=AXES_COLOUR, radii=-0.75, draw_order=-5.0),
           static=True, recording=rec)
    dx, dy = 0.035 * plot.width, 0.05 * plot.height
    at = np.vstack([plot.scene(xt, np.full(xt.size, y_data(y0))) + (0, dy),
                    plot.scene(np.full(yt.size, x0), [y_data(v) for v in yt]) - (dx * 1.6, 0)])
    labels = [_tick_label(v, False) for v in xt] + [_tick_label(v, plot.y_log) for v in yt]
    rr.log(f"{root}/axes/ticks", rr.Points2D(at, labels=labels, colors=AXES_COLOUR, radii=-0.01, show_labels=True),
           static=True, recording=rec)
    ox, oy = plot.origin
    titles = np.array([[ox + plot.width / 2, oy + 2.6 * dy], [ox - 0.2 * plot.width, oy - plot.height / 2],
                       [ox + plot.width / 2, oy - plot.height - 1.2 * dy]])
    names = [plot.x_label, plot.y_label, title]
    keep = [k for k, n in enumerate(names) if n]
    rr.log(f"{root}/axes/titles", rr.Points2D(titles[keep], labels=[names[k] for k in keep], colors=(20, 20, 20),
                                              radii=-0.01, show_labels=True), static=True, recording=rec)


def log_curves(rec: rr.RecordingStream, path: str, plot: Plot, curves: Sequence[tuple[np.ndarray, np.ndarray]],
               colours: Sequence[tuple[int, ...]], width_pt: float = 1.0, draw_order: float = 0.0) -> None:
    """Curves ``(x, y)`` as line strips; non-finite values break a line."""
    strips, cols = [], []
    for (x, y), colour in zip(curves, colours):
        pts = plot.scene(x, y)
        ok = np.isfinite(np.asarray(y, float)) & np.isfinite(np.asarray(x, float))
        for run in np.split(np.arange(ok.size), np.flatnonzero(np.diff(ok.astype(int))) + 1):
            if run.size > 1 and ok[run[0]]:
                strips.append(pts[run])
                cols.append(colour)
    rr.log(path, rr.LineStrips2D(strips, colors=cols, radii=-width_pt / 2, draw_order=draw_order), static=True,
           recording=rec)


def log_legend(rec: rr.RecordingStream, root: str, plot: Plot, names: Sequence[str],
               colours: Sequence[tuple[int, ...]]) -> None:
    """A legend: a short line per name, top right inside the box."""
    ox, oy = plot.origin
    x0, x1 = ox + 0.70 * plot.width, ox + 0.76 * plot.width
    ys = [oy - plot.height * (0.94 - 0.075 * k) for k in range(len(names))]
    rr.log(f"{root}/legend/lines", rr.LineStrips2D([[[x0, y], [x1, y]] for y in ys], colors=list(colours),
                                                   radii=-1.5, draw_order=20.0), static=True, recording=rec)
    rr.log(f"{root}/legend/names", rr.Points2D([[x1 + 0.01 * plot.width, y] for y in ys], labels=list(names),
                                               colors=list(colours), radii=-0.01, show_labels=True, draw_order=20.0),
           static=True, recording=rec)
