"""The stages of one test, as the pipeline runs them: ingest -> FRF -> identify -> update.

:func:`process_test` returns a :class:`~hopperid.pipeline.results.TestResult`: the results
document (schema in ``docs/pipeline-file.md``), the arrays behind the plots, the updated
model file and the review inputs. The review recording is written by the pipeline from
those inputs; no stage imports rerun.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.errors import UpdateError
from hopperid.ingest import Recording, TestSetup, load_setup
from hopperid.ingest.logcache import read_log_cached
from hopperid.model import Model, assemble, build_basis, modal_analysis, read_model, \
    resonance_margins
from hopperid.model.sensors import specific_force_frf
from hopperid.model.spec import model_to_dict
from hopperid.experiment.identify import Identification, identification_document, \
    identify_recordings
from hopperid.pipeline.cache import hopperid_version
from hopperid.pipeline.outputs import file_sha256
from hopperid.formatting import jsonable
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings
from hopperid.experiment.update import update_from_identification
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.reconcile import parse_exclusion
from hopperid.updating.update import UpdateResult, accepted_iterations, result_json


def stream_summary(recording: Recording) -> list[dict[str, Any]]:
    """Per stream: topic, samples, rate, gaps, clipped and non-finite counts."""
    return [{"topic": s.topic, "message_type": s.message_type, "samples": s.samples,
             "sample_rate_hz": s.checks.sample_rate_hz, "gaps": s.checks.gaps,
             "clipped": s.checks.total_clipped, "nonfinite": s.checks.total_nonfinite}
            for s in recording.streams]


def frf_arrays(identification: Identification, nominal: Model, updated: Model | None
               ) -> tuple[dict[str, np.ndarray], list[dict[str, Any]]]:
    """Measured FRFs and the model's (initial and updated) per test, and their index."""
    basis = build_basis(nominal)
    models = {"model_initial": assemble(nominal, basis)}
    if updated is not None:
        models["model_updated"] = assemble(updated, basis)
    arrays, index = {}, []
    for k, test in enumerate(identification.tests):
        m, est = test.measurement, test.frf
        key = f"frf.{k}"
        arrays[f"{key}.frequency_hz"] = np.asarray(est.frequency_hz)
        arrays[f"{key}.H"] = np.asarray(est.H)
        arrays[f"{key}.coherence"] = np.asarray(est.coherence)
        arrays[f"{key}.H_variance"] = np.asarray(est.H_variance)
        for name, lm in models.items():
            arrays[f"{key}.{name}"] = specific_force_frf(lm, est.frequency_hz, m.input_vectors,
                                                         m.sensors)
        index.append({"key": str(k), "log": m.sources[0], "inputs": list(m.input_names),
                      "channels": list(m.channel_names), "estimator": est.estimator,
                      "excitation": test.excitation, "unit": "m/(N s^2)"})
    return arrays, index


def stabilization_arrays(identification: Identification) -> dict[str, np.ndarray]:
    """Every test's stabilization diagram, one row per pole (``stabilization.test`` says
    which test)."""
    rows: dict[str, list] = {"test": [], "order": [], "frequency_hz": [], "damping_ratio": [],
                             "stable": []}
    for k, test in enumerate(identification.tests):
        diagram = test.modal.diagram
        if diagram is None:
            continue
        for order in diagram.orders:
            n = len(order.frequency_hz)
            rows["test"] += [k] * n
            rows["order"] += [order.order] * n
            rows["frequency_hz"] += list(order.frequency_hz)
            rows["damping_ratio"] += list(order.damping_ratio)
            rows["stable"] += list(order.stable)
    return {f"stabilization.{name}": np.asarray(values) for name, values in rows.items()}


