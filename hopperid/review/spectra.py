"""An output-only test: its response spectra with the modes and, apart, the machine's lines.

The plot (:data:`~hopperid.review.paths.SPECTRA_PATH`) is the channels' power spectral
densities, each over its median, averaged [dB] over frequency [Hz], the identified modes as red
lines numbered as in the modal table, and the harmonics (lines of the running machine, not
modes) as orange lines labelled ``h<k>`` in their own entity (``<plot>/harmonics``). The
harmonics have their own table (:data:`~hopperid.review.paths.HARMONICS_TABLE_PATH`),
apart from the modal table, and their own entity on the stabilization diagram
(:data:`~hopperid.review.paths.STABILIZATION_HARMONICS_PATH`).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.formatting import format_value
from hopperid.review.inputs import SpectraReview, StabilizationReview
from hopperid.review.modal import BACKGROUND, SELECTED, stabilization_plot
from hopperid.review.paths import HARMONICS_TABLE_PATH, SPECTRA_PATH, STABILIZATION_HARMONICS_PATH
from hopperid.review.plot2d import Labels, Lines, Plot, axes, curves, legend, log_plot

HARMONIC = (230, 130, 0)


def spectra_plot(spectra: SpectraReview) -> Plot:
    """Frequency from 0 to the spectra's last line; dB from the 1st percentile to 5 dB over
    the peak."""
    db = spectra.level_db
    return Plot((0.0, float(spectra.frequency_hz.max())), (float(np.percentile(db, 1)), float(db.max()) + 5.0),
                "frequency [Hz]", "channel PSDs over their median, averaged [dB]")


def harmonics_table(spectra: SpectraReview) -> str:
    """Markdown table of the harmonics (not modes): frequency, multiple, evidence."""
    rows = [f"## Harmonics: lines of the running machine, not modes ({spectra.harmonic_hz.size})", "",
            "| harmonic | f [Hz] | multiple of the operating frequency | evidence |", "|---|---|---|---|"]
    rows += [f"| h{k + 1} | {f:.4f} | {m if m > 0 else '-'} | {e} |"
             for k, (f, m, e) in enumerate(zip(spectra.harmonic_hz, spectra.harmonic_multiple,
                                               spectra.harmonic_evidence))]
    return "\n".join(rows if spectra.harmonic_hz.size else rows[:1] + ["", "None found."])


def _vertical(plot: Plot, frequency_hz: np.ndarray) -> list[np.ndarray]:
    lo, hi = plot.y_range
    return [plot.scene([f, f], [lo, hi]) for f in frequency_hz]


def log_harmonic_lines(rec: rr.RecordingStream, path: str, plot: Plot, spectra: SpectraReview) -> None:
    """The harmonics as orange vertical lines labelled ``h<k> <f> Hz`` at the foot of
    ``plot``, as the entity ``path``."""
    if not spectra.harmonic_hz.size:
        return
    foot = plot.scene(spectra.harmonic_hz, np.full(spectra.harmonic_hz.size, plot.y_range[0]))
    rr.log(path, rr.LineStrips2D(_vertical(plot, spectra.harmonic_hz), colors=HARMONIC, radii=-0.75, draw_order=5.0),
           rr.Points2D(foot - (0.0, 3.0), labels=[f"h{k + 1} {format_value(f)} Hz" for k, f in
                                                  enumerate(spectra.harmonic_hz)],
                       colors=HARMONIC, radii=-0.01, show_labels=True, draw_order=21.0),
           static=True, recording=rec)


def log_spectra(rec: rr.RecordingStream, spectra: SpectraReview) -> None:
    """The spectra plot (modes numbered, harmonics apart) and the harmonics table."""
    plot, frame, labels, data = spectra_plot(spectra), Lines(), Labels(), Lines()
    axes(plot, frame, labels, "response spectra: identified modes and, apart, harmonics")
    curves(plot, data, [(spectra.frequency_hz, spectra.level_db)], BACKGROUND, 1.0)
    data.add(_vertical(plot, spectra.mode_hz), SELECTED, 1.0)
    top = plot.scene(spectra.mode_hz, np.full(spectra.mode_hz.size, plot.y_range[1]))
    labels.add(top - (0.0, 4.0), [f"{k + 1}: {format_value(f)} Hz" for k, f in enumerate(spectra.mode_hz)],
               (190, 30, 30))
    legend(plot, frame, labels, ["response spectrum (channels averaged)", "identified mode", "harmonic (not a mode)"],
           [BACKGROUND, SELECTED, HARMONIC], at=(0.6, 0.95))
    log_plot(rec, SPECTRA_PATH, frame, labels, data)
    log_harmonic_lines(rec, f"{SPECTRA_PATH}/harmonics", plot, spectra)
    rr.log(HARMONICS_TABLE_PATH, rr.TextDocument(harmonics_table(spectra), media_type="text/markdown"),
           static=True, recording=rec)


def log_stabilization_harmonics(rec: rr.RecordingStream, stab: StabilizationReview,
                                spectra: SpectraReview) -> None:
    """The harmonics on the stabilization diagram, in their own entity (the selected
    modes' lines are the modes only)."""
    log_harmonic_lines(rec, STABILIZATION_HARMONICS_PATH, stabilization_plot(stab), spectra)
