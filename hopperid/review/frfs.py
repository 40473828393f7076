"""FRFs as line plots over frequency [Hz]: magnitude [dB] with the measured, initial-model
and updated-model curves in distinct colours and widths, the phase [deg] and the coherence
beneath.

Drawn as static 2D plots (:mod:`hopperid.review.plot2d`): readable whatever timeline is
active. A model curve of a channel the model does not excite (below ``NO_RESPONSE_DB``
under the test's largest response) is not drawn; the plot's title says so. The legend is
one row above the plots, outside every box (it hides no data); the coherence axis reaches
``COHERENCE_TOP`` > 1, so that a coherence of 1 is drawn inside the box, not on its frame.

Per test, the ``SHOWN`` outputs with the largest measured response are drawn large, with
their phase and coherence, in one scene (``frf/<inputs>``, ``LARGEST_COLUMNS`` plots a row);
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
#: Height of the legend row over the first plot's lower edge, in box heights (above its title).
LEGEND_AT = 1.55
RANGE_DB = 80.0
#: Outputs per test drawn large (largest measured response first), in rows of ``LARGEST_COLUMNS``.
SHOWN = 4
LARGEST_COLUMNS = 2
#: Scene distance between the large plots' boxes (room for ticks, titles, phase and coherence).
LARGEST_PITCH = (240.0, 270.0)
#: Heights of the phase and coherence plots under a magnitude plot, as fractions of its height.
PHASE_HEIGHT, COHERENCE_HEIGHT = 0.45, 0.3
#: Scene gap between the stacked boxes of one pair (room for the tick labels).
STACK_GAP = 16.0
#: Top of the coherence axis: a coherence of 1 lies inside the box.
COHERENCE_TOP = 1.05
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


def stacked_plot(magnitude: Plot, above: Plot, y_range: tuple[float, float], x_label: str, y_label: str,
                 fraction: float) -> Plot:
    """A flat plot on ``magnitude``'s frequency axis, ``fraction`` of its height, under ``above``."""
    ox, oy = above.origin
    height = magnitude.height * fraction
    return Plot(magnitude.x_range, y_range, x_label, y_label, height=height, origin=(ox, oy + height + STACK_GAP),
                y_title_above=False)


def phase_plot(frf: FrfReview, magnitude: Plot) -> Plot:
    """The phase plot [deg, -180..180] under ``magnitude``."""
    return stacked_plot(magnitude, magnitude, (-180.0, 180.0), "", "phase [deg]", PHASE_HEIGHT)


def coherence_plot(frf: FrfReview, magnitude: Plot) -> Plot:
    """The coherence plot (0..``COHERENCE_TOP``) under the phase plot of ``magnitude``."""
    return stacked_plot(magnitude, phase_plot(frf, magnitude), (0.0, COHERENCE_TOP), "frequency [Hz]", "coherence",
                        COHERENCE_HEIGHT)


