"""The options of an update, grouped (as :class:`hopperid.modal.ModeFilters` groups the
mode filters): how to fit, how to reconcile the measurement with the model, and which
resonance margins to judge. Each is a small frozen dataclass with the defaults of
:func:`hopperid.updating.update_model`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hopperid.errors import UpdateError
from hopperid.model.modes import PAPER_OPERATING_HZ

FAILURE_MODES = ("flag", "raise")


@dataclass(frozen=True)
class FitOptions:
    """How the free parameters are fitted.

    Attributes
    ----------
    band_hz : (float, float) or None
        Fitted band [Hz]; every line of every test when None.
    weighting : {"variance", "coherence"}
        Residual weights from the FRF variance, or from the coherence.
    regularization : float
        Tikhonov weight toward the nominal ``ln p`` [per unit log change], >= 0.
    max_evaluations : int
        Cap on model evaluations of each fit.
    on_failure : {"flag", "raise"}
        An error of the fit (non-finite values, no progress) returns a result with
        ``converged=False`` and the nominal model (and a warning), or raises
        :class:`~hopperid.errors.UpdateError`.
    """

    band_hz: tuple[float, float] | None = None
    weighting: str = "variance"
    regularization: float = 0.0
    max_evaluations: int = 100
    on_failure: str = "flag"

    def __post_init__(self) -> None:
        if self.on_failure not in FAILURE_MODES:
            raise UpdateError(f"on_failure={self.on_failure!r} must be 'flag' or 'raise'")
        if self.max_evaluations < 1:
            raise UpdateError(f"max_evaluations={self.max_evaluations} must be >= 1")


@dataclass(frozen=True)
class ReconcileOptions:
    """How measurement and model are reconciled (:mod:`hopperid.updating.reconcile`).

    Attributes
    ----------
    gross_errors : bool
        Detect gross errors (a channel and band that disagree far beyond the others) and
        leave them out.
    exclusions : sequence of Exclusion
        Channels and bands the user leaves out (always).
    diagnose : bool
        Refit the masses and inertias the model may lack
        (:mod:`hopperid.updating.diagnosis`): status ``"model-incomplete"`` when one is
        significant.
    flag_gain : float
        A channel whose estimated gain is off 1 by more than this fraction (and 3 of its
        tolerances) is flagged as likely miswired, mislabelled or damaged.
    max_residual_variance : float
        Above this noise-normalised residual variance ``s^2`` (1 for a perfect model) on
        the lines kept, the result is the *best reconciled* model (status
        ``"best-effort"``), with how far off it is and where.
    """

    gross_errors: bool = True
    exclusions: Sequence = ()
    diagnose: bool = True
    flag_gain: float = 0.1
    max_residual_variance: float = 4.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "exclusions", tuple(self.exclusions))


@dataclass(frozen=True)
class MarginOptions:
    """Which operating band the result's resonance margins judge.

    Attributes
    ----------
    operating_band_hz : (float, float)
        Band whose clearance of resonance is judged [Hz] (default 7.96 Hz, the paper's).
    required_margin : float
        Required separation of every mode from the band, as a fraction of the nearest band
        edge.
    """

    operating_band_hz: tuple[float, float] = (PAPER_OPERATING_HZ, PAPER_OPERATING_HZ)
    required_margin: float = 0.15

    def __post_init__(self) -> None:
        object.__setattr__(self, "operating_band_hz", tuple(map(float, self.operating_band_hz)))
