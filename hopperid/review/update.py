"""The model update: the cost (log axis) and each parameter / its initial value as lines
over the iteration, a complete table (units, initial, final ± std, % change), and the model
FRF of every iteration over the measured one (every test's largest responses in one scene).
All static 2D plots (any timeline).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.frfs import COLOURS, magnitude_db, magnitude_plot, output_order
from hopperid.review.inputs import FrfReview, UpdateHistory
from hopperid.formatting import format_value, uncertain_parts
from hopperid.review.plot2d import Labels, Lines, Plot, axes, cell_origin, legend, log_plot, scene_bounds
from hopperid.review.plot2d import curves as draw_curves

#: Outputs per test whose model FRF is drawn at every iteration (largest responses), as many a row.
CONVERGING_OUTPUTS = 3
CONVERGING_PITCH = (240.0, 165.0)
#: The scene of every converging FRF (one view).
CONVERGING_PATH = "update/frf"
#: Distinct line colours (Okabe-Ito, then tab10) for the parameters.
PALETTE = ((0, 114, 178), (230, 159, 0), (0, 158, 115), (204, 121, 167), (86, 180, 233), (213, 94, 0),
           (120, 120, 120), (240, 228, 66), (148, 103, 189), (140, 86, 75))


def _progress(update: UpdateHistory) -> str:
    """The update's iterations and its improvement, in the command line's and the report's
    words (FRF error before -> after) when known, else its cost."""
    steps = f"{update.iterations - 1} iterations"
    before, after = update.frf_error_db
    if np.isfinite(before) and np.isfinite(after):
        return f"{steps}: FRF error {before:.2f} dB -> {after:.2f} dB"
    return (f"{steps}; cost {format_value(update.cost[0])} -> {format_value(update.cost[-1])} "
            f"({100 * (update.cost[-1] / update.cost[0] - 1):+.1f} %)")


def parameter_table(update: UpdateHistory) -> str:
    """Markdown: one row per parameter (unit, initial, final ± std, change [%]), then the cost."""
    rows = ["## Model update", "", _progress(update), "",
            "| parameter | unit | initial | final | ± std | change [%] |", "|---|---|---|---|---|---|"]
    for p, name in enumerate(update.parameter_names):
        first, last = update.parameters[0, p], update.parameters[-1, p]
        value, std = uncertain_parts(last, update.parameter_std[p])
        change = f"{100 * (last / first - 1):+.2f}" if first else "-"
        rows.append(f"| {name} | {update.parameter_units[p] or '-'} | {format_value(first)} | {value} | {std} | {change} |")
    return "\n".join(rows)


def iteration_plot(update: UpdateHistory, y_range: tuple[float, float], y_label: str, log: bool = False,
                   height: float = 100.0) -> Plot:
    """A plot over the iteration number (0 = initial model)."""
    return Plot((0.0, float(max(update.iterations - 1, 1))), y_range, "iteration", y_label, y_log=log,
                height=height, integer_x=True)


def cost_plot(update: UpdateHistory) -> Plot:
    """The cost on a log axis, whole decades."""
    positive = update.cost[update.cost > 0]
    lo, hi = (np.log10(positive.min()), np.log10(positive.max())) if positive.size else (0.0, 1.0)
    return iteration_plot(update, (float(np.floor(lo)), float(max(np.ceil(hi), np.floor(lo) + 1))), "cost",
                          log=True)


def ratio_plot(update: UpdateHistory) -> Plot:
    """Each parameter / its initial value."""
    ratios = update.parameters / np.where(update.parameters[0] != 0, update.parameters[0], 1.0)
    lo, hi = float(np.nanmin(ratios)), float(np.nanmax(ratios))
    pad = max(0.05 * (hi - lo), 0.01)
    return iteration_plot(update, (lo - pad, hi + pad), "parameter / initial")


def log_history(rec: rr.RecordingStream, update: UpdateHistory) -> None:
    """Cost and parameter ratios as lines over the iteration, and the table."""
    k = np.arange(update.iterations, dtype=np.float64)
    cost, frame, labels, data = cost_plot(update), Lines(), Labels(), Lines()
    axes(cost, frame, labels, "cost vs iteration (log axis)")
    draw_curves(cost, data, [(k, update.cost)], (200, 40, 40), 2.0)
    log_plot(rec, "update/cost", frame, labels, data)
    ratio, frame, labels, data = ratio_plot(update), Lines(), Labels(), Lines()
    axes(ratio, frame, labels, "parameter / initial vs iteration")
    initial = np.where(update.parameters[0] != 0, update.parameters[0], 1.0)
    colours = [PALETTE[p % len(PALETTE)] for p in range(len(update.parameter_names))]
    for p, colour in enumerate(colours):
        draw_curves(ratio, data, [(k, update.parameters[:, p] / initial[p])], colour, 2.0)
    legend(ratio, frame, labels, update.parameter_names, colours, at=(0.68, 0.95))
    log_plot(rec, "update/parameters", frame, labels, data)
    rr.log("update/table", rr.TextDocument(parameter_table(update), media_type="text/markdown"), static=True,
           recording=rec)


def iteration_colour(it: int, iterations: int) -> tuple[int, int, int]:
    """Grey (the initial model) to orange (the last iteration)."""
    t = it / max(iterations - 1, 1)
    grey, orange = np.array(COLOURS["model_initial"]), np.array(COLOURS["model_updated"])
    return tuple(int(v) for v in np.rint(grey + t * (orange - grey)))


def converging_frfs(update: UpdateHistory, frfs: tuple[FrfReview, ...]) -> tuple[FrfReview, ...]:
    """The tests with a model FRF per iteration (none when the update kept none)."""
    return () if update.model_frf is None else tuple(frfs[: len(update.model_frf)])


def converging_cells(frfs: tuple[FrfReview, ...]) -> list[tuple[int, int, int]]:
    """``(test, output, input)`` of every converging plot: per test the
    ``CONVERGING_OUTPUTS`` largest responses, inputs innermost."""
    return [(t, o, i) for t, frf in enumerate(frfs) for o in output_order(frf)[:CONVERGING_OUTPUTS]
            for i in range(len(frf.inputs))]


def converging_plot(frfs: tuple[FrfReview, ...], cell: int) -> Plot:
    """The magnitude plot of converging cell ``cell`` (``CONVERGING_OUTPUTS`` a row)."""
    t, o, i = converging_cells(frfs)[cell]
    return magnitude_plot(frfs[t], o, i, origin=cell_origin(cell, CONVERGING_OUTPUTS, CONVERGING_PITCH))


def converging_bounds(frfs: tuple[FrfReview, ...]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the converging FRFs' view."""
    return scene_bounds([converging_plot(frfs, c) for c in range(len(converging_cells(frfs)))])


