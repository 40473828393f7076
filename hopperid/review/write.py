"""Write the review recording (``.rrd``) with its default blueprint; no viewer needed."""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from hopperid.review.blueprint import review_blueprint
from hopperid.review.frfs import log_frfs
from hopperid.review.geometry import log_rest, log_shapes
from hopperid.review.inputs import ReviewInputs
from hopperid.review.modal import log_modal, log_stabilization
from hopperid.review.paths import ITERATION, MODE_PHASE, TIME
from hopperid.review.signals import log_stream
from hopperid.review.update import log_update

APPLICATION_ID = "hopperid_review"

GUIDE = f"""### Reading this recording
- **Overview, FRF, Stabilization, Update** (cost, parameters): static, any timeline.
  FRFs are bar charts over frequency [Hz]: measured (blue), model initial (grey), updated (orange).
- **Signals**: timeline `{TIME}` (s since each log's first sample); orange triangles mark
  gaps, red crosses clipped samples.
- **Modes**: timeline `{MODE_PHASE}` (one cycle), press play; shapes are exaggerated.
- **Update, converging FRF**: timeline `{ITERATION}` (0 = initial model).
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
    """Log every part of ``inputs`` present to ``rec``."""
    rr.log("overview", rr.TextDocument(overview_text(inputs), media_type="text/markdown"), static=True, recording=rec)
    for trace in inputs.streams:
        log_stream(rec, trace)
    for frf in inputs.frfs:
        log_frfs(rec, frf)
    if inputs.stabilization is not None:
        log_stabilization(rec, inputs.stabilization)
    if inputs.modal is not None:
        log_modal(rec, inputs.modal)
    if inputs.geometry is not None:
        log_rest(rec, inputs.geometry)
        for shapes in inputs.shapes:
            log_shapes(rec, inputs.geometry, shapes)
    if inputs.update is not None:
        log_update(rec, inputs.update, inputs.frfs)


def write_review(inputs: ReviewInputs, path: str | Path) -> Path:
    """Write the review of ``inputs`` to ``path`` (an ``.rrd`` file) and return the path.

    Parameters
    ----------
    inputs : ReviewInputs
    path : str or Path
        Output file; its folder is created.

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
    rec.set_log_tick_enabled(False)
    rec.set_log_time_enabled(False)
    rec.save(path, default_blueprint=review_blueprint(inputs))
    try:
        log_review(rec, inputs)
        rec.flush()
    finally:
        rec.disconnect()
    return path
