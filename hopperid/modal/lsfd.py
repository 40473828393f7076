"""Least-squares frequency-domain (LSFD) residues for given poles.

The pole-residue model per output ``o`` and input ``i``::

    H_oi(w) = sum_k [ R_oik / (i w - lambda_k) + conj(R_oik) / (i w - conj(lambda_k)) ]
              + LR_oi / (i w)^2 + UR_oi

with complex residues ``R``, a complex lower residual ``LR`` (modes below the band) and a
complex upper residual ``UR`` (modes above). The model is linear in ``R, LR, UR``; the
residues are solved with real unknowns so that conjugate symmetry holds exactly.

References
----------
.. [1] W. Heylen, S. Lammens, P. Sas, *Modal Analysis Theory and Testing*, KU Leuven
   (1997), section 3.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import band_mask, check_frf


@dataclass(frozen=True, eq=False)
class LsfdResult:
    """LSFD fit.

    Attributes
    ----------
    poles_rad_s : ndarray, shape (n_modes,)
        The poles used [rad/s].
    residues : ndarray, shape (n_out, n_in, n_modes)
        Complex residues ``R[output, input, mode]`` [H units x rad/s].
    lower_residual, upper_residual : ndarray, shape (n_out, n_in)
        Residual terms ``LR / (i w)^2`` [H units x (rad/s)^2] and ``UR`` [H units].
    frequency_hz : ndarray
        The lines fitted [Hz].
    reconstructed : ndarray, shape (n_out, n_in, n_f)
        The model at ``frequency_hz``.
    """

    poles_rad_s: np.ndarray
    residues: np.ndarray
    lower_residual: np.ndarray
    upper_residual: np.ndarray
    frequency_hz: np.ndarray
    reconstructed: np.ndarray


def real_basis(omega: np.ndarray, poles: np.ndarray, residuals: bool = True) -> np.ndarray:
    """Complex basis columns whose real coefficients span the pole-residue model.

    Columns ``2k, 2k+1`` multiply ``Re R_k, Im R_k``; then (if ``residuals``) ``Re LR,
    Im LR, Re UR, Im UR``. Shape (n_f, 2 n_modes [+ 4]).
    """
    s = 1j * omega[:, None]
    a = 1.0 / (s - poles[None, :])
    b = 1.0 / (s - np.conj(poles)[None, :])
    cols = np.empty((omega.size, 2 * poles.size), dtype=complex)
    cols[:, 0::2] = a + b
    cols[:, 1::2] = 1j * (a - b)
    if residuals:
        low = 1.0 / s**2
        one = np.ones_like(s)
        cols = np.concatenate([cols, low, 1j * low, one, 1j * one], axis=1)
    return cols


@dataclass(frozen=True, eq=False)
class Projector:
    """The normal equations of :func:`solve_real`, kept for projections onto its design.

    Attributes
    ----------
    basis : ndarray, shape (n_f, n_p)
        Complex basis columns (see :func:`real_basis`).
    weight : ndarray, shape (n_out, n_in, n_f)
        Line weights.
    G_inv : ndarray, shape (n_out, n_in, n_p, n_p)
        ``(A^T A)^-1`` of each channel's real design ``A = [Re; Im](weight * basis)``.
    """

    basis: np.ndarray
    weight: np.ndarray
    G_inv: np.ndarray

    def coefficients(self, X: np.ndarray) -> np.ndarray:
        """``(A^T A)^-1 A^T x`` for weighted complex targets ``X[o, i, f, j]`` (already
        multiplied by ``weight``): real ``(n_out, n_in, n_p, j)``."""
        wX = self.weight[..., None] * X
        return self.G_inv @ (self.basis.conj().T @ wX).real

    def residual(self, X: np.ndarray, coef: np.ndarray) -> np.ndarray:
        """``X - A coef`` as complex ``(n_out, n_in, f, j)``: real and imaginary parts are
        the two halves of the real residual."""
        return X - self.weight[..., None] * (self.basis @ coef)


def normal_matrix(basis: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``A^T A`` of every channel's real design ``A = [Re; Im](weight * basis)``.

    ``A^T A = sum_f weight^2 Re(conj(b_p) b_q)``: one matrix product of the squared weights
    (channels x lines) with the lines' outer products, instead of one product per channel.
    Shape (n_out, n_in, n_p, n_p).
    """
    n_p = basis.shape[1]
    p, q = np.triu_indices(n_p)   # the upper triangle's products only: A^T A is symmetric
    outer = basis.real[:, p] * basis.real[:, q] + basis.imag[:, p] * basis.imag[:, q]
    w2 = (weight ** 2).reshape(-1, weight.shape[-1])
    G = np.empty((w2.shape[0], n_p, n_p))
    G[:, p, q] = G[:, q, p] = w2 @ outer
    return G.reshape(*weight.shape[:2], n_p, n_p)


