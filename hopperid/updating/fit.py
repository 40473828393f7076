"""Weighted nonlinear least squares of the update (``scipy.optimize.least_squares``).

The solver works on ``theta = ln p`` within the log bounds, with the analytic Jacobian of
:mod:`hopperid.updating.problem`; residual and Jacobian are computed together once per
trial point and cached for the solver's separate ``jac`` call. Every evaluation is recorded
(parameters and cost) for the iteration timeline; an evaluation is *accepted* when it
lowers the best cost so far, i.e. the solver's iterates.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import least_squares

from hopperid.updating.free import log_bounds
from hopperid.updating.problem import UpdateProblem, frf_residuals, residuals


@dataclass(frozen=True)
class Iterate:
    """One evaluation of the objective.

    Attributes
    ----------
    evaluation : int
        Count of the evaluation, from 0 (the starting point).
    cost : float
        ``0.5 sum r^2`` of every residual (FRFs, priors, regularization).
    parameters : Mapping of str to float
        Parameter values [SI].
    accepted : bool
        The evaluation lowered the best cost so far (a solver iterate).
    """

    evaluation: int
    cost: float
    parameters: Mapping[str, float]
    accepted: bool


@dataclass(frozen=True)
class FitOutcome:
    """What the solver returned.

    Attributes
    ----------
    theta : ndarray, shape (n_p,)
        Fitted ``ln p``.
    cost_initial, cost : float
        ``0.5 sum r^2`` at the start and at the end.
    history : tuple of Iterate
    status : int
        ``least_squares`` status (<= 0: failed or evaluations exhausted).
    message : str
    n_evaluations : int
    frf_jacobian : ndarray, shape (m_frf, n_p)
        Jacobian of the FRF residuals at ``theta``.
    prior_jacobian : ndarray, shape (m_prior, n_p)
    residual_variance : float
        ``s^2 = sum r_frf^2 / (m_frf - rank)``.
    n_residuals : int
        Number of FRF residuals (real and imaginary parts).
    """

    theta: np.ndarray
    cost_initial: float
    cost: float
    history: tuple[Iterate, ...]
    status: int
    message: str
    n_evaluations: int
    frf_jacobian: np.ndarray
    prior_jacobian: np.ndarray
    residual_variance: float
    n_residuals: int


class _Cached:
    """Residual and Jacobian computed together, the Jacobian kept for ``jac``."""

    def __init__(self, problem: UpdateProblem) -> None:
        self.problem = problem
        self.theta: np.ndarray | None = None
        self.jac: np.ndarray | None = None
        self.history: list[Iterate] = []
        self.best = np.inf

    def residuals(self, theta: np.ndarray) -> np.ndarray:
        r, j = residuals(self.problem, theta)
        self.theta, self.jac = theta.copy(), j
        cost = 0.5 * float(r @ r) if np.all(np.isfinite(r)) else np.inf
        accepted = cost < self.best
        self.best = min(self.best, cost)
        values = MappingProxyType({n: float(v) for n, v in zip(self.problem.names,
                                                             np.exp(theta))})
        self.history.append(Iterate(len(self.history), cost, values, accepted))
        return r

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        if self.theta is None or not np.array_equal(theta, self.theta):
            self.residuals(theta)
        return self.jac


def fit(problem: UpdateProblem, max_evaluations: int = 100, tolerance: float = 1e-10,
        theta_start: np.ndarray | None = None) -> FitOutcome:
    """Minimise the weighted FRF (and prior) residuals over ``theta = ln p``.

    Parameters
    ----------
    problem : UpdateProblem
    max_evaluations : int
        Cap on residual evaluations.
    tolerance : float
        ``ftol``, ``xtol`` and ``gtol`` of ``least_squares``.
    theta_start : ndarray, optional
        Start other than the nominal ``ln p`` (must lie inside the bounds).
    """
    cached = _Cached(problem)
    theta0 = problem.theta0 if theta_start is None else np.asarray(theta_start, float)
    lo, hi = log_bounds(problem.free)
    sol = least_squares(cached.residuals, theta0, jac=cached.jacobian, bounds=(lo, hi),
                        method="trf", x_scale=1.0, ftol=tolerance, xtol=tolerance,
                        gtol=tolerance, max_nfev=max_evaluations)
    r, j = frf_residuals(problem, sol.x)
    prior_rows = residuals(problem, sol.x)[1][len(r):]
    s = np.linalg.svd(j, compute_uv=False)
    rank = int(np.sum(s > 1e-7 * s[0])) if s.size and s[0] > 0 else 0
    dof = max(len(r) - rank, 1)
    return FitOutcome(sol.x, cached.history[0].cost, float(sol.cost), tuple(cached.history),
                      int(sol.status), str(sol.message), int(sol.nfev), j, prior_rows,
                      float(r @ r) / dof, len(r))