def phase_runs(f: np.ndarray, h: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The phase of ``h`` [deg] over ``f`` [Hz] as runs without a wrap: split where it jumps
    by more than 180 deg (so that no line crosses the plot at a wrap)."""
    deg = phase_deg(h)
    cuts = np.flatnonzero(np.abs(np.diff(deg)) > 180.0) + 1
    return [(fr, d) for fr, d in zip(np.split(f, cuts), np.split(deg, cuts)) if fr.size > 1]


def no_response_note(frf: FrfReview, o: int, i: int) -> str:
    """``" (initial model: no modelled response)"`` for the model curves of pair ``(o, i)``
    not drawn, else ``""``."""
    missing = [LABELS[n] for n, h in curves(frf).items() if n != "measured" and not responding(frf, h)[o, i]]
    return f" ({' and '.join(missing)}: no modelled response)" if missing else ""


def drawn_curves(frf: FrfReview, o: int, i: int) -> dict[str, np.ndarray]:
    """The pair's curves ``H[o, i]`` that are drawn, the measured one last (on top)."""
    found = {n: h[o, i] for n, h in curves(frf).items() if n == "measured" or responding(frf, h)[o, i]}
    return dict(sorted(found.items(), key=lambda item: item[0] == "measured"))


def draw_pair(frf: FrfReview, o: int, i: int, plot: Plot, frame: Lines, labels: Labels, data: Lines,
              title: str, below: bool = True) -> None:
    """Add the pair's magnitude curves (measured on top) to ``plot``, titled ``title`` and
    what has no modelled response; with ``below``, its phase and coherence beneath."""
    f = frf.frequency_hz
    axes(plot, frame, labels, title + no_response_note(frf, o, i))
    shown = drawn_curves(frf, o, i)
    for name, h in shown.items():
        draw_curves(plot, data, [(f, magnitude_db(h))], COLOURS[name], WIDTHS[name])
    if below:
        phase, coh = phase_plot(frf, plot), coherence_plot(frf, plot)
        axes(phase, frame, labels)
        axes(coh, frame, labels)
        for name, h in shown.items():
            draw_curves(phase, data, phase_runs(f, h), COLOURS[name], WIDTHS[name])
        draw_curves(coh, data, [(f, frf.coherence[o, i])], COLOURS["coherence"], 1.0)


def curve_legend(frf: FrfReview, top: Plot, frame: Lines, labels: Labels, pitch: float) -> None:
    """The curves' legend in one row above ``top`` (the scene's first plot), ``pitch`` of
    its width apart: outside every box."""
    names = list(curves(frf)) + ["coherence"]
    legend(top, frame, labels, [LABELS.get(n, n) for n in names], [COLOURS[n] for n in names],
           at=(0.05, LEGEND_AT), step=0.0, across=pitch)


def largest_cells(frf: FrfReview) -> list[tuple[int, int]]:
    """``(output, input)`` of every large plot: the ``SHOWN`` largest responses, inputs innermost."""
    return [(o, i) for o in shown_outputs(frf) for i in range(len(frf.inputs))]


def largest_plot(frf: FrfReview, o: int, i: int, cell: int) -> Plot:
    """The magnitude plot of pair ``(o, i)`` in large-plot cell ``cell`` (row-major)."""
    return magnitude_plot(frf, o, i, origin=cell_origin(cell, LARGEST_COLUMNS, LARGEST_PITCH), x_label="")


def log_frf_largest(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """The largest responses, each magnitude (every curve) over phase and coherence, and the
    legend above them, in one scene."""
    frame, labels, data = Lines(), Labels(), Lines()
    for cell, (o, i) in enumerate(largest_cells(frf)):
        draw_pair(frf, o, i, largest_plot(frf, o, i, cell), frame, labels, data, f"{frf.outputs[o]} / {frf.inputs[i]}")
    curve_legend(frf, largest_plot(frf, *largest_cells(frf)[0], 0), frame, labels, 0.55)
    log_plot(rec, largest_path(frf.inputs), frame, labels, data)


def largest_bounds(frf: FrfReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the large plots' view (every box, its phase and coherence, their
    labels and the legend above)."""
    plots = [largest_plot(frf, o, i, c) for c, (o, i) in enumerate(largest_cells(frf))]
    x, (y0, y1) = scene_bounds(plots + [coherence_plot(frf, p) for p in plots])
    legend_y = plots[0].origin[1] - plots[0].height * (LEGEND_AT + 0.1)
    return x, (min(y0, legend_y), y1 + 0.15 * plots[0].height)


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
                  f"{frf.outputs[o]} / {frf.inputs[i]}", below=False)
    top = grid_plot(frf, 0, 0, 0)
    names = list(curves(frf))   # one row above the grid
    legend(top, frame, labels, [LABELS[n] for n in names], [COLOURS[n] for n in names], at=(0.1, 1.75),
           step=0.0, across=0.9)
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
