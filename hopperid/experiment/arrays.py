"""The arrays of an identification that a run keeps beside its results document
(``arrays.npz``): each test's measured FRF with its coherence and variance, the model's FRFs
on the same lines (initial and updated), and every test's stabilization diagram."""

from __future__ import annotations

from typing import Any

import numpy as np

from hopperid.experiment.identify import Identification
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
