"""``hopperid identify FILE.uff --output-only``: modes of measured time histories.

Universal files of time responses (dataset 58/58b, function type 1, units converted to SI
as for FRFs) are identified output-only: SSI-cov with the lines told apart
(:func:`hopperid.modal.ssi.identify_ssi_cov`), shapes at the files' node/directions.
Without a setup there is no model; with ``--setup`` each file node ``k`` is the setup's
k-th sensor and the shapes are paired with the model's modes by MAC
(:mod:`hopperid.experiment.uff_identify`).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.errors import LogFormatError
from hopperid.exchange.functions import TimeHistory, time_histories
from hopperid.exchange.read import UffFunction, read_uff
from hopperid.experiment.uff_identify import _pair, _SensorView, dof_sensors, uff_mode_documents
from hopperid.ingest import TestSetup
from hopperid.modal.ssi import OperationalResult, SsiSettings, identify_ssi_cov
from hopperid.model import Model, Modes, assemble, build_basis, modal_analysis


@dataclass(frozen=True, eq=False)
class UffOperational:
    """Output-only modes of universal-file time histories (and their model pairing).

    Attributes
    ----------
    files : tuple of str
    history : TimeHistory
        The channels read (SI).
    sample_rate_hz : float
    band_hz : (float, float)
    result : OperationalResult
        Modes (shapes at ``history.channels``) and harmonics.
    model_modes : Modes or None
    model_mode : tuple of (int or None)
    mac : tuple of float
    not_observed : tuple of dict
    notes : tuple of str
        Datasets skipped, channel labels repeated.
    """

    files: tuple[str, ...]
    history: TimeHistory
    sample_rate_hz: float
    band_hz: tuple[float, float]
    result: OperationalResult
    model_modes: Modes | None = None
    model_mode: tuple[int | None, ...] = ()
    mac: tuple[float, ...] = ()
    not_observed: tuple[dict, ...] = ()
    notes: tuple[str, ...] = ()


def read_time_functions(paths: Sequence[str | Path]) -> tuple[list[UffFunction], tuple[str, ...]]:
    """Every function of the files, and the notes of what was skipped."""
    functions, notes = [], []
    for p in paths:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            uff = read_uff(p)
        notes += [str(w.message) for w in caught]
        functions += uff.functions
    return functions, tuple(notes)


def uniform_history(functions: Sequence[UffFunction]) -> tuple[TimeHistory, float, tuple[str, ...]]:
    """The time responses on one evenly spaced axis, their rate [Hz] and notes.

    Raises
    ------
    LogFormatError
        No time response, axes that differ, or an uneven time axis (not resampled).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        history = time_histories(functions)
    dt = np.diff(history.time_s)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=0):
        raise LogFormatError(f"{functions[0].source}: the time axis is not evenly spaced "
                             f"(steps {dt.min():g}..{dt.max():g} s); not resampled")
    return history, float(1.0 / dt[0]), tuple(str(w.message) for w in caught)


#: (length, force, time) exponents of an acceleration.
ACCELERATION = (1, 0, -2)


def refuse_non_accelerations(functions: Sequence[UffFunction]) -> None:
    """Refuse time responses that are not accelerations: with a setup the channels are its
    accelerometers (node ``k`` = sensor ``k``), and a displacement, velocity or pressure
    would be paired with the model as one.

    Raises
    ------
    LogFormatError
        Naming the first such dataset, its channel and unit, and how many there are.
    """
    wrong = [fn for fn in functions if fn.kind == "time" and tuple(fn.dimension) != ACCELERATION]
    if wrong:
        fn = wrong[0]
        raise LogFormatError(f"{fn.source}: dataset {fn.index}: channel {fn.response.label} is "
                             f"in {fn.unit} (from {fn.unit_source!r}), not an acceleration "
                             f"({len(wrong)} such channel(s)): with --setup the channels are "
                             "the setup's accelerometers")


def identify_uff_operational(paths: Sequence[str | Path], *,
                             band_hz: tuple[float, float] | None = None,
                             operating_hz: Sequence[float] = (), setup: TestSetup | None = None,
                             model: Model | None = None,
                             settings: SsiSettings = SsiSettings()) -> UffOperational:
    """Identify output-only modes of the time histories in universal files.

    Parameters
    ----------
    paths : sequence of path
    band_hz : (float, float), optional
        [Hz]; default ``(1, 0.2 x sample rate)``.
    operating_hz : sequence of float
        Known operating frequencies [Hz] whose multiples are lines.
    setup : TestSetup, optional
        Node ``k`` is its k-th sensor, directions +-1/2/3 the hopper axes.
    model : Model, optional
        Needs ``setup`` (default the setup's model).
    settings : SsiSettings
    """
    functions, notes = read_time_functions(paths)
    if setup is not None:
        refuse_non_accelerations(functions)
    history, rate, more = uniform_history(functions)
    band = (1.0, 0.2 * rate) if band_hz is None else (float(band_hz[0]), float(band_hz[1]))
    y = np.asarray(history.values, dtype=float)
    result = identify_ssi_cov(y - y.mean(axis=1, keepdims=True), rate, band_hz=band,
                              settings=settings, operating_hz=operating_hz)
    files = tuple(str(p) for p in paths)
    found = UffOperational(files, history, rate, band, result, notes=notes + more)
    if setup is None:
        return found
    from hopperid.experiment.identify import coordinate_shapes

    basis = build_basis(model)
    model_modes = modal_analysis(assemble(model, basis))
    sensors = dof_sensors(history.channels, setup, model, basis.chain)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # unresolved coordinates are NaN, reported
        shapes = coordinate_shapes(result.modal, _SensorView(sensors, files),
                                   basis.chain.coordinates)
    paired, macs, not_observed = _pair(shapes, model_modes)
    return UffOperational(files, history, rate, band, result, model_modes, paired, macs,
                          not_observed, found.notes)


def uff_operational_document(found: UffOperational) -> dict:
    """The JSON document of ``hopperid identify FILE.uff --output-only --json``."""
    from hopperid.experiment.operational import harmonic_documents

    modal = found.result.modal
    return {"files": list(found.files), "method": "ssi-cov", "output_only": True,
            "band_hz": list(found.band_hz), "sample_rate_hz": found.sample_rate_hz,
            "samples": int(found.history.time_s.size),
            "channels": [d.label for d in found.history.channels],
            "units": list(found.history.units),
            "modes": uff_mode_documents(modal.modes, found.history.channels,
                                        found.model_modes, found.model_mode, found.mac),
            "harmonics": harmonic_documents(found.result.harmonics),
            "mass_scale": "undetermined: output-only shapes carry no force scale",
            "not_observed": list(found.not_observed),
            "rejected": [{"frequency_hz": r.frequency_hz, "reason": r.reason}
                         for r in modal.rejected if r.n_stable > 1],
            "notes": list(found.notes)}
