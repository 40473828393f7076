"""The model update: cost and parameters per iteration (static bar charts over the
iteration number), a value table, and the model FRF converging on the ``iteration`` timeline.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.frfs import COLOURS, bar, magnitude_db
from hopperid.review.inputs import FrfReview, UpdateHistory
from hopperid.review.paths import ITERATION, pair_path, slug


def parameter_table(update: UpdateHistory) -> str:
    """Markdown: one row per iteration, the cost and every parameter value."""
    head = "| iteration | cost | " + " | ".join(update.parameter_names) + " |"
    rule = "|---" * (2 + len(update.parameter_names)) + "|"
    rows = [f"| {k} | {update.cost[k]:.6g} | " + " | ".join(f"{v:.6g}" for v in update.parameters[k]) + " |"
            for k in range(update.iterations)]
    return "\n".join(["## Model update", "", head, rule, *rows])


def log_history(rec: rr.RecordingStream, update: UpdateHistory) -> None:
    """Cost and each parameter relative to its initial value, against the iteration."""
    k = np.arange(update.iterations, dtype=np.float64)
    rr.log("update/cost", rr.BarChart(update.cost, abscissa=k, color=(200, 60, 60)), static=True, recording=rec)
    initial = np.where(update.parameters[0] != 0, update.parameters[0], 1.0)
    for p, name in enumerate(update.parameter_names):
        rr.log(f"update/parameters/{slug(name)}", rr.BarChart(update.parameters[:, p] / initial[p], abscissa=k),
               static=True, recording=rec)
    rr.log("update/table", rr.TextDocument(parameter_table(update), media_type="text/markdown"), static=True,
           recording=rec)


def log_converging(rec: rr.RecordingStream, update: UpdateHistory, frf: FrfReview,
                   model_frf: np.ndarray) -> None:
    """Per pair: the measured magnitude (static) and the model's at each iteration."""
    f = frf.frequency_hz
    for o, out in enumerate(frf.outputs):
        for i, inp in enumerate(frf.inputs):
            base = f"update/frf/{pair_path(out, inp).removeprefix('frf/')}"
            rr.log(f"{base}/measured", bar(magnitude_db(frf.measured[o, i]), f, COLOURS["measured"]), static=True,
                   recording=rec)
            for it in range(update.iterations):
                rec.set_time(ITERATION, sequence=it)
                rr.log(f"{base}/model", bar(magnitude_db(model_frf[it, o, i]), f, COLOURS["model_updated"]),
                       recording=rec)
    rec.reset_time()


def log_update(rec: rr.RecordingStream, update: UpdateHistory, frfs: tuple[FrfReview, ...]) -> None:
    """The whole update history."""
    log_history(rec, update)
    if update.model_frf is not None:
        for frf, model_frf in zip(frfs, update.model_frf):
            log_converging(rec, update, frf, model_frf)
