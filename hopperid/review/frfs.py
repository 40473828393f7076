"""FRFs as line plots over frequency [Hz]: magnitude [dB] with the measured, initial-model
and updated-model curves in distinct colours and widths, coherence beneath.

Drawn as static 2D plots (:mod:`hopperid.review.plot2d`): readable whatever timeline is
active. A model curve of a channel the model does not excite (below ``NO_RESPONSE_DB``
under the test's largest response) is not drawn; the legend says so.

Per test, the ``SHOWN`` outputs with the largest measured response are drawn large, with
their coherence, in one scene (``frf/<inputs>``, ``LARGEST_COLUMNS`` plots a row);
every pair is also drawn, small, in one grid scene (``frf_grid/<inputs>``: a row per sensor,
a column per axis, in the test's output order). So a test is two views of two entities
each: the web viewer's load time grows with the views and entities of the recording, not
with the points of a curve.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import FrfReview
from hopperid.review.paths import FRF_CURVES, grid_path, largest_path
from hopperid.review.plot2d import Labels, Lines, Plot, axes, cell_origin, legend, log_plot, scene_bounds
from hopperid.review.plot2d import curves as draw_curves

COLOURS = {"measured": (30, 100, 220), "model_initial": (150, 150, 150),
           "model_updated": (235, 100, 0), "coherence": (30, 150, 70)}
WIDTHS = {"measured": 1.2, "model_initial": 1.5, "model_updated": 3.0}
LABELS = {"measured": "measured", "model_initial": "initial model", "model_updated": "updated model"}
NO_RESPONSE_DB = 120.0
RANGE_DB = 80.0
#: Outputs per test drawn large (largest measured response first), in rows of ``LARGEST_COLUMNS``.
SHOWN = 4
LARGEST_COLUMNS = 2
#: Scene distance between the large plots' boxes (room for ticks, titles and the coherence).
LARGEST_PITCH = (240.0, 205.0)
#: Columns of the small-multiples grid (x, y, z of one sensor per row).
GRID_COLUMNS = 3
GRID_WIDTH, GRID_HEIGHT = 160.0, 45.0


def magnitude_db(h: np.ndarray) -> np.ndarray:
    """``20 log10 |h|`` [dB re 1 FRF unit] (-400 dB where ``h`` is 0)."""
    return 20.0 * np.log10(np.maximum(np.abs(h), 1e-20))


def phase_deg(h: np.ndarray) -> np.ndarray:
    """Phase angle of ``h`` in (-180, 180] [deg]."""
    return np.degrees(np.angle(h))


def curves(frf: FrfReview) -> dict[str, np.ndarray]:
    """The FRF arrays present, by curve name (measured first)."""
    found = {"measured": frf.measured, "model_initial": frf.model_initial, "model_updated": frf.model_updated}
    return {k: found[k] for k in FRF_CURVES if found[k] is not None}


def responding(frf: FrfReview, h: np.ndarray) -> np.ndarray:
    """``[output, input]``: whether ``h`` responds within ``NO_RESPONSE_DB`` of the test's peak."""
    peak = magnitude_db(h).max(axis=-1)
    return peak > peak.max() - NO_RESPONSE_DB


def output_order(frf: FrfReview) -> list[int]:
    """Outputs by decreasing peak measured response (the most telling first)."""
    return list(np.argsort(-magnitude_db(frf.measured).max(axis=(1, 2)), kind="stable"))


def magnitude_plot(frf: FrfReview, o: int, i: int, height: float = 100.0, origin: tuple[float, float] = (0.0, 0.0),
                   x_label: str = "frequency [Hz]") -> Plot:
    """The pair's magnitude plot: the top ``RANGE_DB`` below its largest measured value."""
    top = float(np.ceil((magnitude_db(frf.measured[o, i]).max() + 5) / 10) * 10)
    f = frf.frequency_hz
    unit = f" re 1 {frf.unit}" if frf.unit else ""
    return Plot((float(f.min()), float(f.max())), (top - RANGE_DB, top), x_label,
                f"|H| [dB{unit}]", height=height, origin=origin)


def coherence_plot(frf: FrfReview, magnitude: Plot) -> Plot:
    """The coherence plot under ``magnitude``."""
    ox, oy = magnitude.origin
    return Plot(magnitude.x_range, (0.0, 1.0), "frequency [Hz]", "coherence", height=magnitude.height * 0.3,
                origin=(ox, oy + magnitude.height * 0.3 + 16.0), y_title_above=False)


