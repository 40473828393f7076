"""Weighted nonlinear least-squares refinement of poles and residues on a band.

Starting from pLSCF (or any) poles, the poles of the pole-residue model of
:mod:`hopperid.modal.lsfd` are adjusted to minimise the variance-weighted output error
``sum |(H - H_model) / std|^2`` over every output, input and line of the band: the
maximum-likelihood estimate for circular complex Gaussian noise on ``H``. The residues
and residual terms enter linearly and are projected out (variable projection), so only
two real parameters per pole are iterated; the Jacobian is Kaufman's approximation.

The linearised pLSCF estimate is biased for heavily damped modes at a low signal-to-noise
ratio; this output-error fit is not.

References
----------
.. [1] G. H. Golub, V. Pereyra, "Separable nonlinear least squares: the variable
   projection method and its applications", Inverse Problems 19 (2003) R1-R26.
.. [2] L. Kaufman, "A variable projection method for solving separable nonlinear least
   squares problems", BIT 15 (1975) 49-57.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError, RefinementDivergedError
from hopperid.modal._checks import band_mask, check_frf
from hopperid.modal.lm import levenberg_marquardt
from hopperid.modal.lsfd import LsfdResult, fit_weights, real_basis, result_from, solve_real


@dataclass(frozen=True, eq=False)
class RefinedPoles:
    """Outcome of :func:`refine_poles`.

    Attributes
    ----------
    fit : LsfdResult
        Residues, residual terms and reconstruction at the refined poles.
    pole_std_rad_s : ndarray, shape (n_modes, 2)
        Standard deviations of ``(Re lambda, Im lambda)`` [rad/s]: the larger of the
        linearised one (scaled by the fitted residual variance) and a delete-one-block
        jackknife over blocks of lines (see :func:`_pole_std`).
    cost_start, cost_end : float
        Weighted cost before and after [-].
    n_iterations : int
        Function evaluations used.
    """

    fit: LsfdResult
    pole_std_rad_s: np.ndarray
    cost_start: float
    cost_end: float
    n_iterations: int


class _Problem:
    """Residual and Jacobian of the projected problem, sharing one solve per x."""

    def __init__(self, omega: np.ndarray, H: np.ndarray, w: np.ndarray) -> None:
        self.omega, self.H, self.w = omega, H, w
        self._x: bytes | None = None
        self._jx: bytes | None = None

    def _evaluate(self, x: np.ndarray) -> None:
        if self._x == x.tobytes():
            return
        poles = x[0::2] + 1j * x[1::2]
        self.c, self.resid, self.proj = solve_real(real_basis(self.omega, poles), self.H,
                                                self.w)
        self.poles, self._x = poles, x.tobytes()

    def residual(self, x: np.ndarray) -> np.ndarray:
        self._evaluate(x)
        return self.resid.ravel()

    def fit(self, x: np.ndarray, fb: np.ndarray) -> LsfdResult:
        """The LSFD fit at ``x`` on the lines ``fb`` [Hz] (the solve the residual made)."""
        self._evaluate(x)
        return result_from(fb, self.proj.basis, self.c, self.poles)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """The Jacobian at ``x``, kept for a second call at the same ``x`` (the solver's
        last, for the std, is often at the point of its last iteration)."""
        if self._jx != x.tobytes():
            self._jac, self._jx = self._jacobian(x), x.tobytes()
        return self._jac

    def _jacobian(self, x: np.ndarray) -> np.ndarray:
        self._evaluate(x)
        n, n_f = self.poles.size, self.omega.size
        s = 1j * self.omega[:, None]
        a2 = 1.0 / (s - self.poles[None, :]) ** 2  # (f, k)
        b2 = 1.0 / (s - np.conj(self.poles)[None, :]) ** 2
        R = self.c[..., 0:2 * n:2] + 1j * self.c[..., 1:2 * n:2]  # (o, i, k)
        # its projection onto the design: basis^H (w^2 d) from two products of the squared
        # weights with the lines' basis x pole-derivative outer products (not per channel)
        B, w2 = self.proj.basis, (self.w ** 2).reshape(-1, n_f)
        P = (w2 @ (B.conj()[:, :, None] * a2[:, None, :]).reshape(n_f, -1)).reshape(*R.shape[:2], B.shape[1], n)
        Q = (w2 @ (B.conj()[:, :, None] * b2[:, None, :]).reshape(n_f, -1)).reshape(*R.shape[:2], B.shape[1], n)
        Rp, Rq = R[:, :, None, :] * P, np.conj(R)[:, :, None, :] * Q  # (o, i, p, k)
        At = np.empty(P.shape[:3] + (2 * n,))
        At[..., 0::2], At[..., 1::2] = (Rp + Rq).real, (1j * (Rp - Rq)).real
        coef = self.proj.G_inv @ At
        # one output at a time into the real Jacobian [o, i, (Re, Im), f, 2k]: the complex
        # (o, i, f, 2k) intermediates of every output at once were most of identify's memory
        J = np.empty(R.shape[:2] + (2, n_f, 2 * n))
        for o in range(R.shape[0]):
            V = self._projected_derivative(o, R[o], a2, b2, coef[o])
            J[o, :, 0], J[o, :, 1] = V.real, V.imag
        return np.negative(J, out=J).reshape(-1, 2 * n)

    def _projected_derivative(self, o: int, R: np.ndarray, a2: np.ndarray, b2: np.ndarray,
                              coef: np.ndarray) -> np.ndarray:
        """Output ``o``'s weighted model derivative by (Re, Im) of each pole ``(i, f, 2k)``,
        less its projection onto the design (``coef``, ``(i, p, 2k)``)."""
        n = R.shape[-1]
        Ra, Rb = R[:, None, :] * a2, np.conj(R)[:, None, :] * b2  # (i, f, k)
        w = self.w[o][..., None]
        d = np.empty(Ra.shape[:2] + (2 * n,), dtype=complex)
        d[..., 0::2], d[..., 1::2] = w * (Ra + Rb), w * (1j * (Ra - Rb))
        return d - w * (self.proj.basis @ coef)


def refine_poles(frequency_hz: np.ndarray, H: np.ndarray, poles_rad_s: np.ndarray, *,
                 band_hz: tuple[float, float] | None = None,
                 variance: np.ndarray | None = None, max_nfev: int = 60) -> RefinedPoles:
    """Refine poles by weighted output-error least squares over the band.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]``.
    poles_rad_s : ndarray, shape (n_modes,)
        Starting poles [rad/s], positive imaginary parts.
    band_hz : (float, float), optional
        Band [Hz]; the whole vector if None.
    variance : ndarray, shape like H, optional
        Per-line variance of H (weights ``1 / sqrt(variance)``); unweighted if None.
    max_nfev : int
        Maximum number of residual evaluations.

    Returns
    -------
    RefinedPoles

    Raises
    ------
    IdentificationError
        If the refinement leaves the band or gives an unstable pole.
    """
    f, H, variance = check_frf("refine_poles", frequency_hz, H, variance)
    poles = np.atleast_1d(np.asarray(poles_rad_s, dtype=complex))
    if poles.size == 0 or np.any(poles.imag <= 0):
        raise IdentificationError("refine_poles: need poles with positive imaginary parts")
    mask = band_mask("refine_poles", f, band_hz, min_lines=2 * poles.size + 4)
    Hb = H[:, :, mask]
    w = fit_weights(Hb, None if variance is None else variance[:, :, mask])
    prob = _Problem(2 * np.pi * f[mask], Hb, w)
    x0 = np.column_stack([poles.real, poles.imag]).ravel()
    cost_start = float(np.sum(prob.residual(x0) ** 2))   # the solver's first residual
    sol = levenberg_marquardt(prob.residual, prob.jacobian, x0, max_nfev=max_nfev)
    new = sol.x[0::2] + 1j * sol.x[1::2]
    fb = f[mask]
    if np.any(new.real >= 0) or np.any(new.imag <= 0) or \
            np.any(np.abs(new) / (2 * np.pi) > fb[-1] * 1.2):
        raise RefinementDivergedError(
            f"refine_poles: refinement diverged (poles {np.round(new, 3)} rad/s)")
    return RefinedPoles(prob.fit(sol.x, fb), _pole_std(sol, int(mask.sum())), cost_start,
                        float(2 * sol.cost), int(sol.nfev))


#: Lines per block of the cluster-robust std: longer than the correlation between
#: neighbouring lines of windowed or smoothed FRF estimates, far shorter than a peak.
BLOCK_LINES = 8


def _pole_std(sol, n_lines: int) -> np.ndarray:
    """Std of the iterated parameters: the larger of the linearised ``s^2 (J^T J)^-1`` and
    a delete-one-block jackknife over blocks of :data:`BLOCK_LINES` lines (every output and
    input of a block together), which holds what the per-line variance misses: correlation
    between neighbouring lines and channels and misfit that varies along the band."""
    J, r = sol.jac, sol.fun
    dof = max(J.shape[0] - J.shape[1], 1)
    s2 = 2 * sol.cost / dof
    try:
        a_inv = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        return np.full((J.shape[1] // 2, 2), np.nan)
    gram, moment = _block_sums(J, r, n_lines)
    try:   # the jackknife: one Gauss-Newton step without each block
        d = np.linalg.solve(J.T @ J - gram, moment[..., None])[..., 0]
    except np.linalg.LinAlgError:
        d = np.array([np.linalg.lstsq(J.T @ J - g, m, rcond=None)[0]
                      for g, m in zip(gram, moment)])
    robust = (len(d) - 1) / max(len(d), 1) * (d.T @ d)
    var = np.maximum(np.diag(a_inv) * s2, np.diag(robust))
    return np.sqrt(np.clip(var, 0, None)).reshape(-1, 2)


def _block_sums(J: np.ndarray, r: np.ndarray, n_lines: int) -> tuple[np.ndarray, np.ndarray]:
    """``J_b^T J_b`` and ``J_b^T r_b`` of each block ``b`` of :data:`BLOCK_LINES` lines
    (rows of ``J`` run over lines fastest, then Re / Im, then channels), ``(n_b, n, n)``
    and ``(n_b, n)``: summed over the channels' rows one at a time (no copy of ``J``)."""
    n = J.shape[1]
    J3, r3 = J.reshape(-1, n_lines, n), r.reshape(-1, n_lines)
    edges = np.r_[np.arange(0, n_lines, BLOCK_LINES), n_lines]
    n_full = n_lines // BLOCK_LINES
    gram, moment = np.zeros((edges.size - 1, n, n)), np.zeros((edges.size - 1, n))
    for Jc, rc in zip(J3, r3):
        blocks = Jc[:n_full * BLOCK_LINES].reshape(n_full, BLOCK_LINES, n)
        gram[:n_full] += blocks.transpose(0, 2, 1) @ blocks
        moment[:n_full] += np.einsum("blm,bl->bm", blocks,
                                     rc[:n_full * BLOCK_LINES].reshape(n_full, BLOCK_LINES))
        if n_full < edges.size - 1:   # the last, shorter block
            tail = Jc[n_full * BLOCK_LINES:]
            gram[-1] += tail.T @ tail
            moment[-1] += tail.T @ rc[n_full * BLOCK_LINES:]
    return gram, moment
