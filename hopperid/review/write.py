"""Write the review recording (``.rrd``) with its default blueprint; no viewer needed."""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from hopperid.review.blueprint import Start, mode_title, review_blueprint
from hopperid.review.frfs import log_frfs
from hopperid.review.geometry import log_rest, log_shapes
from hopperid.review.inputs import ReviewInputs
from hopperid.review.modal import log_modal, log_stabilization
from hopperid.review.paths import MODE_PHASE, TIME
from hopperid.review.signals import log_signals, logs
from hopperid.review.spectra import log_spectra, log_stabilization_harmonics
from hopperid.review.update import log_update

APPLICATION_ID = "hopperid_review"

GUIDE = f"""### Reading this recording
- **Overview**: the modal table (numbers rounded to their uncertainty) and the MAC values.
- **FRFs**: per test, the largest responses: magnitude [dB] over frequency [Hz], measured
  (blue), initial model (grey), updated model (orange), coherence beneath; then every
  channel as a small plot (scroll to zoom).
- **Stabilization**: stable poles green, unstable grey, selected modes red; the sum of the
  FRF magnitudes behind.
- **Spectra** (an output-only test): the sum of the response spectra, the identified modes
  (red, numbered) and, apart, the harmonics of the running machine (orange, `h1`, `h2`...:
  lines, not modes; their table is on the Overview, apart from the modal table; they are
  also marked orange on the stabilization diagram).
- **Modes**: each mode over one cycle (press play; timeline `{MODE_PHASE}`, or the first
  second of `{TIME}`), over the undeformed rig in grey; the initial model and the measured
  shape side by side, each in its own view with the same fixed camera. Last: the MAC
  drawn as cells and the rig at rest as the model file and the setup draw it.
- **Update**: cost (log) and parameters over the iterations, the table, the model FRF of
  every iteration (grey to orange) over the measured one.
- **Signals**: per log, every stream and quantity as a strip chart over time [s] (s since
  the log's first sample; min/max envelopes; scroll to zoom); orange dots on the top edge
  mark gaps, red dots clipped samples; a mean that dominates (gravity) is removed and named
  in the legend.
"""


def overview_text(inputs: ReviewInputs) -> str:
    """Markdown of the overview page: notes, the guide, the streams and their problems."""
    lines = [f"# {inputs.title}", "", inputs.notes, "", GUIDE]
    if inputs.streams:
        lines += ["### Streams", "", "| log | topic | samples | gaps (missing) | clipped |", "|---|---|---|---|---|"]
        lines += [f"| {t.log} | {t.topic} | {t.time_s.size} | {t.gap_index.size} ({int(t.gap_missing.sum())}) "
                  f"| {sum(c.size for c in t.clipped_index)} |" for t in inputs.streams]
    return "\n".join(lines)


def log_review(rec: rr.RecordingStream, inputs: ReviewInputs) -> None:
    """Log every part of ``inputs`` present to ``rec``, in the order the viewer should get
    them: the summary (overview, modal table, MAC, rig), then FRFs, stabilization and
    update, then the mode animations, the signals last. ``rr.log`` goes through rerun's
    batcher while ``send_columns`` goes straight to the file, so each part is flushed
    before the next."""
    rr.log("overview", rr.TextDocument(overview_text(inputs), media_type="text/markdown"), static=True, recording=rec)
    if inputs.modal is not None:
        log_modal(rec, inputs.modal)
    if inputs.geometry is not None:
        log_rest(rec, inputs.geometry)
    rec.flush()
    for frf in inputs.frfs:
        log_frfs(rec, frf)
    if inputs.stabilization is not None:
        log_stabilization(rec, inputs.stabilization, inputs.frfs)
    if inputs.spectra is not None:
        log_spectra(rec, inputs.spectra)
        if inputs.stabilization is not None:
            log_stabilization_harmonics(rec, inputs.stabilization, inputs.spectra)
    if inputs.update is not None:
        log_update(rec, inputs.update, inputs.frfs)
    rec.flush()
    for shapes in inputs.shapes:
        titles = tuple(mode_title(shapes, k, inputs.modal) for k in range(shapes.frequency_hz.size))
        log_shapes(rec, inputs.geometry, shapes, titles)
    rec.flush()
    for traces in logs(inputs.streams).values():
        log_signals(rec, traces)


def write_review(inputs: ReviewInputs, path: str | Path, start: Start = Start()) -> Path:
    """Write the review of ``inputs`` to ``path`` (an ``.rrd`` file) and return the path.

    Parameters
    ----------
    inputs : ReviewInputs
    path : str or Path
        Output file; its folder is created.
    start : Start
        Where the viewer opens (default: the overview, timeline ``time``, paused).

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
    rec.set_log_tick_enabled(False)
    rec.set_log_time_enabled(False)
    rec.save(path, default_blueprint=review_blueprint(inputs, start))
    try:
        log_review(rec, inputs)
        rec.flush()
    finally:
        rec.disconnect()
    return path
