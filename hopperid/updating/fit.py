"""Weighted nonlinear least squares of the update (bounded Levenberg-Marquardt).

The solver works on ``theta = ln p`` (and any nuisance terms) within the log bounds, with
the analytic Jacobian of :mod:`hopperid.updating.problem`; residual and Jacobian are
computed together once per trial point. It solves the small normal equations, not the
tall Jacobian (an SVD of ``m x n`` with ``m`` ~ 10^5 per step was most of the time). Every evaluation is recorded
(parameters and cost) for the iteration timeline; an evaluation is *accepted* when it
lowers the best cost so far, i.e. the solver's iterates.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from hopperid.updating.free import log_bounds
from hopperid.updating.normal import normal_equations, with_priors
from hopperid.updating.nuisance import calibration_bounds
from hopperid.updating.problem import UpdateProblem, frf_residuals, prior_residuals, residuals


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
        Solver status (0: evaluations exhausted; 1 gradient, 2 cost or step, 3 no
        descent step).
    message : str
    n_evaluations : int
    frf_jacobian : ndarray, shape (m_frf, n_p) or None
        Jacobian of the FRF residuals at ``theta`` (None when the fit was asked not to
        return it).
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
    frf_jacobian: np.ndarray | None
    prior_jacobian: np.ndarray
    residual_variance: float
    n_residuals: int


class _Cached:
    """Residuals (and, at accepted points, the normal equations) with the history.

    The normal equations at an evaluated point take its predictions (one batched inverse
    per test) from :func:`~hopperid.updating.problem.predictions`, which keeps the last
    few; those of the last point they were formed at (the solver's iterate) are kept in
    ``frf`` for the fit's end."""

    def __init__(self, problem: UpdateProblem) -> None:
        self.problem = problem
        self.history: list[Iterate] = []
        self.best = np.inf
        self.frf: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def residuals(self, theta: np.ndarray) -> np.ndarray:
        """Every residual at ``theta``, recorded in the history."""
        return self._record(theta, residuals(self.problem, theta, False)[0])

    def equations(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every residual, ``J^T J`` and ``J^T r`` at ``theta`` (not recorded); the FRF
        residuals and their ``J^T J`` kept in ``frf``."""
        r, a, g = normal_equations(self.problem, theta)
        self.frf = (np.array(theta, float), r, a)
        return with_priors(self.problem, theta, r, a, g)

    def normal(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every residual, ``J^T J`` and ``J^T r`` at ``theta``, recorded in the history."""
        r, a, g = self.equations(theta)
        return self._record(theta, r), a, g

    def frf_at(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The FRF residuals and their ``J^T J`` at ``theta`` (the solver's, at its iterate)."""
        if self.frf is None or not np.array_equal(self.frf[0], theta):
            self.equations(theta)
        return self.frf[1], self.frf[2]

    def _record(self, theta: np.ndarray, r: np.ndarray) -> np.ndarray:
        cost = 0.5 * float(r @ r) if np.all(np.isfinite(r)) else np.inf
        accepted = cost < self.best
        self.best = min(self.best, cost)
        values = MappingProxyType({n: float(v) for n, v in zip(self.problem.names,
                                                             np.exp(theta))})
        self.history.append(Iterate(len(self.history), cost, values, accepted))
        return r


def theta_bounds(problem: UpdateProblem) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of ``theta``: the parameters' log bounds, and each measurement error within
    its calibration (:func:`hopperid.updating.nuisance.calibration_bounds`)."""
    lo, hi = log_bounds(problem.free)
    if problem.nuisance is None:
        return lo, hi
    reach = calibration_bounds(problem.nuisance)
    return np.concatenate([lo, -reach]), np.concatenate([hi, reach])


def _levenberg_marquardt(cached: _Cached, theta0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                         max_evaluations: int, tolerance: float) -> tuple[np.ndarray, int, str]:
    """Bounded Levenberg-Marquardt on the normal equations (few columns, many rows: the
    ``n_theta x n_theta`` system replaces an SVD of the tall Jacobian, and is formed
    without it, :mod:`hopperid.updating.normal`)."""
    theta = np.clip(theta0, lo, hi)
    r, a, g = cached.normal(theta)
    cost, lam = 0.5 * float(r @ r), 1e-3
    for _ in range(max_evaluations - 1):
        scale = np.maximum(np.diag(a), 1e-300)
        if np.max(np.abs(g) / np.sqrt(scale)) <= tolerance * max(np.sqrt(2 * cost), 1.0):
            return theta, 1, "the gradient vanishes (gtol)"
        try:
            step = np.linalg.solve(a + lam * np.diag(scale), -g)
        except np.linalg.LinAlgError:
            lam *= 10.0
            continue
        trial = np.clip(theta + step, lo, hi)
        r_new = cached.residuals(trial)   # the normal equations only if accepted
        cost_new = 0.5 * float(r_new @ r_new) if np.all(np.isfinite(r_new)) else np.inf
        if cost_new < cost:
            _, a, g = cached.equations(trial)
            done = (cost - cost_new <= tolerance * cost
                    or np.max(np.abs(trial - theta)) <= tolerance * (1 + np.max(np.abs(theta))))
            theta, r, cost = trial, r_new, cost_new
            lam = max(lam / 3.0, 1e-12)
            if done:
                return theta, 2, "the cost no longer decreases (ftol/xtol)"
        else:
            lam *= 4.0
            if lam > 1e12:
                return theta, 3, "no step lowers the cost"
    return theta, 0, f"{max_evaluations} evaluations exhausted"


def fit(problem: UpdateProblem, max_evaluations: int = 100, tolerance: float = 1e-10,
        theta_start: np.ndarray | None = None, jacobian: bool = True) -> FitOutcome:
    """Minimise the weighted FRF (and prior) residuals over ``theta`` (``ln p`` and any
    nuisance terms) by bounded Levenberg-Marquardt.

    Parameters
    ----------
    problem : UpdateProblem
    max_evaluations : int
        Cap on residual evaluations.
    tolerance : float
        Relative decrease of the cost, step and scaled gradient below which it stops.
    theta_start : ndarray, optional
        Start other than the nominal ``theta`` (clipped into the bounds).
    jacobian : bool
        Return the FRF residuals' Jacobian at the fit (``frf_jacobian``; None if False:
        an intermediate fit that only needs ``theta``).
    """
    cached = _Cached(problem)
    theta0 = problem.theta0 if theta_start is None else np.asarray(theta_start, float)
    lo, hi = theta_bounds(problem)
    x, status, message = _levenberg_marquardt(cached, theta0, lo, hi, max_evaluations,
                                              tolerance)
    if jacobian:
        r, j = frf_residuals(problem, x)
        info = j.T @ j
    else:
        r, info = cached.frf_at(x)
        j = None
    rp, prior_rows = prior_residuals(problem, x)
    s = np.sqrt(np.clip(np.linalg.eigvalsh(info), 0, None))
    rank = int(np.sum(s > 1e-7 * s.max())) if s.size and s.max() > 0 else 0
    dof = max(len(r) - rank, 1)
    cost = 0.5 * float(r @ r + rp @ rp)
    return FitOutcome(x, cached.history[0].cost, cost, tuple(cached.history), status, message,
                      len(cached.history), j, prior_rows, float(r @ r) / dof, len(r))
