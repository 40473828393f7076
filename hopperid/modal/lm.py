"""Levenberg-Marquardt least squares with an analytic Jacobian, with numpy only.

The pole refinement's solver without ``scipy.optimize`` (a third of a second of start-up
for one call): MINPACK's ``lmder`` [1]_ as ``scipy.optimize.least_squares(method="lm",
x_scale="jac")`` runs it: the same trust region in variables scaled by the Jacobian's
column norms, the same updates of its radius, the same tests of convergence (``ftol``,
``xtol``, ``gtol``) and residual evaluations counted against ``max_nfev`` as lmder counts
them. The step within the trust region is solved exactly from a singular value
decomposition of the scaled Jacobian's triangle, once per Jacobian (MINPACK's ``lmpar`` iterates to
within 10 % of the radius from a pivoted QR factorization), so that the path may differ
from scipy's by that inner tolerance; the minimum found is the same (the pole refinement's
acceptance figures equal scipy's to 2e-11; a damped-cosine fit to rounding, with the same
number of evaluations).

References
----------
.. [1] J. J. Moré, "The Levenberg-Marquardt algorithm: implementation and theory",
   Numerical Analysis, Lecture Notes in Mathematics 630, Springer (1978) 105-116.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: MINPACK's initial step bound factor (``factor``) [-].
FACTOR = 100.0


@dataclass(frozen=True, eq=False)
class LeastSquaresFit:
    """Outcome of :func:`levenberg_marquardt`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        The solution.
    fun : ndarray, shape (m,)
        Residuals at ``x``.
    jac : ndarray, shape (m, n)
        Jacobian at ``x``.
    cost : float
        ``0.5 * sum(fun ** 2)``.
    nfev : int
        Residual evaluations.
    status : int
        1 ``ftol``, 2 ``xtol``, 3 both, 4 ``gtol`` met; 0 ``max_nfev`` reached.
    """

    x: np.ndarray
    fun: np.ndarray
    jac: np.ndarray
    cost: float
    nfev: int
    status: int


#: Rows of the scaled Jacobian per block of :func:`_decomposed`'s QR factorization.
BLOCK_ROWS = 4096


def _decomposed(J: np.ndarray, diag: np.ndarray, f: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Singular values ``s`` and right vectors ``Vt`` of the scaled Jacobian
    ``Js = J / diag``, and ``b = s U^T f``: all a step needs, once per Jacobian.

    MINPACK's QR factorization, of ``[Js, f]`` by blocks of :data:`BLOCK_ROWS` rows (each
    block's rows stacked under the triangle so far, a tall-skinny QR), so that no second
    array of the Jacobian's size is formed; ``R = [[R_J, Q^T f], [0, .]]`` and the SVD of
    the small ``R_J = U_r S Vt`` give ``s``, ``Vt`` and ``U^T f = U_r^T Q^T f``."""
    n = J.shape[1]
    R = np.zeros((0, n + 1))
    for start in range(0, J.shape[0], BLOCK_ROWS):
        block = np.column_stack([J[start:start + BLOCK_ROWS] / diag, f[start:start + BLOCK_ROWS]])
        R = np.linalg.qr(np.vstack([R, block]), mode="r")
    k = min(R.shape[0], n)
    U, s, Vt = np.linalg.svd(R[:k, :n], full_matrices=False)
    return s, Vt, s * (U.T @ R[:k, n])


def _step(s: np.ndarray, Vt: np.ndarray, b: np.ndarray, delta: float) -> tuple[np.ndarray, float]:
    """Scaled step ``q`` minimising ``|Js q + f|`` with ``|q| <= delta`` (``s``, ``Vt``, ``b``
    from :func:`_decomposed`), and its Levenberg-Marquardt parameter (0 for the
    Gauss-Newton step inside ``1.1 delta``)."""
    good = s > s[0] * len(s) * np.finfo(float).eps
    gauss = -Vt[good].T @ (b[good] / s[good] ** 2)
    if np.linalg.norm(gauss) <= 1.1 * delta:
        return gauss, 0.0

    def norm(par: float) -> float:
        return float(np.sqrt(np.sum((b / (s ** 2 + par)) ** 2)))

    lo, hi = 0.0, float(np.linalg.norm(b)) / delta   # |q(hi)| <= delta
    par = hi
    for _ in range(100):   # Newton on 1/|q| - 1/delta (convex), bracketed
        q = norm(par)
        if abs(q - delta) <= 1e-10 * delta:
            break
        lo, hi = (par, hi) if q > delta else (lo, par)
        dq = -np.sum(b ** 2 / (s ** 2 + par) ** 3) / q
        newton = par + (1 / q - 1 / delta) * q ** 2 / dq
        par = newton if lo < newton < hi else 0.5 * (lo + hi)
    return -Vt.T @ (b / (s ** 2 + par)), par


