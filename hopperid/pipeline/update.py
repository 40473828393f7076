"""Identified tests -> an updated model: each test's FRF, references and sensor model
become one :class:`~hopperid.updating.FrfTest`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.errors import UpdateError
from hopperid.model import Model
from hopperid.pipeline.identify import Identification
from hopperid.updating.problem import FrfTest, frf_test_from_estimate
from hopperid.updating.update import UpdateResult, update_model


def frf_tests(identification: Identification) -> list[FrfTest]:
    """One FrfTest per identified test, named ``<log stem>:<references>``.

    Hammer FRFs taken with an exponential window are left out (the window changes the
    structure's apparent damping), with a clear error if nothing is left.
    """
    tests, skipped = [], []
    for t in identification.tests:
        tau = t.frf.exponential_window_tau_s
        name = f"{t.measurement.sources[0]}:{'+'.join(t.measurement.input_names)}"
        if tau is not None and np.isfinite(tau):
            skipped.append(name)
            continue
        tests.append(frf_test_from_estimate(name, t.frf, t.measurement.input_vectors,
                                            t.measurement.sensors))
    if not tests:
        raise UpdateError(f"no test to update on: {', '.join(skipped)} used an exponential "
                          "window; record impacts far enough apart for the response to decay")
    return tests


def update_from_identification(identification: Identification, model: Model,
                               free: Sequence, *, band_hz: tuple[float, float] | None = None,
                               operating_band_hz: tuple[float, float] | None = None,
                               required_margin: float = 0.15, regularization: float = 0.0,
                               **options) -> UpdateResult:
    """Update ``model``'s free parameters to the FRFs of the identified tests.

    Raises
    ------
    UpdateError
        The band holds no data of any test, or no test can be used.
    """
    tests = frf_tests(identification)
    band = identification.band_hz if band_hz is None else tuple(band_hz)
    lo = min(t.frequency_hz.min() for t in tests)
    hi = max(t.frequency_hz.max() for t in tests)
    if band[1] <= lo or band[0] >= hi:
        raise UpdateError(f"band {band[0]:g}-{band[1]:g} Hz is outside the data "
                          f"({lo:g}-{hi:g} Hz)")
    kwargs = dict(options)
    if operating_band_hz is not None:
        kwargs["operating_band_hz"] = tuple(operating_band_hz)
    logs = [s for t in identification.tests for s in t.measurement.sources]
    return update_model(model, tests, free, band, regularization=regularization,
                        required_margin=required_margin, logs=logs, **kwargs)
