"""Modal identification: the stabilization diagram, the modal table and the MAC matrix.

The stabilization diagram is a static 2D plot (:mod:`hopperid.review.plot2d`): frequency
[Hz] across, model order up, stable poles green over unstable grey ones, the selected
modes as faint red lines labelled in staggered rows, and the sum of the FRF magnitudes
behind (its own dB scale, right); the legend right of the box, where it hides no pole. The MAC is an image, one cell per mode pair, with its
value written in every cell, mode numbers on both axes and a colour scale (in the Modes
tab); the Overview shows the MAC as a table under the modal table, text only, so that the
first tab draws without any 2D or 3D view.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.frfs import magnitude_db
from hopperid.review.inputs import FrfReview, ModalReview, StabilizationReview
from hopperid.formatting import format_value, uncertain_parts
from hopperid.review.plot2d import Labels, Lines, Plot, axes, legend, log_plot
from hopperid.review.plot2d import curves as draw_curves

STABLE, UNSTABLE, SELECTED, BACKGROUND = (20, 160, 50), (175, 175, 175), (235, 120, 120), (120, 150, 200)
LABEL_ROWS = 3
LABEL_LIFT = 0.2
#: Where the legend starts, in fractions of the box (right of it).
LEGEND_AT = (1.13, 0.95)


def stabilization_plot(stab: StabilizationReview) -> Plot:
    """Frequency up to 5 % beyond the highest pole; orders from 0 to one above the highest."""
    every = np.concatenate(stab.frequency_hz + (stab.selected_hz, np.ones(1)))
    return Plot((0.0, float(np.nanmax(every)) * 1.05), (0.0, float(stab.orders.max()) * 1.12), "frequency [Hz]",
                "model order")


def stabilization_bounds(stab: StabilizationReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the stabilization view: the plot with its labels and the legend right of it."""
    plot = stabilization_plot(stab)
    (x0, x1), y = plot.bounds()
    return (x0, max(x1, plot.origin[0] + (LEGEND_AT[0] + 0.17) * plot.width)), y


def background(frfs: tuple[FrfReview, ...]) -> tuple[np.ndarray, np.ndarray] | None:
    """Sum of |H| over every pair of the test with the most lines: (frequency [Hz], dB)."""
    if not frfs:
        return None
    frf = max(frfs, key=lambda r: r.frequency_hz.size)
    return frf.frequency_hz, magnitude_db(np.abs(frf.measured).sum(axis=(0, 1)))


def background_curve(plot: Plot, frfs: tuple[FrfReview, ...]) -> tuple[np.ndarray, np.ndarray] | None:
    """The FRF sum scaled into the lower 90 % of the order axis: (frequency [Hz], order units)."""
    found = background(frfs)
    if found is None:
        return None
    f, db = found
    lo, hi = float(np.percentile(db, 1)), float(db.max())
    return f, plot.y_range[0] + (db - lo) / max(hi - lo, 1e-9) * 0.9 * (plot.y_range[1] - plot.y_range[0])


def _poles(stab: StabilizationReview, want: bool) -> tuple[np.ndarray, np.ndarray]:
    f = [fr[s == want] for fr, s in zip(stab.frequency_hz, stab.stable)]
    n = [np.full(x.size, o, float) for x, o in zip(f, stab.orders)]
    return (np.concatenate(f), np.concatenate(n)) if f else (np.zeros(0), np.zeros(0))


def log_stabilization(rec: rr.RecordingStream, stab: StabilizationReview, frfs: tuple[FrfReview, ...] = ()) -> None:
    """Poles (stable over unstable), selected modes, legend, axes and the FRF sum behind."""
    plot, frame, labels, data = stabilization_plot(stab), Lines(), Labels(), Lines()
    axes(plot, frame, labels, "stabilization diagram")
    curve = background_curve(plot, frfs)
    if curve is not None:
        draw_curves(plot, data, [curve], BACKGROUND, 1.0)
    top = plot.y_range[1]
    data.add([plot.scene([f, f], [0.0, top]) for f in stab.selected_hz], SELECTED, 1.0)
    rows = np.arange(stab.selected_hz.size) % LABEL_ROWS   # staggered, so that close modes do not overlap
    at = plot.scene(stab.selected_hz, np.full(stab.selected_hz.size, top)) - np.column_stack(
        [np.zeros(rows.size), 4.0 + 6.0 * rows])
    labels.add(at, [f"{k + 1}: {format_value(f)} Hz" for k, f in enumerate(stab.selected_hz)], (190, 30, 30))
    names = ["stable pole", "unstable pole", "selected mode"] + (["sum of |H| (dB, scaled)"] if curve else [])
    legend(plot, frame, labels, names, [STABLE, UNSTABLE, SELECTED, BACKGROUND][: len(names)], at=LEGEND_AT,
           step=0.09)
    log_plot(rec, "stabilization", frame, labels, data)
    for name, colour, want, radius, order in (("unstable", UNSTABLE, False, 2.0, 1.0), ("stable", STABLE, True, 3.0, 2.0)):
        f, n = _poles(stab, want)
        rr.log(f"stabilization/{name}", rr.Points2D(plot.scene(f, n), colors=colour, radii=-radius,
                                                     draw_order=order), static=True, recording=rec)


