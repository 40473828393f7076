"""Poly-reference least-squares complex frequency-domain estimator (pLSCF, PolyMAX).

The right matrix-fraction model ``H_o(w) = N_o(z) D(z)^-1`` per output row ``H_o`` (1 x
n_inputs) in the z-domain basis ``z = exp(i w dt)``, ``dt = 1 / (2 f_high)``, with real
coefficients, is fitted in the linearised least-squares sense. The numerator coefficients
are eliminated through the normal equations (per output the blocks ``R, S, T``; the
reduced matrix ``M = sum_o (T_o - S_o^T R_o^-1 S_o)``); the denominator with its highest
coefficient fixed to the identity gives the poles as eigenvalues of a block companion
matrix, whose eigenvectors give the participation vectors.

Because ``R, S, T`` are block-Toeplitz in the z-domain basis, the frequency sums are
computed once for the highest order and every lower order takes its leading blocks.

References
----------
.. [1] B. Peeters, H. Van der Auweraer, P. Guillaume, J. Leuridan, "The PolyMAX
   frequency-domain method: a new standard for modal parameter estimation?", Shock and
   Vibration 11 (2004) 395-409.
.. [2] P. Guillaume, P. Verboven, S. Vanlanduit, H. Van der Auweraer, B. Peeters, "A
   poly-reference implementation of the least-squares complex frequency-domain
   estimator", Proc. IMAC XXI (2003).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import band_mask, check_frf, check_orders, line_weights
from hopperid.modal.results import StabilizationDiagram
from hopperid.modal.settings import StabilityTolerances
from hopperid.modal.stabilization import build_diagram
from hopperid.model.poles import continuous_poles, poles_in_band
from hopperid.settings import DEFAULT_ORDERS


def _toeplitz_sums(omega: np.ndarray, H: np.ndarray, w: np.ndarray, dt: float,
                   n_max: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted frequency sums ``sum_k w^2 g_k z_k^d`` for lags ``d = -n_max..n_max``.

    Returns ``rho[o, d]`` (g = 1), ``sigma[o, j, d]`` (g = H_oj) and ``tau[o, i, j, d]``
    (g = conj(H_oi) H_oj), by :func:`_lag_sums`.
    """
    w2 = w**2
    n_out, n_in, _ = H.shape
    sums = _lag_sums(omega * dt, n_max)
    rho = sums(w2)
    sigma = sums((w2[:, None, :] * H).reshape(n_out * n_in, -1))
    prod = np.conj(H)[:, :, None, :] * H[:, None, :, :] * w2[:, None, None, :]
    if n_in == 1:                                   # |H|^2 w^2 is real
        prod = prod.real
    tau = sums(prod.reshape(n_out * n_in * n_in, -1))
    return rho, sigma.reshape(n_out, n_in, -1), tau.reshape(n_out, n_in, n_in, -1)


def _lag_sums(phase: np.ndarray, n_max: int):
    """A function ``g[..., k] -> sum_k g_k exp(i phase_k d)`` for ``d = -n_max..n_max``.

    On a grid of whole multiples of one step (``phase_k = pi m_k / m_max``, lines from a
    DFT) the sums are one FFT of the zero-padded lines; otherwise powers of ``z`` are
    formed by a running product and multiplied out.
    """
    step = phase[1] - phase[0] if phase.size > 1 else 0.0
    m = phase / step if step > 0 else np.zeros(0)
    lags = np.arange(-n_max, n_max + 1)
    if step > 0 and np.allclose(m, np.round(m), atol=1e-6) and \
            abs(np.round(m[-1]) * step - np.pi) < 1e-9 * np.pi:
        m = np.round(m).astype(int)
        n_fft = max(2 * int(m[-1]), 2 * n_max + 1)

        def by_fft(g: np.ndarray) -> np.ndarray:
            padded = np.zeros((*g.shape[:-1], n_fft), dtype=g.dtype)
            padded[..., m] = g
            if np.isrealobj(g):        # real g: half the work, negative lags by conjugation
                pos = np.conj(np.fft.rfft(padded, axis=-1)[..., : n_max + 1])
                return np.concatenate([np.conj(pos[..., :0:-1]), pos], axis=-1)
            return (np.fft.ifft(padded, axis=-1) * n_fft)[..., lags % n_fft]
        return by_fft
    z = np.exp(1j * phase)
    pos = np.cumprod(np.column_stack([np.ones_like(z), np.repeat(z[:, None], n_max, axis=1)]),
                     axis=1)                                   # z^0..z^n_max
    powers = np.concatenate([np.conj(pos[:, :0:-1]), pos], axis=1)

    def by_product(g: np.ndarray) -> np.ndarray:
        return g @ powers
    return by_product


def _reduced_normal_matrices(sums: tuple[np.ndarray, np.ndarray, np.ndarray],
                             orders: Sequence[int], n_max: int) -> list[np.ndarray]:
    """``M_n = sum_o (T_o - S_o^T R_o^-1 S_o)`` for every order n, each ((n+1)m, (n+1)m).

    ``R``, ``S`` and ``T`` of order n are the leading blocks of those of the highest order,
    and so is the Cholesky factor ``L`` of ``R``: with ``Y = L^-1 S`` formed once,
    ``S_n^T R_n^-1 S_n = Y_n^T Y_n`` for the leading block ``Y_n`` of ``Y``, the running
    sum over its rows of their outer products.
    """
    rho, sigma, tau = sums
    n_out, n_in = sigma.shape[:2]
    r = np.arange(n_max + 1)
    lag = r[None, :] - r[:, None] + n_max  # [r, s] -> index of lag s - r
    R = rho[:, lag].real  # (o, n+1, n+1)
    S = -sigma[:, :, lag].real  # (o, j, r, s)
    S = S.transpose(0, 2, 3, 1).reshape(n_out, n_max + 1, (n_max + 1) * n_in)
    T = np.sum(tau[:, :, :, lag].real, axis=0)  # (i, j, r, s)
    T = T.transpose(2, 0, 3, 1).reshape((n_max + 1) * n_in, (n_max + 1) * n_in)
    Y = np.linalg.solve(np.linalg.cholesky(R), S)          # (o, n+1, (n+1) m)
    # Y_n^T Y_n sums the outer products of rows 0..n of Y over the outputs: a running sum
    gram = np.cumsum(np.einsum("orj,ork->rjk", Y, Y, optimize=True), axis=0)
    return [T[:(n + 1) * n_in, :(n + 1) * n_in] - gram[n, :(n + 1) * n_in, :(n + 1) * n_in]
            for n in orders]


