"""Identified tests -> an updated model: each test's FRF, references and sensor model
become one :class:`~hopperid.updating.FrfTest`."""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from hopperid.errors import OptionError, UpdateError
from hopperid.forked import run_jobs
from hopperid.frf import FrfEstimate
from hopperid.ingest import TestSetup
from hopperid.ingest.logcache import read_log_cached
from hopperid.model import Model, assemble, build_basis
from hopperid.model.lagrange import Basis, LinearModel
from hopperid.measurement.frfs import stabilized_variance
from hopperid.experiment.checks import usable_band
from hopperid.experiment.identify import Identification, naming_the_log
from hopperid.measurement.measurement import Measurement, measurement_from_recording
from hopperid.updating.nuisance import Tolerance
from hopperid.updating.problem import FrfTest, frf_test_from_estimate
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.update import UpdateResult, update_model
from hopperid.settings import DEFAULT_BAND_HZ


def frf_tests(pairs: Sequence[tuple[Measurement, FrfEstimate]]) -> list[FrfTest]:
    """One FrfTest per (measurement, FRF estimate), named ``<log>:<references>``.

    Weighted by :func:`~hopperid.measurement.frfs.stabilized_variance`. A hammer FRF taken
    under an exponential window is predicted at ``s = 1/tau + i omega``, where the window
    puts it.
    """
    tests = [frf_test_from_estimate(f"{m.sources[0]}:{'+'.join(m.input_names)}", estimate,
                                    m.input_vectors, m.sensors, stabilized_variance(estimate),
                                    m.channel_names)
             for m, estimate in pairs]
    if not tests:
        raise UpdateError("no test to update on")
    return tests


def tolerances(setup: TestSetup) -> dict[str, Tolerance]:
    """The setup's declared sensor tolerances: priors of the update's gains and delays."""
    return {s.name: Tolerance(s.sensitivity_tolerance, s.delay_tolerance_s) for s in setup.sensors}


def update_from_measurements(pairs: Sequence[tuple[Measurement, FrfEstimate]], model: Model,
                             free: Sequence, *, band_hz: tuple[float, float],
                             fit: FitOptions = FitOptions(),
                             reconcile: ReconcileOptions = ReconcileOptions(),
                             margins: MarginOptions = MarginOptions(),
                             tolerances: Mapping[str, Tolerance] | bool | None = True
                             ) -> UpdateResult:
    """Update ``model``'s free parameters to the FRFs of measured tests.

    Unlike :func:`hopperid.updating.update_from_frfs` (FRF estimates as they are), each test
    comes with its :class:`~hopperid.measurement.Measurement` (names, inputs, sensor maps),
    is weighted by its smoothed variance (:func:`frf_tests`) and the sensors' declared
    tolerances are priors by default.

    Parameters
    ----------
    pairs : sequence of (Measurement, FrfEstimate)
        Each test's measurement and FRF estimate.
    model : Model
        The model to update (not modified).
    free : sequence of str or mapping
        Free parameters; see :func:`hopperid.updating.update_model`.
    band_hz : (float, float)
        Update band [Hz] (replaces ``fit.band_hz``).
    fit, reconcile, margins
        :class:`~hopperid.updating.FitOptions`, :class:`~hopperid.updating.ReconcileOptions`,
        :class:`~hopperid.updating.MarginOptions`.
    tolerances : mapping of sensor name to Tolerance, True or None
        Priors of the channel gains and sensor delays (True: the defaults; None: the
        channels are exact).

    Raises
    ------
    UpdateError
        The band holds no data of any test, or no test can be used.
    """
    check_exclusions(reconcile, [n for m, _ in pairs for n in m.channel_names])
    tests = frf_tests(pairs)
    band = tuple(band_hz)
    lo = min(t.frequency_hz.min() for t in tests)
    hi = max(t.frequency_hz.max() for t in tests)
    if band[1] <= lo or band[0] >= hi:
        raise UpdateError(f"band {band[0]:g}-{band[1]:g} Hz is outside the data "
                          f"({lo:g}-{hi:g} Hz)")
    logs = [s for m, _ in pairs for s in m.sources]
    return update_model(model, tests, free, replace(fit, band_hz=band), reconcile, margins,
                        tolerances=tolerances, logs=logs)


def check_exclusions(reconcile: ReconcileOptions, channels: Sequence[str]) -> None:
    """Refuse a user exclusion of a channel no test has (``--exclude S3.Z`` was reported
    as applied while nothing was left out).

    Raises
    ------
    OptionError
        Naming the exclusion and the channels there are.
    """
    known = list(dict.fromkeys(channels))
    for e in reconcile.exclusions:
        if e.channel not in known:
            close = [c for c in known if c.lower() == e.channel.lower()]
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise OptionError(f"exclude {e.channel!r}: no test has that channel{hint}; the "
                              f"channels are {', '.join(known)}")


