"""The review's plain-data inputs, built from one test's stage results.

The values come from the same arrays and documents the pipeline writes (arrays.npz,
results.json), so the recording shows exactly what the files hold.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.design.step import design_markdown
from hopperid.formatting import parameter_unit
from hopperid.ingest import Recording, TestSetup
from hopperid.model import Model, assemble, build_basis, set_parameters
from hopperid.model.sensors import specific_force_frf
from hopperid.experiment.identify import Identification
from hopperid.updating.update import UpdateResult


def _frf_reviews(arrays: dict[str, np.ndarray], frfs: list[dict[str, Any]]):
    from hopperid.review.inputs import FrfReview

    out = []
    for info in frfs:
        key = f"frf.{info['key']}"
        h = arrays[f"{key}.H"]
        coherence = np.repeat(arrays[f"{key}.coherence"][:, None, :], h.shape[1], axis=1)
        out.append(FrfReview(arrays[f"{key}.frequency_hz"], h, coherence,
                             tuple(info["channels"]), tuple(info["inputs"]), info["unit"],
                             arrays.get(f"{key}.model_initial"),
                             arrays.get(f"{key}.model_updated")))
    return tuple(out)


def _stabilization(identification: Identification):
    from hopperid.review.inputs import StabilizationReview

    tests = [t for t in identification.tests if t.modal.diagram is not None]
    if not tests:
        return None
    best = max(tests, key=lambda t: len(t.modal.modes))
    orders = best.modal.diagram.orders
    return StabilizationReview(np.array([o.order for o in orders]),
                               tuple(np.asarray(o.frequency_hz) for o in orders),
                               tuple(np.asarray(o.damping_ratio) for o in orders),
                               tuple(np.asarray(o.stable) for o in orders),
                               np.array([m.frequency_hz for m in best.modal.modes]))


def _modal(identification: Identification):
    from hopperid.review.inputs import ModalReview

    modes = identification.modes
    return ModalReview(np.array([m.frequency_hz for m in modes]),
                       np.array([m.damping_ratio for m in modes]),
                       np.array([m.frequency_std_hz for m in modes]),
                       np.array([m.damping_ratio_std for m in modes]),
                       np.array([m.mpc for m in modes]),
                       np.array([-1 if m.model_mode is None else m.model_mode for m in modes]),
                       np.nan_to_num(identification.mac.reshape(len(modes), -1)),
                       identification.model_modes.frequency_hz,
                       identification.model_modes.damping_ratio)


def _shapes(model: Model, geometry, identification: Identification):
    from hopperid.review.build import shape_animation

    modes = identification.model_modes
    animations = [shape_animation(model, geometry, "model", modes.frequency_hz,
                                  modes.shapes, modes.coordinates, damping_ratio=modes.damping_ratio)]
    measured = [m for m in identification.modes if m.shape is not None]
    if measured:
        # coordinates the sensors do not resolve (NaN) are drawn at rest
        shapes = np.column_stack([np.nan_to_num(m.shape) for m in measured])
        animations.append(shape_animation(model, geometry, "measured",
                                          np.array([m.frequency_hz for m in measured]),
                                          shapes, modes.coordinates,
                                          damping_ratio=np.array([m.damping_ratio for m in measured])))
    return tuple(animations)


def _update_history(update: UpdateResult, model: Model, identification: Identification):
    from hopperid.review.inputs import UpdateHistory

    names = tuple(update.parameters)
    accepted = [it for it in update.history if it.accepted]   # the iterations the CLI counts
    params = np.array([[it.parameters[n] for n in names] for it in accepted])
    basis = build_basis(model)
    model_frf = []
    for test in identification.tests:
        m, f = test.measurement, test.frf.frequency_hz
        model_frf.append(np.array([
            specific_force_frf(assemble(set_parameters(model, dict(zip(names, row))), basis), f,
                               m.input_vectors, m.sensors) for row in params]))
    return UpdateHistory(names, params, np.array([it.cost for it in accepted]),
                         tuple(model_frf), parameter_units=tuple(parameter_unit(n) for n in names),
                         parameter_std=np.array([update.parameters[n].std for n in names]),
                         frf_error_db=(update.frf_error_db_before["all"],
                                       update.frf_error_db_after["all"]))


def review_inputs(name: str, source: str | Path, setup: TestSetup, recordings: Sequence[Recording],
                  identification: Identification, model: Model, update: UpdateResult | None,
                  arrays: dict[str, np.ndarray], frfs: list[dict[str, Any]]):
    """Build the :class:`hopperid.review.inputs.ReviewInputs` of one test of the pipeline
    ``name`` (its file ``source``)."""
    from hopperid.review.build import model_geometry, recording_traces
    from hopperid.review.inputs import ReviewInputs

    points = [(e.name, e.point_m, ()) for e in setup.excitations if len(e.point_m) == 3]
    geometry = model_geometry(model, [s.name for s in setup.sensors],
                              np.array([s.position_m for s in setup.sensors]).reshape(-1, 3),
                              sensor_axes=[s.axes for s in setup.sensors],
                              sensor_bodies=[s.body for s in setup.sensors], excitations=points)
    streams = tuple(t for r in recordings for t in recording_traces(r))
    notes = [f"pipeline `{name}` ({source})", "",
             *[f"- warning: {w}" for w in identification.warnings[:20]]]
    return ReviewInputs(
        title=f"hopperid review: {name}", streams=streams,
        frfs=_frf_reviews(arrays, frfs), stabilization=_stabilization(identification),
        modal=_modal(identification) if identification.modes else None, geometry=geometry,
        shapes=_shapes(model, geometry, identification),
        update=None if update is None else _update_history(update, model, identification),
        notes="\n".join(notes))


def with_design_notes(review: Any, doc: dict[str, Any]) -> Any:
    """The review inputs with the design section added to the overview notes (the review
    recording's first page); unchanged when there is no review or no design."""
    lines = design_markdown(doc)
    if review is None or not lines or not hasattr(review, "notes"):
        return review
    return dataclasses.replace(review, notes="\n".join([review.notes, "", *lines]))
