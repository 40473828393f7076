"""Review: one rerun recording (``.rrd``) of every stage, with a default blueprint.

The only package module that imports rerun. Data flow: stage results -> plain
:class:`ReviewInputs` (:mod:`.inputs`, constructors in :mod:`.build`) ->
:func:`write_review` (one ``log_*`` function per thing logged, :mod:`.blueprint` for the
layout, :mod:`.plot2d` for the static line plots). :func:`save_inputs` /
:func:`load_inputs` (:mod:`.store`) keep the inputs as a plain ``.npz`` beside the
results, which is all ``hopperid review DIR`` reads (nothing of :mod:`hopperid.pipeline`).
Timelines and entity paths are documented in :mod:`.paths`; the tabs in docs/review.md.
"""

from hopperid.review.inputs import FrfReview, Geometry, ModalReview, ReviewInputs, ShapeAnimation, \
    StabilizationReview, StreamTrace, UpdateHistory
from hopperid.review.store import INPUTS_FILE, load_inputs, save_inputs
from hopperid.review.write import write_review

__all__ = ["FrfReview", "Geometry", "ModalReview", "ReviewInputs", "ShapeAnimation", "StabilizationReview",
           "StreamTrace", "UpdateHistory", "INPUTS_FILE", "load_inputs", "save_inputs", "write_review"]