def draw_pair(frf: FrfReview, o: int, i: int, plot: Plot, frame: Lines, labels: Labels, data: Lines,
              title: str, coherence: bool = True) -> None:
    """Add the pair's magnitude curves (measured on top), legend and coherence to ``plot``."""
    f = frf.frequency_hz
    axes(plot, frame, labels, title)
    present = curves(frf)
    drawn = {name: name == "measured" or bool(responding(frf, h)[o, i]) for name, h in present.items()}
    for name in sorted(present, key=lambda n: n == "measured"):   # the measured curve on top
        if drawn[name]:
            draw_curves(plot, data, [(f, magnitude_db(present[name][o, i]))], COLOURS[name], WIDTHS[name])
    if coherence:
        names = [LABELS[n] + ("" if drawn[n] else ": no modelled response") for n in present]
        legend(plot, frame, labels, names, [COLOURS[n] for n in curves(frf)])
        coh = coherence_plot(frf, plot)
        axes(coh, frame, labels)
        draw_curves(coh, data, [(f, frf.coherence[o, i])], COLOURS["coherence"], 1.0)
    elif not all(drawn.values()):
        x0, x1 = plot.x_range   # inside the box, clear of the tick labels
        labels.add(plot.scene([x0 + 0.3 * (x1 - x0)], [plot.y_range[1]]) + (0.0, 0.05 * plot.height),
                   ["no modelled response"], COLOURS["model_updated"])


def largest_cells(frf: FrfReview) -> list[tuple[int, int]]:
    """``(output, input)`` of every large plot: the ``SHOWN`` largest responses, inputs innermost."""
    return [(o, i) for o in shown_outputs(frf) for i in range(len(frf.inputs))]


def largest_plot(frf: FrfReview, o: int, i: int, cell: int) -> Plot:
    """The magnitude plot of pair ``(o, i)`` in large-plot cell ``cell`` (row-major)."""
    return magnitude_plot(frf, o, i, origin=cell_origin(cell, LARGEST_COLUMNS, LARGEST_PITCH), x_label="")


def log_frf_largest(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """The largest responses, each magnitude (every curve, legend) over coherence, in one scene."""
    frame, labels, data = Lines(), Labels(), Lines()
    for cell, (o, i) in enumerate(largest_cells(frf)):
        draw_pair(frf, o, i, largest_plot(frf, o, i, cell), frame, labels, data, f"{frf.outputs[o]} / {frf.inputs[i]}")
    log_plot(rec, largest_path(frf.inputs), frame, labels, data)


def largest_bounds(frf: FrfReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the large plots' view (every box, its coherence and their labels)."""
    plots = [largest_plot(frf, o, i, c) for c, (o, i) in enumerate(largest_cells(frf))]
    x, (y0, y1) = scene_bounds(plots + [coherence_plot(frf, p) for p in plots])
    return x, (y0, y1 + 0.15 * plots[0].height)   # room for the coherence's tick labels and title


def grid_plot(frf: FrfReview, o: int, i: int, cell: int) -> Plot:
    """The magnitude plot of pair ``(o, i)`` in grid cell ``cell`` (row-major, ``GRID_COLUMNS`` wide)."""
    full = magnitude_plot(frf, o, i)
    return Plot(full.x_range, full.y_range, "", "", width=GRID_WIDTH, height=GRID_HEIGHT,
                origin=cell_origin(cell, GRID_COLUMNS, (1.35 * GRID_WIDTH, 1.7 * GRID_HEIGHT)))


def grid_cells(frf: FrfReview) -> list[tuple[int, int]]:
    """``(output, input)`` of every grid cell, in the test's output order, inputs innermost."""
    return [(o, i) for o in range(len(frf.outputs)) for i in range(len(frf.inputs))]


def log_frf_grid(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """Every pair of the test as a small plot (magnitude only) in one scene, two entities."""
    frame, labels, data = Lines(), Labels(), Lines()
    for cell, (o, i) in enumerate(grid_cells(frf)):
        draw_pair(frf, o, i, grid_plot(frf, o, i, cell), frame, labels, data,
                  f"{frf.outputs[o]} / {frf.inputs[i]}", coherence=False)
    top = grid_plot(frf, 0, 0, 0)
    for k, name in enumerate(curves(frf)):   # one row above the grid
        x, y = top.origin[0] + k * 0.9 * GRID_WIDTH, top.origin[1] - 1.75 * GRID_HEIGHT
        frame.add([np.array([[x, y], [x + 0.12 * GRID_WIDTH, y]])], COLOURS[name], 2.5)
        labels.add(np.array([x + 0.14 * GRID_WIDTH, y - 0.05 * GRID_HEIGHT]), [LABELS[name]], COLOURS[name])
    log_plot(rec, grid_path(frf.inputs), frame, labels, data)


def grid_bounds(frf: FrfReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the grid view (every cell, its ticks and title, the legend above)."""
    cells = grid_cells(frf)
    first, last = grid_plot(frf, *cells[0], 0).bounds(), grid_plot(frf, *cells[-1], len(cells) - 1).bounds()
    right = grid_plot(frf, 0, 0, GRID_COLUMNS - 1).bounds()
    return (first[0][0], right[0][1]), (first[1][0] - 1.0 * GRID_HEIGHT, last[1][1] + 0.2 * GRID_HEIGHT)


def shown_outputs(frf: FrfReview) -> list[int]:
    """The outputs with a plot of their own: the ``SHOWN`` largest measured responses."""
    return output_order(frf)[:SHOWN]


def log_frfs(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """The largest responses' scene, then the grid of every pair."""
    log_frf_largest(rec, frf)
    log_frf_grid(rec, frf)
