"""Small frozen settings of the identification entry points (beside
:class:`~hopperid.modal.modes.ModeFilters`): the stabilization tolerances, the choice of
poles, the bootstrap and ERA's Hankel matrix size."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StabilityTolerances:
    """When a pole counts as stable against the nearest pole of the previous order.

    Attributes
    ----------
    frequency : float
        Largest relative frequency change [-].
    damping : float
        Largest relative damping-ratio change [-].
    mac : float
        Largest ``1 - MAC`` of the participation vectors [-].
    """

    frequency: float = 0.005
    damping: float = 0.05
    mac: float = 0.02


@dataclass(frozen=True)
class PoleChoice:
    """How poles are chosen from the stabilization diagram (see
    :func:`hopperid.modal.select_poles`).

    Attributes
    ----------
    near_hz : tuple of float, optional
        Manual override: the modes nearest these frequencies [Hz].
    min_stable : int, optional
        Smallest cluster of stable poles reported (None: the selection's default).
    """

    near_hz: tuple[float, ...] | None = None
    min_stable: int | None = None


@dataclass(frozen=True)
class Bootstrap:
    """Parametric bootstrap over the FRF noise.

    Attributes
    ----------
    replicates : int
        Number of replicates (0 or 1: no bootstrap).
    seed : int
        Seed of the noise replicates.
    """

    replicates: int = 0
    seed: int = 0


@dataclass(frozen=True)
class HankelSize:
    """Block rows and columns of ERA's Hankel matrix (None: ``max(2 r / n, 40)``)."""

    rows: int | None = None
    cols: int | None = None
