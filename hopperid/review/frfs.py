"""FRFs as bar charts over frequency [Hz]: magnitude [dB], phase [deg], coherence.

A bar chart's abscissa is the frequency itself, so the axis reads in Hz and the charts are
static (readable whatever timeline is active). Curves of one pair overlay in one view.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import FrfReview
from hopperid.review.paths import FRF_CURVES, pair_path

COLOURS = {"measured": (40, 110, 230, 150), "model_initial": (150, 150, 150, 110),
           "model_updated": (230, 110, 20, 130), "coherence": (40, 160, 80, 160)}


def magnitude_db(h: np.ndarray) -> np.ndarray:
    """``20 log10 |h|`` [dB re 1 FRF unit] (-400 dB where ``h`` is 0)."""
    return 20.0 * np.log10(np.maximum(np.abs(h), 1e-20))


def phase_deg(h: np.ndarray) -> np.ndarray:
    """Phase angle of ``h`` in (-180, 180] [deg]."""
    return np.degrees(np.angle(h))


def bin_widths(frequency_hz: np.ndarray) -> np.ndarray:
    """Bar widths [Hz]: the spacing to the neighbouring lines (1 for a single line)."""
    if frequency_hz.size < 2:
        return np.ones_like(frequency_hz)
    return np.gradient(frequency_hz)


def bar(values: np.ndarray, frequency_hz: np.ndarray, colour: tuple[int, ...]) -> rr.BarChart:
    """A bar chart of ``values`` against ``frequency_hz`` [Hz]."""
    return rr.BarChart(np.asarray(values, np.float64), abscissa=frequency_hz, widths=bin_widths(frequency_hz),
                       color=colour)


def curves(frf: FrfReview) -> dict[str, np.ndarray]:
    """The FRF arrays present, by curve name (measured first)."""
    found = {"measured": frf.measured, "model_initial": frf.model_initial, "model_updated": frf.model_updated}
    return {k: found[k] for k in FRF_CURVES if found[k] is not None}


def log_frf_pair(rec: rr.RecordingStream, frf: FrfReview, o: int, i: int) -> None:
    """Magnitude, phase and coherence of output ``o`` per input ``i``, every curve."""
    base, f = pair_path(frf.outputs[o], frf.inputs[i]), frf.frequency_hz
    for name, h in curves(frf).items():
        rr.log(f"{base}/magnitude/{name}", bar(magnitude_db(h[o, i]), f, COLOURS[name]), static=True, recording=rec)
        rr.log(f"{base}/phase/{name}", bar(phase_deg(h[o, i]), f, COLOURS[name]), static=True, recording=rec)
    rr.log(f"{base}/coherence", bar(frf.coherence[o, i], f, COLOURS["coherence"]), static=True, recording=rec)


def log_frfs(rec: rr.RecordingStream, frf: FrfReview) -> None:
    """Every (output, input) pair."""
    for o in range(len(frf.outputs)):
        for i in range(len(frf.inputs)):
            log_frf_pair(rec, frf, o, i)
