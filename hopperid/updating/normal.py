"""The update's normal equations ``J^T J`` and ``J^T r``, without the tall Jacobian.

The solver (:mod:`hopperid.updating.fit`) needs only ``A = J^T J`` and ``b = J^T r`` at
each accepted point. With the stacked real and imaginary rows of
:func:`hopperid.updating.problem.frf_residuals`, ``J^T J = Re(A^H A)`` over the complex
rows (one per line, channel and reference). The structural block is one product of the
``n_p`` complex columns; each channel's row has only two nuisance entries (its gain and
its sensor's delay, :mod:`hopperid.updating.nuisance`), so the nuisance blocks are sums
per channel. This holds ``n_p`` columns instead of ``n_p + n_nuisance`` (32 for 8
parameters, 18 channels and 6 sensors) and never writes the ``m x n`` array.
"""

from __future__ import annotations

import numpy as np

from hopperid.updating import nuisance as nz
from hopperid.updating.problem import UpdateProblem, n_frf_residuals, \
    parameter_jacobian, predictions, prior_residuals


def _nuisance_terms(a: np.ndarray, b: np.ndarray, terms, js: np.ndarray, z: np.ndarray) -> None:
    """Add the nuisance rows and columns of one test: ``terms`` are the (columns,
    entries) pairs of :func:`~hopperid.updating.nuisance.jacobian_parts`, ``entries[f, ch,
    in]`` being the (complex) Jacobian entry in column ``columns[ch]`` of each channel's rows."""
    n_p = js.shape[-1]
    cols, parts = [c for c, _ in terms], [p for _, p in terms]
    for u, (cu, pu) in enumerate(zip(cols, parts)):
        cu = n_p + cu
        conj = pu.conj()
        np.add.at(a, (cu[:, None], np.arange(n_p)[None, :]),
                  np.einsum("fci,fcik->ck", conj, js).real)
        np.add.at(b, cu, np.einsum("fci,fci->c", conj, z).real)
        for cv, pv in zip(cols[u:], parts[u:]):
            cross = np.einsum("fci,fci->c", conj, pv).real
            np.add.at(a, (cu, n_p + cv), cross)
            if pv is not pu:
                np.add.at(a, (n_p + cv, cu), cross)


def normal_equations(problem: UpdateProblem, theta: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every residual and the normal equations of the FRF residuals at ``theta``.

    Parameters
    ----------
    problem : UpdateProblem
        The update's tests, free parameters and nuisance terms.
    theta : ndarray, shape (n_p + n_nuisance,)
        ``ln p`` of the free parameters, then the nuisance terms.

    Returns
    -------
    r : ndarray, shape (m,)
        The FRF residuals (as :func:`~hopperid.updating.problem.frf_residuals`).
    a : ndarray, shape (n_t, n_t)
        ``J^T J`` of the FRF residuals.
    b : ndarray, shape (n_t,)
        ``J^T r`` of the FRF residuals.
    """
    theta = np.asarray(theta, float)
    n_p, lay = len(problem.free), problem.nuisance
    n_t = n_p + problem.n_nuisance
    p = np.exp(theta[:n_p])
    r = np.empty(n_frf_residuals(problem))
    a, b = np.zeros((n_t, n_t)), np.zeros(n_t)
    at = 0
    # at a point the solver has just evaluated, predictions still holds its inverses
    for k, (arrays, (h, zinv, hq)) in enumerate(zip(problem.tests, predictions(problem, theta))):
        factor = arrays.weight
        if lay is not None:
            scale = nz.factor(lay, k, arrays.omega, theta[n_p:])[..., None]
            h, factor = scale * h, factor * scale
        z = arrays.weight * (h - arrays.H)
        rows = r[at:at + 2 * z.size].reshape(2, *z.shape)
        at += 2 * z.size
        rows[0], rows[1] = z.real, z.imag
        js = parameter_jacobian(problem, arrays, zinv, hq, p, factor)
        flat = js.reshape(-1, n_p)
        a[:n_p, :n_p] += (flat.conj().T @ flat).real
        b[:n_p] += (flat.conj().T @ z.ravel()).real
        if lay is not None:
            _nuisance_terms(a, b, nz.jacobian_parts(lay, k, arrays.omega, arrays.weight * h), js, z)
    a[:n_p, n_p:] = a[n_p:, :n_p].T
    return r, a, b


def all_normal_equations(problem: UpdateProblem, theta: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`normal_equations` with the prior and Tikhonov rows added: every residual
    (FRFs then priors, as :func:`~hopperid.updating.problem.residuals`), ``J^T J`` and
    ``J^T r``."""
    return with_priors(problem, theta, *normal_equations(problem, theta))


def with_priors(problem: UpdateProblem, theta: np.ndarray, r: np.ndarray, a: np.ndarray,
                b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The FRF residuals and normal equations ``r, a, b`` of :func:`normal_equations` at
    ``theta`` with the prior and Tikhonov rows added."""
    rp, jp = prior_residuals(problem, theta)
    return np.concatenate([r, rp]), a + jp.T @ jp, b + jp.T @ rp
