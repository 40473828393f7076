"""Standard deviations and correlations of the updated parameters.

In ``theta = ln p`` the posterior precision is ``J^T J / s^2 + P`` with ``J`` the Jacobian
of the noise-normalised FRF residuals, ``s^2`` their variance at the fit and ``P`` the
precision of the Gaussian priors and the Tikhonov term (a Laplace approximation; without
priors it is the classic ``cov = s^2 (J^T J)^-1``). The inverse is taken in the determined
subspace (eigenvalues above ``rtol^2`` of the largest): a parameter with a component in
the undetermined subspace gets an infinite standard deviation. ``std_p = p std_theta`` to
first order (:func:`parameter_uncertainty`).

The update reports :func:`sandwich_uncertainty` instead: a delete-one-block jackknife over
frequency blocks of each test, which holds what the noise variance alone misses —
correlation between neighbouring lines and channels, leakage and bias that show in the
residuals, the error of the variance estimate and the misfit. Its calibration is checked
against the virtual rig's truth in ``benchmarks/bench_coverage.py`` and
``tests/acceptance/test_coverage.py``.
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
    method : {"least-squares", "laplace", "sandwich"}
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


#: Width of the jackknife's frequency blocks [Hz]: wide enough to hold a mode's whole peak
#: and its neighbourhood (the half-power bandwidth of the hopper's modes is up to ~0.5 Hz,
#: and errors that shift or reshape a peak act on every line of it together), so that the
#: errors that move a parameter fall in one block; about 10 blocks per 2-45 Hz test.
CLUSTER_HZ = 4.0


def cluster_ids(problem, block_hz: float = CLUSTER_HZ) -> np.ndarray:
    """Cluster of each FRF residual row: its test and frequency block (every channel and
    reference of a block together, real and imaginary parts alike)."""
    ids, offset = [], 0
    for arrays in problem.tests:
        block = np.floor((arrays.frequency_hz - problem.band_hz[0]) / block_hz).astype(int)
        per_line = np.repeat(block, arrays.H.shape[1] * arrays.H.shape[2])
        ids.append(np.concatenate([per_line, per_line]) + offset)
        offset += int(block.max()) + 1
    return np.concatenate(ids)


def _cluster_terms(j: np.ndarray, r: np.ndarray, clusters: np.ndarray):
    """Per cluster: ``G_b = J_b^T J_b`` and ``g_b = J_b^T r_b``."""
    order = np.argsort(clusters, kind="stable")
    cuts = np.flatnonzero(np.diff(clusters[order])) + 1
    for rows in np.split(order, cuts):
        jb = j[rows]
        yield jb.T @ jb, jb.T @ r[rows]


def sandwich_uncertainty(theta: np.ndarray, frf_jacobian: np.ndarray, r: np.ndarray,
                         clusters: np.ndarray, n_structural: int,
                         prior_jacobian: np.ndarray | None = None,
                         rtol: float = 1e-7) -> Uncertainty:
    """Delete-one-cluster jackknife (CR3 sandwich) covariance of the structural parameters.

    ``cov = (G - 1) / G sum_b d_b d_b^T + A^-1 P A^-1`` with ``d_b = (A - G_b)^-1 g_b`` the
    one-step change of ``theta`` when cluster ``b`` is left out, ``A = J^T J + P``,
    ``G_b = J_b^T J_b``, ``g_b = J_b^T r_b`` and ``P`` the prior and Tikhonov precision.
    The clusters are frequency blocks of a test (:func:`cluster_ids`), so the covariance
    holds what the residuals show: correlation between neighbouring lines and channels
    (leakage, common force noise), a wrong noise variance and model misfit. Leaving the
    cluster out (not only weighting its residual) keeps a parameter that few lines
    determine from absorbing their error and hiding it. The nuisance parameters (columns
    after ``n_structural``) are profiled: the structural block is returned.
    """
    j = np.asarray(frf_jacobian, float)
    n_t = j.shape[1]
    pj = (np.zeros((0, n_t)) if prior_jacobian is None or len(prior_jacobian) == 0
          else np.asarray(prior_jacobian, float))
    prec = pj.T @ pj
    a = j.T @ j + prec
    evals, evecs = np.linalg.eigh(a)
    keep = evals > (rtol ** 2) * max(evals.max(), np.finfo(float).tiny)
    a_inv = (evecs[:, keep] / evals[keep]) @ evecs[:, keep].T
    ridge = (rtol ** 2) * max(evals.max(), np.finfo(float).tiny) * np.eye(n_t)
    steps = [np.linalg.lstsq(a - gb + ridge, vb, rcond=None)[0]
             for gb, vb in _cluster_terms(j, r, clusters)]
    d = np.array(steps).reshape(-1, n_t)
    g = len(d)
    cov = ((g - 1) / max(g, 1) * (d.T @ d) + a_inv @ prec @ a_inv)[:n_structural, :n_structural]
    rel = np.sqrt(np.clip(np.diag(cov), 0, None))
    rel[np.linalg.norm(evecs[:n_structural, ~keep], axis=1) > 1e-6] = np.inf
    finite = np.isfinite(rel) & (rel > 0)
    corr = np.full(cov.shape, np.nan)
    corr[np.ix_(finite, finite)] = cov[np.ix_(finite, finite)] / np.outer(rel[finite], rel[finite])
    return Uncertainty(np.exp(theta[:n_structural]) * rel, rel, corr, cov, "sandwich")
