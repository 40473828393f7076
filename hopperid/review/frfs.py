"""FRFs as line plots over frequency [Hz]: magnitude [dB] with the measured, initial-model
and updated-model curves in distinct colours and widths, coherence beneath.

Drawn as static 2D plots (:mod:`hopperid.review.plot2d`): readable whatever timeline is
active. A model curve of a channel the model does not excite (below ``NO_RESPONSE_DB``
under the test's largest response) is not drawn; the legend says so.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import FrfReview
from hopperid.review.paths import FRF_CURVES, pair_path
from hopperid.review.plot2d import Labels, Lines, Plot, axes, legend, log_plot
from hopperid.review.plot2d import curves as draw_curves

COLOURS = {"measured": (30, 100, 220), "model_initial": (150, 150, 150),
           "model_updated": (235, 100, 0), "coherence": (30, 150, 70)}
WIDTHS = {"measured": 1.2, "model_initial": 1.5, "model_updated": 3.0}
LABELS = {"measured": "measured", "model_initial": "initial model", "model_updated": "updated model"}
NO_RESPONSE_DB = 120.0
RANGE_DB = 80.0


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


def magnitude_plot(frf: FrfReview, o: int, i: int, height: float = 100.0) -> Plot:
    """The pair's magnitude plot: the top ``RANGE_DB`` below its largest measured value."""
    top = float(np.ceil((magnitude_db(frf.measured[o, i]).max() + 5) / 10) * 10)
    f = frf.frequency_hz
    unit = f" re 1 {frf.unit}" if frf.unit else ""
    return Plot((float(f.min()), float(f.max())), (top - RANGE_DB, top), "frequency [Hz]",
                f"|H| [dB{unit}]", height=height)


def coherence_plot(frf: FrfReview, magnitude: Plot) -> Plot:
    """The coherence plot under ``magnitude``."""
    return Plot(magnitude.x_range, (0.0, 1.0), "frequency [Hz]", "coherence", height=magnitude.height * 0.3,
                origin=(0.0, magnitude.height * 0.3 + 22.0))


def log_frf_pair(rec: rr.RecordingStream, frf: FrfReview, o: int, i: int) -> None:
    """Magnitude (every curve) and coherence of output ``o`` per input ``i``: one view,
    three entities (:func:`hopperid.review.plot2d.log_plot`)."""
    f = frf.frequency_hz
    plot, frame, labels, data = magnitude_plot(frf, o, i), Lines(), Labels(), Lines()
    axes(plot, frame, labels, f"{frf.outputs[o]} / {frf.inputs[i]}")
    present = curves(frf)
    drawn = {name: name == "measured" or bool(responding(frf, h)[o, i]) for name, h in present.items()}
    for name in sorted(present, key=lambda n: n == "measured"):   # the measured curve on top
        if drawn[name]:
            draw_curves(plot, data, [(f, magnitude_db(present[name][o, i]))], COLOURS[name], WIDTHS[name])
    names = [LABELS[n] + ("" if drawn[n] else ": no modelled response") for n in present]
    legend(plot, frame, labels, names, [COLOURS[n] for n in curves(frf)])
    coh = coherence_plot(frf, plot)
    axes(coh, frame, labels)
    draw_curves(coh, data, [(f, frf.coherence[o, i])], COLOURS["coherence"], 1.0)
    log_plot(rec, pair_path(frf.outputs[o], frf.inputs[i]), frame, labels, data)


def pair_bounds(frf: FrfReview) -> tuple[tuple[float, float], tuple[float, float]]:
    """Scene ranges of one pair's view (magnitude and coherence plots)."""
    plot = magnitude_plot(frf, 0, 0)
    (x0, x1), (y0, _) = plot.bounds()
    coh = coherence_plot(frf, plot)
    return (x0, x1), (y0, coh.origin[1] + 0.1 * plot.height)   # room for the coherence's tick labels


def log_frfs(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """Every (output, input) pair."""
    for o in range(len(frf.outputs)):
        for i in range(len(frf.inputs)):
            log_frf_pair(rec, frf, o, i)
