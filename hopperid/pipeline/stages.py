"""The stages of one test, as the pipeline runs them: ingest -> FRF -> identify -> update.

:func:`process_test` returns a :class:`~hopperid.pipeline.results.TestResult`: the results
document (schema in ``docs/pipeline-file.md``), the arrays behind the plots, the updated
model file and the review inputs. The review recording is written by the pipeline from
those inputs; no stage imports rerun.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any


from hopperid.errors import UpdateError
from hopperid.ingest import Recording, TestSetup, load_setup
from hopperid.ingest.logcache import read_log_cached
from hopperid.model import Model, assemble, modal_analysis, read_model
from hopperid.model.modes import margin_rows, mode_rows, summary_rows
from hopperid.experiment.identify import Identification, identification_document, \
    identify_recordings
from hopperid.experiment.operational import output_only_test
from hopperid.formatting import jsonable
from hopperid.pipeline.outcome import finished, provenance
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings
from hopperid.experiment.arrays import frf_arrays, stabilization_arrays
from hopperid.experiment.update import update_from_identification
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.reconcile import parse_exclusion
from hopperid.updating.update import UpdateResult, accepted_iterations, result_json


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
    before, margins = summary_rows(assemble(model), settings.margins.band_hz,
                                   settings.margins.required_ratio)
    after = None
    if update is not None:      # the update's own margins, of its linear model
        after = mode_rows(modal_analysis(assemble(update.model)))
        margins = margin_rows(update.margins)
    update_doc = None if update is None else update_document(update)
    doc = {
        **provenance(settings, logs, recordings, setup, model),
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
    with warnings.catch_warnings(record=True) as read:
        warnings.simplefilter("always")
        recordings = [read_log_cached(p) for p in logs]
    output_only, reason = output_only_test(recordings, setup, settings.identify.output_only,
                                           ask="identify.output_only = true")
    if output_only:
        from hopperid.pipeline.operational_step import process_operational

        return process_operational(settings, logs, recordings, setup, model,
                                   reason or "identify.output_only = true",
                                   tuple(str(w.message) for w in read))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        given = settings.identify.orders    # None: sized to each test's data
        identification = identify_recordings(
            recordings, setup, model, method=settings.identify.method,
            band_hz=settings.frf.band_hz,
            orders=None if given is None else range(given[0], given[1] + 1),
            time_base=settings.ingest.time_base)
        update, note = run_update(identification, model, settings)
    final = update.model if update is not None and update.converged else None
    arrays, frfs = frf_arrays(identification, model, final)  # the arrays.npz of the run
    arrays.update(stabilization_arrays(identification))
    document = results_document(settings, logs, recordings, setup, model, identification,
                                update, note, frfs)
    from hopperid.review.run_inputs import review_inputs

    review = review_inputs(settings.pipeline.name, settings.path, setup, recordings,
                           identification, model, update, arrays, frfs)
    return finished(settings, document, arrays, review, model, final,
                    [str(w.message) for w in (*read, *caught)])