def model_summary(model: Model, settings: PipelineSettings
                  ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """A model's modes (``mode`` from 1, ``frequency_hz = |lambda| / 2 pi``, damping ratio,
    shape) and their resonance margins to the operating band, from one modal analysis."""
    modes = modal_analysis(assemble(model))
    f, z = modes.frequency_hz, modes.damping_ratio
    listed = [{"mode": k + 1, "frequency_hz": float(f[k]), "damping_ratio": float(z[k]),
               "shape": dict(zip(modes.coordinates, map(float, modes.shapes[:, k])))}
              for k in range(len(f))]
    margins = resonance_margins(f, z, settings.margins.band_hz, settings.margins.required_ratio)
    return listed, [{"mode": k + 1, "frequency_hz": g.frequency_hz,
                     "damping_ratio": g.damping_ratio, "margin_hz": g.margin_hz,
                     "margin_ratio": g.margin_ratio, "side": g.side, "clear": g.clear,
                     "statement": g.statement} for k, g in enumerate(margins)]


#: Keys of the update's per-mode rows that the document's ``margins`` hold once.
_MARGIN_KEYS = ("clear", "margin_hz", "statement")


def update_document(update: UpdateResult) -> dict[str, Any]:
    """The update's part of results.json: :func:`result_json` with ``mode`` numbers from 1,
    ``iterations`` (one entry per model evaluation, for the review) and ``n_iterations``
    (the count the verdict states); the margins are left to the document's ``margins``."""
    doc = result_json(update)
    doc["modes"] = [{"mode": m.pop("index"), **{k: v for k, v in m.items()
                                               if k not in _MARGIN_KEYS}} for m in doc["modes"]]
    doc["iterations"] = [{"iteration": h["evaluation"], "cost": h["cost"],
                          "parameters": h["parameters"]} for h in doc["history"]]
    doc["n_iterations"] = accepted_iterations(update.history)
    return doc


def with_updated_model(modes: list[dict[str, Any]], update_doc: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The identified modes with the updated model's mode each pairs with through its
    initial-model mode (the update pairs the two models' modes by MAC):
    ``updated_model_mode`` (from 1) and ``updated_model_frequency_hz``, None without an
    update or a pairing."""
    after = {m["mode_before"]: m for m in (update_doc or {}).get("modes", [])}
    out = []
    for m in modes:
        partner = after.get(m.get("model_mode"))
        out.append({**m, "updated_model_mode": None if partner is None else partner["mode"],
                    "updated_model_frequency_hz": None if partner is None else partner["frequency_hz"]})
    return out


def run_update(identification: Identification, model: Model, settings: PipelineSettings
               ) -> tuple[UpdateResult | None, str]:
    """The update step; ``(None, why)`` when it cannot run (the nominal model is kept)."""
    if not settings.update.free:
        return None, "no free parameters: the model was not updated"
    try:
        result = update_from_identification(
            identification, model, settings.update.free, band_hz=settings.update.band_hz,
            fit=FitOptions(regularization=settings.update.regularization),
            reconcile=ReconcileOptions(settings.update.gross_errors,
                                       [parse_exclusion(e) for e in settings.update.exclude]),
            margins=MarginOptions(settings.margins.band_hz, settings.margins.required_ratio))
    except UpdateError as exc:
        return None, f"model not updated: {exc}"
    return result, ""


def _verdict(identification: Identification, update: UpdateResult | None, note: str,
             margins: list[dict[str, Any]]) -> str:
    found = f"{len(identification.modes)} modes identified"
    missing = f", {len(identification.not_observed)} model modes not observed" \
        if identification.not_observed else ""
    clear = all(m["clear"] for m in margins)
    band = "clear of resonance" if clear else "NOT clear of resonance"
    if update is None:
        return f"{found}{missing}. {note}. With the nominal model the operating band is {band}."
    return f"{found}{missing}. {update.verdict}"


def results_document(settings: PipelineSettings, logs: Sequence[Path],
                     recordings: Sequence[Recording], setup: TestSetup, model: Model,
                     identification: Identification, update: UpdateResult | None,
                     note: str, frfs: list[dict[str, Any]]) -> dict[str, Any]:
    """The results.json document of one test (``model``: the starting model)."""
    ident = identification_document(identification)
    before, margins = model_summary(model, settings)
    after = None
    if update is not None:
        after, margins = model_summary(update.model, settings)
    update_doc = None if update is None else update_document(update)
    doc = {
        "pipeline": {"name": settings.pipeline.name, "file": str(settings.path),
                     "hopperid_version": hopperid_version(),
                     "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")},
        "inputs": {"logs": [{"path": str(p), "sha256": file_sha256(p), "streams": stream_summary(r),
                             "read": {"complete": r.reads[0].complete if r.reads else True,
                                      "messages_read": sum(x.messages_read for x in r.reads)}}
                            for p, r in zip(logs, recordings)],
                   "setup": str(setup.path), "model": model.source},
        "identify": {k: ident[k] for k in ("method", "band_hz", "tests")},
        "modes": with_updated_model(ident["modes"], update_doc), "not_observed": ident["not_observed"],
        "not_resolved": ident["not_resolved"], "update": update_doc,
        "update_note": note,
        "model_modes": {"before": before, "after": after},
        "margins": margins, "frfs": frfs,
        "warnings": ident["warnings"],
    }
    doc["verdict"] = _verdict(identification, update, note, margins)
    return jsonable(doc)


def process_test(settings: PipelineSettings, logs: list[Path]) -> TestResult:
    """Run ingest, FRF, identification and update on the logs of one test.

    Parameters
    ----------
    settings : PipelineSettings
    logs : list of Path
        The test's logs (e.g. a sweep and a hammer log); each is identified on its own and
        the modes are merged.

    Returns
    -------
    TestResult
    """
    setup = load_setup(settings.pipeline.setup)
    model = read_model(settings.pipeline.model or setup.model)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        recordings = [read_log_cached(p) for p in logs]
        lo, hi = settings.identify.orders
        identification = identify_recordings(
            recordings, setup, model, method=settings.identify.method,
            band_hz=settings.frf.band_hz, orders=range(lo, hi + 1),
            time_base=settings.ingest.time_base)
        update, note = run_update(identification, model, settings)
    final = update.model if update is not None and update.converged else None
    arrays, frfs = frf_arrays(identification, model, final)
    arrays.update(stabilization_arrays(identification))
    document = results_document(settings, logs, recordings, setup, model, identification,
                                update, note, frfs)
    if settings.design is not None:
        from hopperid.pipeline.design_step import design_document

        document["design"] = design_document(settings, final or model, document["update"])
    from hopperid.review.run_inputs import review_inputs

    review = review_inputs(settings.pipeline.name, settings.path, setup, recordings, identification, model, update, arrays,
                           frfs)
    if document.get("design"):
        from hopperid.pipeline.design_step import with_design_notes

        review = with_design_notes(review, document)
    toml = ""
    if final is not None:
        import tomli_w

        toml = tomli_w.dumps(model_to_dict(final))
    notes = tuple(dict.fromkeys([*document["warnings"], *(str(w.message) for w in caught)]))
    return TestResult(document, arrays, toml, review, notes)
