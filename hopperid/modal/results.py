"""Result types of the modal identification stage.

All results are frozen dataclasses holding arrays; they follow ``docs/conventions.md``:
poles ``lambda = -zeta*omega + 1j*omega*sqrt(1 - zeta**2)`` [rad/s], natural frequency
``|lambda| / 2 pi`` [Hz], damping ratio ``-Re(lambda) / |lambda|``, shapes at the
outputs of ``H[output, input, frequency]``, participation at its inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# the one pole <-> modal-parameter conversion, in the model (re-exported: public names here)
from hopperid.model.poles import (  # noqa: F401
    modal_std,
    pole_damping_ratio,
    pole_frequency_hz,
    pole_from_modal,
)


@dataclass(frozen=True, eq=False)
class StabilizationOrder:
    """The poles of one model order and their stability flags against the order before.

    Attributes
    ----------
    order : int
        Model order (pLSCF polynomial order, or ERA state dimension).
    poles_rad_s : ndarray, shape (n_poles,)
        Poles with positive imaginary part [rad/s], sorted by frequency.
    frequency_hz, damping_ratio : ndarray, shape (n_poles,)
        Natural frequency [Hz] and damping ratio [-] of each pole.
    participation : ndarray, shape (n_inputs, n_poles)
        Participation vector of each pole (complex, at the inputs).
    stable_frequency, stable_damping, stable_vector : ndarray of bool, shape (n_poles,)
        Whether the nearest pole of the previous order lies within the frequency, damping
        and participation-MAC tolerances (False for every pole of the first order).
    """

    order: int
    poles_rad_s: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    participation: np.ndarray
    stable_frequency: np.ndarray
    stable_damping: np.ndarray
    stable_vector: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """Poles stable in frequency, damping and vector [bool]."""
        return self.stable_frequency & self.stable_damping & self.stable_vector


@dataclass(frozen=True, eq=False)
class StabilizationDiagram:
    """Poles per model order with stability flags.

    Attributes
    ----------
    orders : tuple of StabilizationOrder
        One entry per model order, ascending.
    band_hz : tuple of float
        The frequency band ``(low, high)`` [Hz] the poles were estimated on.
    frequency_tol, damping_tol, mac_tol : float
        Stability tolerances: relative frequency change [-], relative damping change [-],
        and ``1 - MAC`` of the participation vectors [-].
    method : str
        The estimator that produced the poles ("plscf" or "era").
    """

    orders: tuple[StabilizationOrder, ...]
    band_hz: tuple[float, float]
    frequency_tol: float
    damping_tol: float
    mac_tol: float
    method: str

    def flattened(self) -> dict[str, np.ndarray]:
        """All poles of all orders as flat arrays (keys: order, pole, frequency_hz,
        damping_ratio, stable, participation[n_inputs, n])."""
        parts = [o for o in self.orders if o.poles_rad_s.size]
        if not parts:
            empty = np.zeros(0)
            return {"order": empty.astype(int), "pole": empty.astype(complex),
                    "frequency_hz": empty, "damping_ratio": empty,
                    "stable": empty.astype(bool), "participation": np.zeros((0, 0), complex)}
        return {
            "order": np.concatenate([np.full(o.poles_rad_s.size, o.order) for o in parts]),
            "pole": np.concatenate([o.poles_rad_s for o in parts]),
            "frequency_hz": np.concatenate([o.frequency_hz for o in parts]),
            "damping_ratio": np.concatenate([o.damping_ratio for o in parts]),
            "stable": np.concatenate([o.stable for o in parts]),
            "participation": np.concatenate([o.participation for o in parts], axis=1),
        }


@dataclass(frozen=True, eq=False)
class ModeEstimate:
    """One identified mode.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency ``|lambda| / 2 pi`` [Hz].
    damping_ratio : float
        Damping ratio [-].
    frequency_std_hz, damping_ratio_std : float
        Standard deviation over the cluster of stable poles (the spread over model orders)
        [Hz], [-]; NaN when the mode was not found by clustering.
    bootstrap_frequency_std_hz, bootstrap_damping_ratio_std : float
        Standard deviation over a parametric bootstrap of the FRF noise [Hz], [-];
        NaN when no bootstrap was run.
    fit_frequency_std_hz, fit_damping_ratio_std : float
        Linearised standard deviation of the refined estimate (from the weighted
        least-squares refinement) [Hz], [-]; NaN when the poles were not refined.
    mpc : float
        Modal phase collinearity of the shape [-] (1 for a real mode).
    mpd : float
        Mean phase deviation of the shape [deg] (0 for a real mode).
    shape : ndarray, shape (n_outputs,)
        Complex mode shape at the outputs, unit-normalised, largest component real positive.
    participation : ndarray, shape (n_inputs,)
        Complex modal participation at the inputs (residue ``= shape * participation``).
    method : str
        Estimator ("plscf", "plscf+ml", "era", "peak", "circle").
    n_stable : int
        Number of stable poles in the mode's cluster (1 for single-estimate methods).
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_ratio_std: float
    mpc: float
    mpd: float
    shape: np.ndarray
    participation: np.ndarray
    method: str
    n_stable: int
    bootstrap_frequency_std_hz: float = float("nan")
    bootstrap_damping_ratio_std: float = float("nan")
    fit_frequency_std_hz: float = float("nan")
    fit_damping_ratio_std: float = float("nan")

    @property
    def pole_rad_s(self) -> complex:
        """The pole [rad/s] of this mode."""
        return complex(pole_from_modal(self.frequency_hz, self.damping_ratio))


@dataclass(frozen=True)
class RejectedCandidate:
    """A candidate pole that was not reported as a mode, and why."""

    frequency_hz: float
    damping_ratio: float
    n_stable: int
    reason: str


@dataclass(frozen=True, eq=False)
class ModalResult:
    """The outcome of one identification run.

    Attributes
    ----------
    modes : tuple of ModeEstimate
        Physical modes, ascending frequency.
    diagram : StabilizationDiagram or None
        The stabilization diagram (None for peak picking, which has no model orders).
    rejected : tuple of RejectedCandidate
        Candidates that were dropped, each with the reason.
    settings : dict
        The settings used (method name, band, orders, tolerances, ...).
    """

    modes: tuple[ModeEstimate, ...]
    diagram: StabilizationDiagram | None
    rejected: tuple[RejectedCandidate, ...]
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies of the modes [Hz]."""
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def damping_ratio(self) -> np.ndarray:
        """Damping ratios of the modes [-]."""
        return np.array([m.damping_ratio for m in self.modes])

    @property
    def shapes(self) -> np.ndarray:
        """Mode shapes ``shapes[output, mode]`` (complex)."""
        if not self.modes:
            return np.zeros((0, 0), dtype=complex)
        return np.stack([m.shape for m in self.modes], axis=1)
