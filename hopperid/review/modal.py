"""Modal identification: the stabilization diagram, the modal table and the MAC matrix.

The stabilization diagram is a 2D scene drawn as a plot: x is the frequency [Hz] (1 scene
unit = 1 Hz), y the model order (upwards), with its own axes and tick labels.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import ModalReview, StabilizationReview

STABLE, UNSTABLE, SELECTED, AXES = (30, 170, 60), (170, 170, 170), (230, 40, 40), (90, 90, 90)


def nice_step(span: float, ticks: int = 8) -> float:
    """A 1-2-5 tick step giving about ``ticks`` ticks over ``span``."""
    raw = max(span, 1e-12) / ticks
    power = 10.0 ** np.floor(np.log10(raw))
    return float(power * min((m for m in (1, 2, 5, 10) if m * power >= raw), default=10))


def plot_frame(f_max: float, order_max: int, y_per_order: float) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Axis box, tick positions and tick labels of the diagram (scene coordinates, y down)."""
    top = -order_max * y_per_order
    box = np.array([[0.0, 0.0], [f_max, 0.0], [f_max, top], [0.0, top], [0.0, 0.0]])
    fx = np.arange(0.0, f_max + 1e-9, nice_step(f_max))
    oy = np.arange(0, order_max + 1, max(1, int(nice_step(order_max, 6))))
    pad = 0.04 * f_max
    at = np.concatenate([np.column_stack([fx, np.full(fx.size, pad)]),
                         np.column_stack([np.full(oy.size, -pad), -oy * y_per_order])])
    labels = [f"{v:g} Hz" for v in fx] + [f"n={v}" for v in oy]
    return box, at, labels


def log_stabilization(rec: rr.RecordingStream, stab: StabilizationReview) -> None:
    """Poles as points (stable green, others grey), selected poles as red vertical lines."""
    every = np.concatenate(stab.frequency_hz + (stab.selected_hz, np.ones(1)))
    f_max = float(np.nanmax(every)) * 1.05
    order_max = int(stab.orders.max()) + 1
    dy = f_max / (1.6 * order_max)
    for name, colour, want in (("stable", STABLE, True), ("unstable", UNSTABLE, False)):
        xy = [np.column_stack([f[s == want], np.full(int(np.sum(s == want)), -n * dy)])
              for f, s, n in zip(stab.frequency_hz, stab.stable, stab.orders)]
        pts = np.concatenate(xy) if xy else np.zeros((0, 2))
        rr.log(f"stabilization/{name}", rr.Points2D(pts, colors=colour, radii=f_max / 400), static=True, recording=rec)
    lines = [np.array([[f, 0.0], [f, -order_max * dy]]) for f in stab.selected_hz]
    rr.log("stabilization/selected", rr.LineStrips2D(lines, colors=SELECTED, radii=f_max / 800,
                                                     labels=[f"{f:.2f} Hz" for f in stab.selected_hz]),
           static=True, recording=rec)
    box, at, labels = plot_frame(f_max, order_max, dy)
    rr.log("stabilization/axes/frame", rr.LineStrips2D([box], colors=AXES, radii=f_max / 1500), static=True,
           recording=rec)
    rr.log("stabilization/axes/ticks", rr.Points2D(at, labels=labels, colors=AXES, radii=f_max / 1000,
                                                   show_labels=True), static=True, recording=rec)


def _fmt(v: float, spec: str) -> str:
    return "-" if not np.isfinite(v) else format(v, spec)


def modal_table(modal: ModalReview) -> str:
    """Markdown table of the identified modes and their model partners."""
    rows = ["## Identified modes", "",
            "| mode | f [Hz] | σf [Hz] | ζ [%] | σζ [%] | MPC | model mode | f model [Hz] | MAC |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in range(modal.frequency_hz.size):
        m = int(modal.model_mode[r])
        head = (f"| {r + 1} | {modal.frequency_hz[r]:.3f} | {_fmt(modal.frequency_std_hz[r], '.3f')} "
                f"| {100 * modal.damping_ratio[r]:.2f} | {_fmt(100 * modal.damping_std[r], '.2f')} "
                f"| {_fmt(modal.mpc[r], '.3f')} ")
        if 0 <= m < modal.model_frequency_hz.size:
            rows.append(head + f"| {m + 1} | {modal.model_frequency_hz[m]:.3f} | {modal.mac[r, m]:.3f} |")
        else:
            rows.append(head + "| - | - | - |")
    return "\n".join(rows)


def log_modal(rec: rr.RecordingStream, modal: ModalReview) -> None:
    """The modal table (markdown) and the MAC matrix (tensor, identified x model, 0..1)."""
    rr.log("modal/table", rr.TextDocument(modal_table(modal), media_type="text/markdown"), static=True,
           recording=rec)
    rr.log("modal/mac", rr.Tensor(modal.mac, dim_names=("identified", "model"), value_range=(0.0, 1.0)),
           static=True, recording=rec)