def _pct(value: float, std: float) -> tuple[str, str]:
    return uncertain_parts(100 * value, 100 * std)


def modal_table(modal: ModalReview) -> str:
    """Markdown table of every identified mode, rounded to its uncertainty, and its model partner."""
    rows = [f"## Identified modes ({modal.frequency_hz.size})", "",
            "| mode | f [Hz] | σf [Hz] | ζ [%] | σζ [%] | MPC | initial-model mode | its f [Hz] | its ζ [%] | MAC |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in range(modal.frequency_hz.size):
        m = int(modal.model_mode[r])
        f, sf = uncertain_parts(modal.frequency_hz[r], modal.frequency_std_hz[r])
        z, sz = _pct(modal.damping_ratio[r], modal.damping_std[r])
        head = f"| {r + 1} | {f} | {sf} | {z} | {sz} | {format_value(modal.mpc[r], digits=3)} "
        if 0 <= m < modal.model_frequency_hz.size:
            rows.append(head + f"| {m + 1} | {format_value(modal.model_frequency_hz[m], digits=5)} "
                        f"| {format_value(100 * modal.model_damping_ratio[m], digits=3)} | {modal.mac[r, m]:.3f} |")
        else:
            rows.append(head + "| - | - | - | - |")
    return "\n".join(rows)


def mac_table(mac: np.ndarray) -> str:
    """Markdown table of the MAC, identified modes down, model modes across; 0.9 and above bold."""
    n_id, n_model = mac.shape
    rows = ["## MAC (identified x initial model)", "",
            "| identified \\ model | " + " | ".join(str(m + 1) for m in range(n_model)) + " |",
            "|---" * (n_model + 1) + "|"]
    rows += [f"| {r + 1} | " + " | ".join(f"**{v:.2f}**" if v >= 0.9 else f"{v:.2f}" for v in mac[r]) + " |"
             for r in range(n_id)]
    return "\n".join(rows)


def mac_colours(mac: np.ndarray) -> np.ndarray:
    """White (0) to dark blue (1), RGB uint8 per cell."""
    white, blue = np.array([255.0, 255.0, 255.0]), np.array([20.0, 60.0, 160.0])
    t = np.clip(np.nan_to_num(mac), 0, 1)[..., None]
    return np.rint(white + t * (blue - white)).astype(np.uint8)


def log_mac(rec: rr.RecordingStream, modal: ModalReview) -> None:
    """The MAC as cells with values, mode numbers on both axes and a colour scale."""
    mac = modal.mac
    n_id, n_model = mac.shape
    rr.log("modal/mac/cells", rr.Image(mac_colours(mac)), static=True, recording=rec)
    rows, cols = np.meshgrid(np.arange(n_id), np.arange(n_model), indexing="ij")
    lift = LABEL_LIFT * max(n_id, 1) / 7   # rerun draws a label below its point
    labels = Labels().add(np.column_stack([cols.ravel() + 0.5, rows.ravel() + 0.5 - lift]),
                          [f"{v:.2f}" for v in mac.ravel()], (0, 0, 0))
    labels.add([[c + 0.5, -0.35 - lift] for c in range(n_model)], [f"{c + 1}" for c in range(n_model)], (40, 40, 40))
    labels.add([[-0.35, r + 0.5 - lift] for r in range(n_id)], [f"{r + 1}" for r in range(n_id)], (40, 40, 40))
    labels.add([[n_model / 2, -0.85 - lift], [-1.3, n_id / 2 - lift], [n_model + 0.75, -0.35 - lift]],
               ["initial-model mode", "identified\nmode", "MAC"], (20, 20, 20))
    labels.add([[n_model + 1.3, 0.1], [n_model + 1.3, n_id / 2], [n_model + 1.3, n_id - 0.1]],
               ["1.0", "0.5", "0.0"], (40, 40, 40))
    rr.log("modal/mac/labels", rr.Points2D(np.array(labels.points), labels=labels.texts, colors=labels.colours,
                                           radii=-0.01, show_labels=True), static=True, recording=rec)
    scale = np.linspace(1.0, 0.0, 11)[:, None].repeat(2, axis=1)
    rr.log("modal/mac/scale", rr.Transform3D(translation=[n_model + 0.5, 0.0, 0.0], scale=[0.25, n_id / 11, 1.0]),
           rr.Image(mac_colours(scale)), static=True, recording=rec)


def mac_bounds(modal: ModalReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of the MAC view (cells, ticks, titles and scale)."""
    n_id, n_model = modal.mac.shape
    return (-2.0, n_model + 1.8), (-1.3, n_id + 0.3)


def log_modal(rec: rr.RecordingStream, modal: ModalReview) -> None:
    """The modal table (markdown) and the MAC matrix."""
    text = modal_table(modal) + "\n\n" + mac_table(modal.mac)
    rr.log("modal/table", rr.TextDocument(text, media_type="text/markdown"), static=True, recording=rec)
    rr.log("modal/mac/matrix", rr.Tensor(modal.mac, dim_names=("identified", "model")), static=True, recording=rec)
    log_mac(rec, modal)
