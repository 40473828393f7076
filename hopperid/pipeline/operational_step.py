"""An output-only (operational) test of the pipeline: SSI-cov modes, the lines apart, and
the update through the modal fit.

:func:`hopperid.pipeline.stages.process_test` hands a test here when it is output-only
(``[identify] output_only = true``, or automatically when no log holds an excitation stream
of the setup). The modes come from
:func:`hopperid.experiment.operational.identify_operational_recordings` (SSI-cov with
FDD's second opinion, the machine's lines under ``harmonics``, never as modes); the model
is updated by :func:`hopperid.updating.modal_fit.fit_modes` (frequencies, damping ratios
and MAC; the mass scale undetermined), not by the FRF fit: an output-only test has no FRF.
The document has the FRF test's keys (schema in docs/pipeline-file.md) with ``frfs`` empty,
``harmonics`` and ``spectra`` added, and the arrays the response spectra behind the plots.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any


from hopperid.experiment.arrays import spectrum_arrays, stabilization_arrays
from hopperid.experiment.modes_update import fit_document_modes, fit_json
from hopperid.experiment.operational import (OperationalIdentification,
                                             identify_operational_recordings,
                                             operational_document)
from hopperid.formatting import jsonable
from hopperid.ingest import Recording, TestSetup
from hopperid.model import Model, assemble, set_parameters
from hopperid.model.modes import summary_rows
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings
from hopperid.pipeline.outcome import finished, provenance
from hopperid.updating.modal_fit import ModalFit

def unused_update_keys(settings: PipelineSettings) -> list[str]:
    """Warnings for the ``[update]`` keys of the FRF fit that the modal fit does not use."""
    u = settings.update
    used = [k for k, given in (("exclude", bool(u.exclude)),
                               ("regularization", u.regularization != 0.0)) if given]
    return [f"update.{k}: not used by the modal fit of an output-only test" for k in used]


def _verdict(ident: OperationalIdentification, fit: ModalFit | None, note: str,
             margins: list[dict[str, Any]]) -> str:
    found = (f"{len(ident.modes)} modes identified output-only, "
             f"{len(ident.harmonics)} lines of the running machine listed apart as harmonics")
    missing = f", {len(ident.not_observed)} model modes not observed" \
        if ident.not_observed else ""
    band = "clear of resonance" if all(m["clear"] for m in margins) else \
        "NOT clear of resonance"
    if fit is None:
        return f"{found}{missing}. {note}. With the nominal model the operating band is {band}."
    how = "converged" if fit.converged else "did not converge (the nominal model is kept)"
    which = "updated" if fit.converged else "nominal"
    return (f"{found}{missing}. The modal fit of {len(fit.names)} parameters to the "
            f"frequencies, damping and MAC {how}; the mass scale is not determined. With the "
            f"{which} model the operating band is {band}.")


def operational_results(settings: PipelineSettings, logs: Sequence[Path],
                        recordings: Sequence[Recording], setup: TestSetup, model: Model,
                        ident: OperationalIdentification, spectra: list[dict[str, Any]],
                        notes: Sequence[str]) -> tuple[dict[str, Any], Model | None]:
    """The results.json document of an output-only test and the updated model (None when
    not updated)."""
    doc = operational_document(ident)
    fit, note = fit_document_modes(doc, model, settings.update.free)
    final = set_parameters(model, dict(zip(fit.names, map(float, fit.values)))) \
        if fit is not None and fit.converged else None
    band, ratio = settings.margins.band_hz, settings.margins.required_ratio
    before, margins = summary_rows(assemble(model), band, ratio)
    after = None
    if final is not None:
        after, margins = summary_rows(assemble(final), band, ratio)
    document = {
        **provenance(settings, logs, recordings, setup, model),
        "identify": {k: doc[k] for k in ("method", "output_only", "band_hz", "operating_hz",
                                         "tests")},
        "modes": doc["modes"], "harmonics": doc["harmonics"],
        "not_observed": doc["not_observed"], "not_resolved": doc["not_resolved"],
        "mass_scale": doc["mass_scale"],
        "update": None if fit is None else fit_json(fit), "update_note": note,
        "model_modes": {"before": before, "after": after}, "margins": margins,
        "frfs": [], "spectra": spectra,
        "warnings": list(dict.fromkeys([*notes, *doc["warnings"]])),
    }
    document["verdict"] = _verdict(ident, fit, note, margins)
    return jsonable(document), final


def process_operational(settings: PipelineSettings, logs: list[Path],
                        recordings: Sequence[Recording], setup: TestSetup, model: Model,
                        reason: str, read_warnings: Sequence[str] = ()) -> TestResult:
    """Identify an output-only test, update the model by the modal fit, build its result.

    Parameters
    ----------
    settings : PipelineSettings
        ``frf.band_hz`` is the identification band, ``identify.operating_hz`` the known
        operating frequencies, ``update.free`` the fitted parameters.
    logs : list of Path
    recordings : sequence of Recording
        The logs, read.
    setup : TestSetup
    model : Model
        The starting model.
    reason : str
        Why the test is output-only (``identify.output_only_reason``).
    read_warnings : sequence of str
        The warnings of reading the logs.

    Returns
    -------
    TestResult
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ident = identify_operational_recordings(
            recordings, setup, model, band_hz=settings.frf.band_hz,
            operating_hz=settings.identify.operating_hz, time_base=settings.ingest.time_base)
    arrays, spectra = spectrum_arrays(ident, ident.band_hz)
    arrays.update(stabilization_arrays(ident))
    document, final = operational_results(settings, logs, recordings, setup, model, ident,
                                          spectra, unused_update_keys(settings))
    document["identify"]["output_only_reason"] = reason
    from hopperid.review.operational import operational_review

    review = operational_review(settings.pipeline.name, settings.path, setup, recordings,
                                ident, model, arrays, document)
    return finished(settings, document, arrays, review, model, final,
                    [*read_warnings, *(str(w.message) for w in caught)])
