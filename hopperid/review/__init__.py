"""Review: one rerun recording (``.rrd``) of every stage, with a default blueprint.

The only package module that imports rerun. Data flow: stage results -> plain
:class:`ReviewInputs` (:mod:`.inputs`, constructors in :mod:`.build`) ->
:func:`write_review` (one ``log_*`` function per thing logged, :mod:`.blueprint` for the
layout, :mod:`.plot2d` for the static line plots). :func:`save_inputs` /
:func:`load_inputs` (:mod:`.store`) keep the inputs as a plain ``.npz`` beside the
results, which is all ``hopperid review DIR`` reads (nothing of :mod:`hopperid.pipeline`).
Timelines and entity paths are documented in :mod:`.paths`; the tabs in docs/review.md.

:func:`write_review` (and with it rerun, 0.6 s to import) is imported on first use: a
cached ``hopperid run`` unpickles :class:`ReviewInputs` without writing a recording.
"""

from __future__ import annotations

from typing import Any

from hopperid.review.inputs import FrfReview, Geometry, ModalReview, ReviewInputs, ShapeAnimation, \
    SpectraReview, StabilizationReview, StreamTrace, UpdateHistory
from hopperid.review.store import INPUTS_FILE, load_inputs, save_inputs


def __getattr__(name: str) -> Any:
    if name == "write_review":
        from hopperid.review.write import write_review

        return write_review
    raise AttributeError(f"module 'hopperid.review' has no attribute {name!r}")


__all__ = ["FrfReview", "Geometry", "ModalReview", "ReviewInputs", "ShapeAnimation", "SpectraReview", "StabilizationReview",
           "StreamTrace", "UpdateHistory", "INPUTS_FILE", "load_inputs", "save_inputs", "write_review"]
