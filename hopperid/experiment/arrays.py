"""The arrays of an identification that a run keeps beside its results document
(``arrays.npz``): each test's measured FRF with its coherence and variance, the model's FRFs
on the same lines (initial and updated), every test's stabilization diagram, and an
output-only test's response spectra."""

from __future__ import annotations

from typing import Any

import numpy as np

from hopperid.experiment.identify import Identification
from hopperid.experiment.operational import OperationalIdentification
from hopperid.model import Model, assemble, build_basis
from hopperid.model.sensors import specific_force_frf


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


#: Length of the Welch segments of the response spectra [s] (0.05 Hz lines: the machine's
#: lines stand out as peaks one line wide).
SPECTRUM_SEGMENT_S = 20.0
#: Unit of the response spectra (accelerations).
SPECTRUM_UNIT = "(m/s^2)^2/Hz"


def spectrum_arrays(identification: OperationalIdentification, band_hz: tuple[float, float]
                    ) -> tuple[dict[str, np.ndarray], list[dict[str, Any]]]:
    """Each test's response power spectra up to the band's upper edge, and their index.

    Returns
    -------
    arrays : dict
        ``spectrum.<k>.frequency_hz`` [Hz], ``spectrum.<k>.psd`` ``[channel, f]``
        [(m/s^2)^2/Hz], of the responses as recorded (lines included, means removed), and
        ``spectrum.<k>.level_db`` [dB] (:func:`spectrum_level_db`).
    index : list of dict
        ``{"key", "log", "channels", "unit"}`` per test.
    """
    from hopperid.frf.spectra import power_spectral_density

    arrays, index = {}, []
    for k, test in enumerate(identification.tests):
        m = test.measurement
        y = m.outputs - m.outputs.mean(axis=1, keepdims=True)
        segment = min(y.shape[1], int(round(SPECTRUM_SEGMENT_S * m.sample_rate_hz)))
        f, psd = power_spectral_density(y, m.sample_rate_hz, nperseg=segment)
        keep = f <= min(1.1 * band_hz[1], f[-1])
        arrays[f"spectrum.{k}.frequency_hz"] = np.asarray(f[keep])
        arrays[f"spectrum.{k}.psd"] = np.asarray(psd[:, keep])
        arrays[f"spectrum.{k}.level_db"] = spectrum_level_db(psd[:, keep])
        index.append({"key": str(k), "log": m.sources[0], "channels": list(m.channel_names),
                      "unit": SPECTRUM_UNIT})
    return arrays, index


def spectrum_level_db(psd: np.ndarray) -> np.ndarray:
    """The channels' spectra, each over its own median, averaged [dB re the median level]:
    every channel weighs alike, so that a line strong in one weak channel (the magnet's in
    the rod's) stands out as it does in that channel (the median: a line does not raise
    its channel's level).

    Parameters
    ----------
    psd : ndarray, shape (n_channels, n_f)
        Power spectral densities [any unit^2/Hz].

    Returns
    -------
    ndarray, shape (n_f,)
    """
    scale = np.maximum(np.median(psd, axis=1, keepdims=True), np.finfo(float).tiny)
    return 10.0 * np.log10(np.maximum((psd / scale).mean(axis=0), 1e-30))
