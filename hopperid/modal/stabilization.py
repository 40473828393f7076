"""Stabilization flags of poles across model orders (shared by pLSCF and ERA)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.modal.indicators import mac
from hopperid.modal.results import (StabilizationDiagram, StabilizationOrder,
                                    pole_damping_ratio, pole_frequency_hz)
from hopperid.modal.settings import StabilityTolerances


def _flags(f: np.ndarray, z: np.ndarray, L: np.ndarray, prev: StabilizationOrder | None,
           tols: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stability of each pole against the nearest-frequency pole of ``prev``."""
    n = f.size
    if prev is None or prev.frequency_hz.size == 0 or n == 0:
        false = np.zeros(n, dtype=bool)
        return false, false.copy(), false.copy()
    near = np.argmin(np.abs(f[:, None] - prev.frequency_hz[None, :]), axis=1)
    df = np.abs(f - prev.frequency_hz[near]) / f
    dz = np.abs(z - prev.damping_ratio[near]) / np.maximum(np.abs(z), 1e-12)
    macs = np.diagonal(mac(L, prev.participation[:, near]))     # column k against its match
    return df < tols[0], dz < tols[1], (1.0 - macs) < tols[2]


def build_diagram(per_order: Sequence[tuple[int, np.ndarray, np.ndarray]],
                  band_hz: tuple[float, float], *, tolerances: StabilityTolerances,
                  method: str) -> StabilizationDiagram:
    """Stabilization diagram from poles and participation vectors per order.

    Parameters
    ----------
    per_order : sequence of (order, poles_rad_s, participation[n_in, n_poles])
        Ascending orders.
    band_hz : (float, float)
        Band the poles were estimated on [Hz].
    tolerances : StabilityTolerances
        Relative frequency [-], relative damping [-] and ``1 - MAC`` [-] tolerances.
    method : str
        Estimator name recorded in the diagram.
    """
    tols = (tolerances.frequency, tolerances.damping, tolerances.mac)
    orders: list[StabilizationOrder] = []
    for order, poles, L in per_order:
        f = pole_frequency_hz(poles)
        z = pole_damping_ratio(poles)
        prev = orders[-1] if orders else None
        sf, sd, sv = _flags(f, z, L, prev, tols)
        orders.append(StabilizationOrder(int(order), poles, f, z, L, sf, sd, sv))
    return StabilizationDiagram(tuple(orders), (float(band_hz[0]), float(band_hz[1])),
                                *tols, method)