def solve_real(basis: np.ndarray, H: np.ndarray, weight: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, Projector]:
    """Weighted real least squares of ``H[o, i, f] ~ basis @ c[o, i]``.

    ``weight[o, i, f]`` multiplies each line. Solved by the normal equations of the
    column-equilibrated real design ``A = [Re; Im](weight * basis)`` (a few columns per
    channel, so well conditioned), formed without building ``A``: ``A^T A`` by
    :func:`normal_matrix`, ``A^T y = Re(basis^H (weight^2 H))``.

    Returns
    -------
    c : ndarray, shape (n_out, n_in, n_p)
        Real coefficients.
    residual : ndarray, shape (n_out, n_in, 2 n_f)
        Weighted residual ``[Re; Im]``.
    projector : Projector
        The factorised normal equations, for projections onto the design.
    """
    G = normal_matrix(basis, weight)
    scale = 1.0 / np.sqrt(np.diagonal(G, axis1=2, axis2=3))  # column equilibration
    G_inv = np.linalg.inv(G * scale[..., :, None] * scale[..., None, :])
    G_inv = G_inv * scale[..., :, None] * scale[..., None, :]
    proj = Projector(basis, weight, G_inv)
    c = proj.coefficients(weight[..., None] * H[..., None])[..., 0]
    r = weight * (H - c @ basis.T)
    return c, np.concatenate([r.real, r.imag], axis=2), proj


def fit_weights(H: np.ndarray, variance: np.ndarray | None) -> np.ndarray:
    """Line weights ``1 / std`` normalised to median 1 (ones without a variance)."""
    if variance is None:
        return np.ones(H.shape)
    w = 1.0 / np.sqrt(variance)
    return w / np.median(w)


def lsfd(frequency_hz: np.ndarray, H: np.ndarray, poles_rad_s: np.ndarray, *,
         band_hz: tuple[float, float] | None = None, variance: np.ndarray | None = None,
         residuals: bool = True) -> LsfdResult:
    """Residues, residual terms and reconstructed FRFs for given poles.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]``.
    poles_rad_s : ndarray, shape (n_modes,)
        Poles [rad/s] (positive imaginary parts; their conjugates are implied).
    band_hz : (float, float), optional
        Band to fit [Hz]; the whole vector if None.
    variance : ndarray, shape like H, optional
        Per-line variance of H; the fit is weighted by ``1 / sqrt(variance)``.
    residuals : bool
        Include the lower and upper residual terms.

    Returns
    -------
    LsfdResult
    """
    f, H, variance = check_frf("lsfd", frequency_hz, H, variance)
    poles = np.atleast_1d(np.asarray(poles_rad_s, dtype=complex))
    if poles.ndim != 1 or np.any(poles.imag <= 0):
        raise IdentificationError("lsfd: poles_rad_s must be 1-D with positive imaginary parts")
    mask = band_mask("lsfd", f, band_hz, min_lines=2 * poles.size + 4)
    fb, Hb = f[mask], H[:, :, mask]
    w = fit_weights(Hb, None if variance is None else variance[:, :, mask])
    return fit_at(fb, Hb, w, poles, residuals)


def fit_at(fb: np.ndarray, Hb: np.ndarray, w: np.ndarray, poles: np.ndarray,
           residuals: bool = True) -> LsfdResult:
    """LSFD on already-selected lines ``fb`` with weights ``w[o, i, f]`` (no checks)."""
    basis = real_basis(2 * np.pi * fb, poles, residuals)
    return result_from(fb, basis, solve_real(basis, Hb, w)[0], poles, residuals)


def result_from(fb: np.ndarray, basis: np.ndarray, c: np.ndarray, poles: np.ndarray,
                residuals: bool = True) -> LsfdResult:
    """The LSFD result of coefficients ``c[o, i, p]`` of :func:`solve_real` on ``basis``."""
    n = poles.size
    R = c[..., 0:2 * n:2] + 1j * c[..., 1:2 * n:2]
    zero = np.zeros(c.shape[:2], dtype=complex)
    LR = c[..., 2 * n] + 1j * c[..., 2 * n + 1] if residuals else zero
    UR = c[..., 2 * n + 2] + 1j * c[..., 2 * n + 3] if residuals else zero
    return LsfdResult(poles, R, LR, UR, fb, c @ basis.T)