def _denominator(M: np.ndarray, order: int, n_in: int) -> np.ndarray:
    """Denominator coefficients ``alpha[r]`` (n_in x n_in), r = 0..order, alpha[order] = I."""
    k = order * n_in
    try:
        low = -np.linalg.solve(M[:k, :k], M[:k, k:])
    except np.linalg.LinAlgError:           # singular at an order too high for the data
        low = -np.linalg.lstsq(M[:k, :k], M[:k, k:], rcond=None)[0]
    alpha = np.concatenate([low, np.eye(n_in)], axis=0)
    return alpha.reshape(order + 1, n_in, n_in)


def _companion_poles(alpha: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Poles [rad/s] and participation vectors (columns) of ``det sum_r z^r alpha_r = 0``."""
    order, n_in = alpha.shape[0] - 1, alpha.shape[1]
    k = order * n_in
    C = np.zeros((k, k))
    C[:-n_in, n_in:] = np.eye(k - n_in)
    C[-n_in:, :] = -np.concatenate([a.T for a in alpha[:-1]], axis=1)
    if n_in == 1:                # one reference: participation is a scalar, no vectors needed
        z = np.linalg.eigvals(C)
        V = np.ones((1, z.size), dtype=complex)
    else:
        z, V = np.linalg.eig(C)
    return continuous_poles(z, dt), V[:n_in, :]


def plscf_poles(frequency_hz: np.ndarray, H: np.ndarray, orders: Sequence[int], *,
                band_hz: tuple[float, float] | None = None,
                variance: np.ndarray | None = None,
                coherence: np.ndarray | None = None
                ) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """pLSCF poles and participation vectors for each model order.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]`` (any type: receptance, mobility, accelerance).
    orders : sequence of int
        Polynomial orders; order ``n`` gives ``n * n_in`` poles before selection.
    band_hz : (float, float), optional
        Frequency band [Hz]; the whole vector if None.
    variance : ndarray, shape like H, optional
        Per-line variance of H; weights are ``1 / sqrt(mean over inputs)``.
    coherence : ndarray, shape like H, optional
        Used for the weights when no variance is given.

    Returns
    -------
    list of (order, poles_rad_s, participation[n_in, n_poles])
        Poles with positive imaginary part inside the band, ascending frequency.
    """
    f, H, variance = check_frf("plscf_poles", frequency_hz, H, variance)
    orders = check_orders("plscf_poles", orders)
    mask = band_mask("plscf_poles", f, band_hz)
    band = (float(f[mask][0]), float(f[mask][-1]))
    Hb = H[:, :, mask]
    w = line_weights(Hb, None if variance is None else variance[:, :, mask],
                     None if coherence is None else np.asarray(coherence)[:, :, mask])
    dt = 1.0 / (2.0 * band[1])
    n_max = orders[-1]
    sums = _toeplitz_sums(2 * np.pi * f[mask], Hb, w, dt, n_max)
    try:
        reduced = _reduced_normal_matrices(sums, orders, n_max)
    except np.linalg.LinAlgError:   # the band's lines cannot tell that many coefficients apart
        raise IdentificationError(
            f"pLSCF: the band {band[0]:g}-{band[1]:g} Hz ({int(mask.sum())} lines) cannot "
            f"support model order {n_max} (its weighted normal matrix is singular): lower "
            "the highest order or widen the band") from None
    out = []
    for n, M in zip(orders, reduced):
        alpha = _denominator(M, n, H.shape[1])
        poles, L = _companion_poles(alpha, dt)
        idx = poles_in_band(poles, band)
        out.append((n, poles[idx], L[:, idx]))
    return out


def plscf_diagram(frequency_hz: np.ndarray, H: np.ndarray, *,
                  band_hz: tuple[float, float] | None = None,
                  orders: Sequence[int] = DEFAULT_ORDERS,
                  variance: np.ndarray | None = None,
                  coherence: np.ndarray | None = None,
                  tolerances: StabilityTolerances = StabilityTolerances()) -> StabilizationDiagram:
    """Stabilization diagram of pLSCF poles over a range of orders.

    Each pole is compared with the nearest pole of the previous order.

    Parameters
    ----------
    frequency_hz, H, band_hz, orders, variance, coherence
        As in :func:`plscf_poles`.
    tolerances : StabilityTolerances
        Largest relative frequency [-] and damping [-] changes and ``1 - MAC`` [-] of a
        stable pole.
    """
    f = np.asarray(frequency_hz, dtype=float)
    per_order = plscf_poles(f, H, orders, band_hz=band_hz, variance=variance,
                            coherence=coherence)
    band = (float(f[0]), float(f[-1])) if band_hz is None else tuple(map(float, band_hz))
    return build_diagram(per_order, band, tolerances=tolerances, method="plscf")
