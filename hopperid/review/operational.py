"""The review's inputs of an output-only test: those of any test (:mod:`.run_inputs`: the
signals, the stabilization diagram, the modes and their shapes) and its response spectra
with the harmonics apart (:class:`~hopperid.review.inputs.SpectraReview`), the modal fit
stated in the notes (it has no FRF to converge over)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hopperid.ingest import Recording, TestSetup
from hopperid.model import Model

if TYPE_CHECKING:
    from hopperid.review.inputs import ReviewInputs, SpectraReview


def spectra_review(arrays: dict[str, np.ndarray], document: dict[str, Any], key: str = "0"
                   ) -> SpectraReview:
    """The :class:`~hopperid.review.inputs.SpectraReview` of test ``key``'s spectrum arrays
    (``spectrum.<key>.*``) and the document's modes and harmonics."""
    from hopperid.review.inputs import SpectraReview

    info = next(s for s in document["spectra"] if s["key"] == key)
    lines = document.get("harmonics", [])
    return SpectraReview(arrays[f"spectrum.{key}.frequency_hz"], arrays[f"spectrum.{key}.level_db"],
                         tuple(info["channels"]),
                         np.array([m["frequency_hz"] for m in document.get("modes", [])]),
                         np.array([h["frequency_hz"] for h in lines]),
                         np.array([h.get("multiple") or 0 for h in lines], dtype=int),
                         tuple(str(h.get("evidence", "")) for h in lines))


def fit_notes(document: dict[str, Any]) -> list[str]:
    """The modal fit (or why there is none) as markdown lines for the overview."""
    update = document.get("update")
    if not update:
        return ["", f"Model not updated: {document.get('update_note', '')}"]
    lines = ["", f"### Model update: {update['method']}", "",
             "| parameter | initial | fitted | std | determined |", "|---|---|---|---|---|"]
    lines += [f"| {n} | {p['initial']:.5g} | {p['value']:.5g} | "
              f"{'-' if p['std'] is None else format(p['std'], '.2g')} | {'yes' if p['determined'] else 'no'} |"
              for n, p in update["parameters"].items()]
    return lines + [""] + [f"- not determined: {u}" for u in update.get("undetermined", [])]


def operational_review(name: str, source: str | Path, setup: TestSetup, recordings: Sequence[Recording],
                       identification: Any, model: Model, arrays: dict[str, np.ndarray],
                       document: dict[str, Any]) -> ReviewInputs:
    """The :class:`~hopperid.review.inputs.ReviewInputs` of an output-only test of the
    pipeline ``name`` (its file ``source``): ``identification`` an
    :class:`~hopperid.experiment.operational.OperationalIdentification`, ``document`` its
    results.json (spectra, harmonics, the modal fit)."""
    from hopperid.review.run_inputs import review_inputs

    review = review_inputs(name, source, setup, recordings, identification, model, None, arrays, [])
    spectra = spectra_review(arrays, document) if document.get("spectra") else None
    heard = ", ".join(f"{h['frequency_hz']:.3f} Hz" for h in document.get("harmonics", [])) or "none"
    notes = [review.notes, "", f"Output-only test (SSI-cov): harmonics (not modes) {heard}; "
             f"{document.get('mass_scale', '')}.", *fit_notes(document)]
    return dataclasses.replace(review, spectra=spectra, notes="\n".join(notes))