def log_converging(rec: rr.RecordingStream, update: UpdateHistory, frfs: tuple[FrfReview, ...]) -> None:
    """For each test's ``CONVERGING_OUTPUTS`` largest responses: the measured magnitude and
    the model's at every iteration (grey to orange), in one scene (``update/frf``)."""
    colours = [iteration_colour(it, update.iterations) for it in range(update.iterations)]
    frame, labels, data = Lines(), Labels(), Lines()
    for cell, (t, o, i) in enumerate(converging_cells(frfs)):
        frf, model_frf = frfs[t], update.model_frf[t]
        plot, f = converging_plot(frfs, cell), frf.frequency_hz
        axes(plot, frame, labels, f"{frf.outputs[o]} / {frf.inputs[i]}: model at each iteration")
        for it, colour in enumerate(colours):
            draw_curves(plot, data, [(f, magnitude_db(model_frf[it, o, i]))], colour, 1.2)
        draw_curves(plot, data, [(f, magnitude_db(frf.measured[o, i]))], COLOURS["measured"], 1.5)
        legend(plot, frame, labels, ["measured", "initial model", f"iteration {update.iterations - 1}"],
               [COLOURS["measured"], colours[0], colours[-1]])
    log_plot(rec, CONVERGING_PATH, frame, labels, data)


def log_update(rec: rr.RecordingStream, update: UpdateHistory, frfs: tuple[FrfReview, ...]) -> None:
    """The whole update history."""
    log_history(rec, update)
    if converging_frfs(update, frfs):
        log_converging(rec, update, converging_frfs(update, frfs))
