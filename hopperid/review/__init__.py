"""Review: one rerun recording (``.rrd``) of every stage, with a default blueprint.

The only package module that imports rerun. Data flow: stage results -> plain
:class:`ReviewInputs` (:mod:`.inputs`, constructors in :mod:`.build`) ->
:func:`write_review` (one ``log_*`` function per thing logged, :mod:`.blueprint` for the
layout). Timelines and entity paths are documented in :mod:`.paths`.
"""

from hopperid.review.inputs import FrfReview, Geometry, ModalReview, ReviewInputs, ShapeAnimation, \
    StabilizationReview, StreamTrace, UpdateHistory
from hopperid.review.store import INPUTS_FILE, load_inputs, save_inputs
from hopperid.review.write import write_review

__all__ = ["FrfReview", "Geometry", "ModalReview", "ReviewInputs", "ShapeAnimation", "StabilizationReview",
           "StreamTrace", "UpdateHistory", "INPUTS_FILE", "load_inputs", "save_inputs", "write_review"]