def update_from_logs(logs: Sequence[str | Path], setup: TestSetup, model: Model,
                     free: Sequence, *, band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                     time_base: str = "interpolate", excitation: str = "auto", workers: int = 1,
                     **options) -> UpdateResult:
    """Read the logs, estimate each test's FRF and update the model (no modal step).

    Parameters
    ----------
    logs : sequence of str or Path
        Log files, one test each.
    setup : TestSetup
        Topics, sensors (with their tolerances, the default priors) and excitations.
    model : Model
        The model to update (not modified).
    free : sequence of str or mapping
        Free parameters; see :func:`hopperid.updating.update_model`.
    band_hz : (float, float)
        Update band [Hz].
    time_base : {"interpolate", "strict"}
        Streams off one time base: put on one grid (band-limited, recorded) or refused.
    excitation : str
        ``"auto"`` or one of ``EXCITATIONS``.
    workers : int
        Logs read and their FRFs estimated at once, in forked processes
        (:func:`hopperid.forked.run_jobs`; the same result, warnings re-issued in log
        order). 1: one after the other, in this process.
    **options
        Passed to :func:`update_from_measurements` (``fit``, ``reconcile``, ``margins``;
        ``tolerances``, by default the setup's).
    """
    basis = build_basis(model)
    lm = assemble(model, basis)
    pairs = run_jobs([functools.partial(_measured_frf, log, setup, model, basis, lm, band_hz,
                                        time_base, excitation) for log in logs], workers=workers)
    options.setdefault("tolerances", tolerances(setup))
    return update_from_measurements(pairs, model, free, band_hz=band_hz, **options)


def _measured_frf(log: str | Path, setup: TestSetup, model: Model, basis: Basis, lm: LinearModel,
                  band_hz: tuple[float, float], time_base: str, excitation: str
                  ) -> tuple[Measurement, FrfEstimate]:
    """One log read (through the decoded-log cache), its measurement and screened FRF."""
    from hopperid.experiment.quality import screened_frf

    with naming_the_log([str(log)]):
        m = measurement_from_recording(read_log_cached(log), setup, model, basis.chain, time_base)
        estimate = screened_frf(m, lm, usable_band(m, band_hz), excitation)[1]
        refuse_scale_error(m, estimate, lm)
        return m, estimate


#: Measured / model FRF level beyond this factor (either way) is refused by the update: the
#: fit would absorb a unit error into stiffnesses and gains (a force in kN labelled N gave
#: support.c_z = 51 000 +- 1000 N/m, true 84 000, and a written model).
REFUSED_SCALE_FACTOR = 3.0


def refuse_scale_error(m: Measurement, estimate: FrfEstimate, lm: LinearModel) -> None:
    """Raise :class:`UpdateError` when the test's FRF level is ``REFUSED_SCALE_FACTOR``
    times the model's or more, either way (:func:`~hopperid.experiment.quality.frf_level_ratio`)."""
    from hopperid.experiment.quality import frf_level_ratio

    ratio = frf_level_ratio(m, estimate, lm)
    if np.isfinite(ratio) and not 1 / REFUSED_SCALE_FACTOR <= ratio <= REFUSED_SCALE_FACTOR:
        raise UpdateError(f"the measured FRFs are {ratio:.3g} x the model's: a unit error of "
                          "the force (kN logged as N?) or of the model's masses; the update "
                          "would absorb it into the parameters: fix the unit first")


def update_from_identification(identification: Identification, model: Model,
                               free: Sequence, *, band_hz: tuple[float, float] | None = None,
                               **options) -> UpdateResult:
    """Update ``model`` to the FRFs of identified tests (see :func:`update_from_measurements`).

    Parameters
    ----------
    identification : Identification
        From :func:`hopperid.experiment.identify_logs`: its tests' measurements and FRFs
        are the data, its modes the ones the result's margins report.
    model : Model
        The model to update (not modified).
    free : sequence of str or mapping
        Free parameter names (``"support.c_x"``), or name -> bounds; see
        :func:`hopperid.updating.update_model`.
    band_hz : (float, float), optional
        Update band [Hz]; default the identification's band.
    **options
        Passed to :func:`update_from_measurements` (``fit``, ``reconcile``, ``margins``,
        ``tolerances``).

    Returns
    -------
    UpdateResult
        Updated parameters with std, margins, the modes no model mode pairs with.
    """
    pairs = [(t.measurement, t.frf) for t in identification.tests]
    band = identification.band_hz if band_hz is None else tuple(band_hz)
    result = update_from_measurements(pairs, model, free, band_hz=band, **options)
    return with_unpaired_modes(result, identification.modes)


def with_unpaired_modes(result: UpdateResult, modes, share: float = 0.03) -> UpdateResult:
    """Each automatic exclusion with the identified modes that pair with no model mode
    within ``share`` of its frequency ("an unpaired mode at 40.8 Hz was identified there")."""

    notes, exclusions = [], []
    for e in result.exclusions:
        near = [m.frequency_hz for m in modes if m.model_mode is None and np.isfinite(e.peak_hz)
                and abs(m.frequency_hz / e.peak_hz - 1) <= share]
        if near:
            text = f"an unpaired mode at {near[0]:.2f} Hz was identified there"
            e = replace(e, reason=f"{e.reason}; {text}")
            notes.append(f"{e.channel}: {text}.")
        exclusions.append(e)
    if not notes:
        return result
    extra = " " + " ".join(notes)
    return replace(result, exclusions=tuple(exclusions), misfit=result.misfit + extra,
                   verdict=result.verdict + extra)
