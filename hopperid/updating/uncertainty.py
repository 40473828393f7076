"""Standard deviations and correlations of the updated parameters.

In ``theta = ln p`` the posterior precision is ``J^T J / s^2 + P`` with ``J`` the Jacobian
of the noise-normalised FRF residuals, ``s^2`` their variance at the fit and ``P`` the
precision of the Gaussian priors and the Tikhonov term (a Laplace approximation; without
priors it is the classic ``cov = s^2 (J^T J)^-1``). The inverse is taken in the determined
subspace (eigenvalues above ``rtol^2`` of the largest): a parameter with a component in
the undetermined subspace gets an infinite standard deviation. ``std_p = p std_theta`` to
first order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Uncertainty:
    """Parameter uncertainty at the fit.

    Attributes
    ----------
    std : ndarray, shape (n_p,)
        Standard deviations [SI unit of each parameter]; ``inf`` if undetermined.
    relative_std : ndarray, shape (n_p,)
        Of ``ln p`` (a fraction).
    correlation : ndarray, shape (n_p, n_p)
        ``nan`` in rows and columns of undetermined parameters.
    covariance_log : ndarray, shape (n_p, n_p)
        Of ``ln p`` in the determined subspace.
    method : {"least-squares", "laplace"}
    """

    std: np.ndarray
    relative_std: np.ndarray
    correlation: np.ndarray
    covariance_log: np.ndarray
    method: str


def parameter_uncertainty(theta: np.ndarray, frf_jacobian: np.ndarray,
                          residual_variance: float, prior_jacobian: np.ndarray | None = None,
                          rtol: float = 1e-7) -> Uncertainty:
    """Covariance of the fitted parameters (module docstring).

    Parameters
    ----------
    theta : ndarray, shape (n_p,)
        Fitted ``ln p``.
    frf_jacobian : ndarray, shape (m, n_p)
    residual_variance : float
        ``s^2``.
    prior_jacobian : ndarray, shape (m_prior, n_p), optional
        Rows of the prior and Tikhonov residuals.
    rtol : float
        Relative singular value below which a direction is undetermined.
    """
    j = np.asarray(frf_jacobian, float)
    s2 = max(float(residual_variance), np.finfo(float).tiny)
    precision = j.T @ j / s2
    laplace = prior_jacobian is not None and len(prior_jacobian) > 0
    if laplace:
        precision = precision + prior_jacobian.T @ prior_jacobian
    evals, evecs = np.linalg.eigh(precision)
    keep = evals > (rtol ** 2) * max(evals.max(), np.finfo(float).tiny)
    cov = (evecs[:, keep] / evals[keep]) @ evecs[:, keep].T
    rel = np.sqrt(np.clip(np.diag(cov), 0, None))
    rel[np.linalg.norm(evecs[:, ~keep], axis=1) > 1e-6] = np.inf
    finite = np.isfinite(rel) & (rel > 0)
    corr = np.full(cov.shape, np.nan)
    corr[np.ix_(finite, finite)] = cov[np.ix_(finite, finite)] / np.outer(rel[finite],
                                                                           rel[finite])
    return Uncertainty(np.exp(theta) * rel, rel, corr, cov,
                       "laplace" if laplace else "least-squares")
