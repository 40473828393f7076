"""The chi-square upper quantile of an even number of degrees of freedom, in numpy.

The gross-error search (:mod:`hopperid.updating.reconcile`) compares a block's summed
squared residuals, ``2 n`` real degrees of freedom for ``n`` complex lines, with their
upper 0.1 % point. For even ``k = 2 m`` the survival function is a Poisson sum,

    P(chi2_k > x) = exp(-x/2) sum_{j<m} (x/2)^j / j!  = P(Poisson(x/2) <= m - 1),

so the quantile needs no special functions: it is found by bisection on that sum,
evaluated in logarithms. This keeps ``scipy.special`` (0.2 s to import, most of it
``scipy._lib.array_api_compat``) off ``hopperid update``'s path; the result equals
``scipy.special.chdtri(k, p)`` to about 1e-13 (``tests/updating/test_chi2.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["chi2_isf_even"]

#: Bisection steps: the bracket [0, hi] shrinks by 2^-100, below float64's resolution.
_STEPS = 100


def _log_survival(half_x: np.ndarray, m: int) -> np.ndarray:
    """``log P(Poisson(half_x) <= m - 1)`` for each ``half_x`` [-] (log-sum-exp)."""
    j = np.arange(m)
    log_factorial = np.concatenate([[0.0], np.cumsum(np.log(np.arange(1, m)))]) if m > 1 \
        else np.zeros(1)
    with np.errstate(divide="ignore"):
        terms = j * np.log(half_x)[..., None] - half_x[..., None] - log_factorial
    top = terms.max(axis=-1, keepdims=True)
    return (top + np.log(np.exp(terms - top).sum(axis=-1, keepdims=True)))[..., 0]


def _quantile(m: int, log_p: float) -> float:
    """The upper quantile ``x`` of ``chi2_{2m}`` at ``exp(log_p)``, by bisection on ``x/2``."""
    lo, hi = 0.0, max(2.0 * m, 1.0)
    while _log_survival(np.array([hi]), m)[0] > log_p:
        lo, hi = hi, 2.0 * hi
    for _ in range(_STEPS):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if _log_survival(np.array([mid]), m)[0] > log_p else (lo, mid)
    return lo + hi        # x = 2 * (x/2), the bracket's midpoint


def chi2_isf_even(dof: np.ndarray, p: float) -> np.ndarray:
    """Upper quantile of the chi-square distribution: ``x`` with ``P(chi2_dof > x) = p``.

    Parameters
    ----------
    dof : array_like of int
        Degrees of freedom, even and >= 2 [-].
    p : float
        Upper tail probability, 0 < p < 1 [-].

    Returns
    -------
    ndarray
        The quantile [-], of ``dof``'s shape (``scipy.special.chdtri(dof, p)``).
    """
    k = np.asarray(dof)
    if not 0.0 < p < 1.0:
        raise ValueError(f"p={p!r} must lie in (0, 1)")
    if k.size and (np.any(k < 2) or np.any(k % 2)):
        raise ValueError("chi2_isf_even: the degrees of freedom must be even and >= 2")
    values, inverse = np.unique(k.astype(np.int64), return_inverse=True)
    x = np.array([_quantile(int(v) // 2, float(np.log(p))) for v in values], dtype=float)
    return x[inverse].reshape(k.shape)
