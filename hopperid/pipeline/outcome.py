"""What every test's result shares, FRF or output-only: the provenance part of its results
document (the pipeline, the inputs with their digests and streams) and the finishing steps
(the design step on the updated model, the updated model file's text, the notes)."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.ingest import Recording, TestSetup
from hopperid.model import Model
from hopperid.model.spec import model_to_dict
from hopperid.pipeline.cache import hopperid_version
from hopperid.pipeline.outputs import file_sha256
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings


def stream_summary(recording: Recording) -> list[dict[str, Any]]:
    """Per stream: topic, samples, rate, gaps, clipped and non-finite counts."""
    return [{"topic": s.topic, "message_type": s.message_type, "samples": s.samples,
             "sample_rate_hz": s.checks.sample_rate_hz, "gaps": s.checks.gaps,
             "clipped": s.checks.total_clipped, "nonfinite": s.checks.total_nonfinite}
            for s in recording.streams]


def provenance(settings: PipelineSettings, logs: Sequence[Path], recordings: Sequence[Recording],
               setup: TestSetup, model: Model) -> dict[str, Any]:
    """The ``pipeline`` and ``inputs`` parts of results.json (``model``: the starting one)."""
    return {
        "pipeline": {"name": settings.pipeline.name, "file": str(settings.path),
                     "hopperid_version": hopperid_version(),
                     "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")},
        "inputs": {"logs": [{"path": str(p), "sha256": file_sha256(p), "streams": stream_summary(r),
                             "read": {"complete": r.reads[0].complete if r.reads else True,
                                      "messages_read": sum(x.messages_read for x in r.reads)}}
                            for p, r in zip(logs, recordings)],
                   "setup": str(setup.path), "model": model.source}}


def finished(settings: PipelineSettings, document: dict[str, Any], arrays: dict[str, np.ndarray],
             review: Any, model: Model, final: Model | None, caught: Sequence[str]) -> TestResult:
    """The test's result: the design step (with a ``[design]`` section) on the updated model
    (``final``, else the starting ``model``) and its notes in the review, the updated model
    file's text, the document's warnings and then those ``caught`` on the way."""
    if settings.design is not None:
        from hopperid.design.step import design_document

        document["design"] = design_document(settings.design, settings.margins, final or model,
                                             document["update"])
    if document.get("design"):
        from hopperid.review.run_inputs import with_design_notes

        review = with_design_notes(review, document)
    toml = ""
    if final is not None:
        import tomli_w

        toml = tomli_w.dumps(model_to_dict(final))
    notes = tuple(dict.fromkeys([*document["warnings"], *caught]))
    return TestResult(document, arrays, toml, review, notes)