def levenberg_marquardt(fun: Callable[[np.ndarray], np.ndarray],
                        jac: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, *,
                        max_nfev: int, ftol: float = 1e-8, xtol: float = 1e-8,
                        gtol: float = 1e-8) -> LeastSquaresFit:
    """Minimise ``0.5 * sum(fun(x) ** 2)`` from ``x0`` (MINPACK's lmder, scaled by the
    Jacobian's column norms).

    Parameters
    ----------
    fun : callable
        Residuals ``fun(x)``, shape (m,).
    jac : callable
        Jacobian ``jac(x)``, shape (m, n).
    x0 : ndarray, shape (n,)
        Starting point.
    max_nfev : int
        Largest number of residual evaluations.
    ftol, xtol, gtol : float
        Relative reduction of the cost, relative step and scaled gradient at which it stops.

    Returns
    -------
    LeastSquaresFit
    """
    x = np.asarray(x0, dtype=float).copy()
    f = fun(x)
    nfev, status, diag, delta = 1, 0, None, 0.0
    fnorm = float(np.linalg.norm(f))
    while status == 0 and nfev < max_nfev:
        J = jac(x)
        cols = np.linalg.norm(J, axis=0)
        if diag is None:
            diag = np.where(cols == 0, 1.0, cols)
            delta = FACTOR * float(np.linalg.norm(diag * x)) or FACTOR
        if fnorm == 0 or np.max(np.abs(J.T @ f)[cols > 0] / cols[cols > 0], initial=0.0) / fnorm <= gtol:
            status = 4
            break
        diag = np.maximum(diag, cols)
        status, x, f, fnorm, delta, nfev = _inner(fun, J, x, f, fnorm, diag, delta, nfev,
                                                  max_nfev, (ftol, xtol), first=nfev == 1)
    return LeastSquaresFit(x, f, jac(x), 0.5 * fnorm ** 2, nfev, status)


def _inner(fun, J, x, f, fnorm, diag, delta, nfev, max_nfev, tols, first):
    """MINPACK's inner loop: trial steps on one Jacobian until one lowers the cost enough."""
    ftol, xtol = tols
    s, Vt, b = _decomposed(J, diag, f)
    while True:
        q, par = _step(s, Vt, b, delta)
        p = q / diag
        pnorm = float(np.linalg.norm(q))
        if first:   # until the first step is taken (MINPACK's iter == 1)
            delta = min(delta, pnorm)
        trial = x + p
        f1 = fun(trial)
        nfev += 1
        fnorm1 = float(np.linalg.norm(f1))
        actred = 1 - (fnorm1 / fnorm) ** 2 if 0.1 * fnorm1 < fnorm else -1.0
        t1, t2 = float(np.linalg.norm(J @ p)) / fnorm, np.sqrt(par) * pnorm / fnorm
        prered, dirder = t1 ** 2 + t2 ** 2 / 0.5, -(t1 ** 2 + t2 ** 2)
        ratio = actred / prered if prered != 0 else 0.0
        if ratio <= 0.25:
            temp = 0.5 if actred >= 0 else 0.5 * dirder / (dirder + 0.5 * actred)
            temp = 0.1 if 0.1 * fnorm1 >= fnorm or temp < 0.1 else temp
            delta = temp * min(delta, pnorm / 0.1)
        elif par == 0 or ratio >= 0.75:
            delta = pnorm / 0.5
        if ratio >= 1e-4:
            x, f, fnorm = trial, f1, fnorm1
        status = (abs(actred) <= ftol and prered <= ftol and 0.5 * ratio <= 1) + \
            2 * (delta <= xtol * float(np.linalg.norm(diag * x)))
        if status or ratio >= 1e-4 or nfev >= max_nfev:
            return int(status), x, f, fnorm, delta, nfev
