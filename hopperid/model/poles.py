"""Modes sorted by natural frequency with their exact gradients (eigenvalue perturbation).

One pole per mode of ``M q'' + B q' + C q = 0`` (``Im >= 0``; an over-damped pair counts
its slower real pole), sorted by ``f = |lambda| / 2 pi``, and, given the derivatives of M,
B and C with respect to parameters, the pole gradients from eigenvalue perturbation of the
quadratic eigenproblem (M, B, C symmetric, so the left vectors are the right ones):
``d lambda = -phi^T (lambda^2 dM + lambda dB + dC) phi / phi^T (2 lambda M + B) phi``.
Used by the design's solver and by the operating-condition grids of ``hopperid modes``.

Also the one conversion between poles and modal parameters (``docs/conventions.md``):
``lambda = -zeta omega + i omega sqrt(1 - zeta^2)`` [rad/s], natural frequency
``|lambda| / 2 pi`` [Hz], damping ratio ``-Re(lambda) / |lambda|`` [-], used by the
model's modes, the modal stage's estimators and results, the experiment and the
universal-file reader; and the first-order state matrix of ``M q'' + B q' + C q = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def pole_frequency_hz(poles_rad_s: np.ndarray) -> np.ndarray:
    """Undamped natural frequency ``|lambda| / 2 pi`` [Hz] of poles [rad/s]."""
    return np.abs(np.asarray(poles_rad_s)) / (2.0 * np.pi)


def pole_damping_ratio(poles_rad_s: np.ndarray) -> np.ndarray:
    """Damping ratio ``-Re(lambda) / |lambda|`` [-] of poles [rad/s]."""
    poles = np.asarray(poles_rad_s)
    return -poles.real / np.abs(poles)


def modal_std(poles_rad_s: np.ndarray, pole_std_rad_s: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Standard deviations of natural frequency [Hz] and damping ratio [-] from those of
    ``(Re lambda, Im lambda)`` [rad/s], shape (n, 2), to first order (independent parts)."""
    p = np.asarray(poles_rad_s, dtype=complex)
    sr, si = np.asarray(pole_std_rad_s, dtype=float).T
    r = np.abs(p)
    f_std = np.hypot(p.real * sr, p.imag * si) / r / (2 * np.pi)
    z_std = np.hypot(p.imag ** 2 * sr, p.real * p.imag * si) / r ** 3
    return f_std, z_std


def pole_from_modal(frequency_hz: np.ndarray, damping_ratio: np.ndarray) -> np.ndarray:
    """Pole [rad/s] of natural frequency [Hz] and damping ratio [-] (positive imaginary part)."""
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    zeta = np.asarray(damping_ratio, dtype=float)
    return -zeta * omega + 1j * omega * np.sqrt(1.0 - zeta**2)


@dataclass(frozen=True)
class ModeSet:
    """Modes at one design point, sorted by natural frequency, with gradients (of a stack
    of ``k`` systems from :func:`mode_set`: every array with a leading axis of ``k``).

    Attributes
    ----------
    poles : ndarray, complex, shape (n,)
        One pole per mode (``Im >= 0``) [rad/s].
    frequency_hz : ndarray, shape (n,)
        ``|lambda| / 2 pi`` [Hz].
    damping_ratio : ndarray, shape (n,)
        ``-Re(lambda) / |lambda|``.
    decay_rate : ndarray, shape (n,)
        ``-Re(lambda)`` [1/s].
    dpoles : ndarray, complex, shape (n, p)
        ``d lambda / d v_j`` [rad/s per SI unit], or None when not computed.
    """

    poles: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    decay_rate: np.ndarray
    dpoles: np.ndarray | None

    @property
    def dlog_frequency(self) -> np.ndarray:
        """``d log f / d v_j``, shape (n, p)."""
        lam = self.poles[..., None]
        return np.real(np.conj(lam) * self.dpoles) / np.abs(lam) ** 2

    @property
    def dlog_decay(self) -> np.ndarray:
        """``d log(-Re lambda) / d v_j``, shape (n, p)."""
        return -np.real(self.dpoles) / self.decay_rate[..., None]

    @property
    def ddamping_ratio(self) -> np.ndarray:
        """``d zeta / d v_j``, shape (n, p)."""
        lam = self.poles[..., None]
        absl = np.abs(lam)
        dabs = np.real(np.conj(lam) * self.dpoles) / absl
        return -np.real(self.dpoles) / absl + np.real(lam) * dabs / absl ** 2


def state_matrix(M: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """The first-order state matrix ``[[0, I], [-M^-1 C, -M^-1 B]]`` of
    ``M q'' + B q' + C q = 0`` with state ``x = [q, q']``, shape (2n, 2n).

    Parameters
    ----------
    M, B, C : ndarray, shape (n, n) or (k, n, n)
        Mass [kg, kg m^2], damping [N s/m, N m s/rad] and stiffness [N/m, N m/rad]; a
        stack of ``k`` systems gives a stack of state matrices, shape (k, 2n, 2n).
    """
    n = M.shape[-1]
    a = np.zeros((*M.shape[:-2], 2 * n, 2 * n))
    a[..., :n, n:] = np.eye(n)
    a[..., n:, :] = -np.linalg.solve(M, np.concatenate([C, B], axis=-1))
    return a


def state_space_poles(M: np.ndarray, B: np.ndarray, C: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """All ``2n`` poles [rad/s] of :func:`state_matrix` and the displacement parts of
    their eigenvectors, shape (n, 2n) (one stacked eigenproblem for a stack of systems:
    shapes (k, 2n) and (k, n, 2n))."""
    poles, vectors = np.linalg.eig(state_matrix(M, B, C))
    return poles, vectors[..., : M.shape[-1], :]


def continuous_poles(z: np.ndarray, dt_s: float) -> np.ndarray:
    """Poles ``ln(z) / dt`` [rad/s] of the eigenvalues ``z`` of a discrete-time model of
    step ``dt_s`` [s] (pLSCF's companion matrix, ERA's and SSI's realizations); a zero
    eigenvalue gives ``-inf``, left to the band selection to drop."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(np.asarray(z).astype(complex)) / dt_s


def poles_in_band(poles: np.ndarray, band_hz: tuple[float, float]) -> np.ndarray:
    """Indices of the finite poles with ``Im > 0`` whose natural frequency [Hz] lies in
    ``band_hz`` [Hz], by ascending frequency (the estimators' poles of one model order)."""
    f = pole_frequency_hz(poles)
    keep = np.isfinite(poles) & (poles.imag > 0) & (f >= band_hz[0]) & (f <= band_hz[1])
    return np.flatnonzero(keep)[np.argsort(f[keep])]


def oscillatory(poles: np.ndarray) -> np.ndarray:
    """Poles of an under-damped mode's pair with ``Im > 0`` (beyond round-off) [bool]."""
    return poles.imag > 1e-9 * np.abs(poles)


def real_poles(poles: np.ndarray) -> np.ndarray:
    """Real poles (``|Im|`` within round-off), those of overdamped and rigid modes [bool]."""
    return np.abs(poles.imag) <= 1e-9 * np.abs(poles)


def _select(poles: np.ndarray, n: int) -> np.ndarray:
    """Indices of one pole per mode: the ``Im > 0`` ones, then the slowest real ones."""
    upper = np.flatnonzero(oscillatory(poles))
    if len(upper) < n:
        real = np.flatnonzero(real_poles(poles))
        real = real[np.argsort(np.abs(poles[real].real))]
        upper = np.concatenate([upper, real[: n - len(upper)]])
    return upper[np.argsort(np.abs(poles[upper]))]


@dataclass(frozen=True)
class Derivatives:
    """Derivatives of M, B and C per unit of ``p`` parameters, kept as the gradients of
    :func:`mode_set` use them (complex, and only the parameters each one moves: a
    stiffness moves C alone); built by :func:`derivatives_of`, once for many calls.

    Attributes
    ----------
    count : int
        ``p``.
    moved : tuple of 3 ndarray of int
        Indices of the parameters whose dM, dB, dC are not all zero.
    matrices : tuple of 3 ndarray, complex
        dM, dB and dC of those parameters, shape (len(moved[i]), n, n) or (k, ..., n, n).
    """

    count: int
    moved: tuple[np.ndarray, np.ndarray, np.ndarray]
    matrices: tuple[np.ndarray, np.ndarray, np.ndarray]


def derivatives_of(dM: np.ndarray, dB: np.ndarray, dC: np.ndarray) -> Derivatives:
    """The :class:`Derivatives` of ``dM``, ``dB`` and ``dC``, each shape (p, n, n) or
    (k, p, n, n) (a stack of ``k`` systems) [SI per unit of each parameter]."""
    p = dM.shape[-3]
    moved = tuple(np.flatnonzero(np.any(np.reshape(d != 0, (-1, p, d.shape[-1] ** 2)), axis=(0, 2)))
                  for d in (dM, dB, dC))
    return Derivatives(p, moved, tuple(np.asarray(d)[..., i, :, :].astype(complex)
                                       for d, i in zip((dM, dB, dC), moved)))


def _select_rows(poles: np.ndarray, n: int) -> np.ndarray:
    """:func:`_select` of every row of ``poles`` (m, 2n), shape (m, n); in one go when every
    row has ``n`` under-damped pairs (no real pole to choose among)."""
    upper = oscillatory(poles)
    if not np.all(upper.sum(axis=1) == n):
        return np.array([_select(p, n) for p in poles]).reshape(-1, n)
    upper = np.nonzero(upper)[1].reshape(-1, n)
    rows = np.arange(len(upper))[:, None]
    return upper[rows, np.argsort(np.abs(poles[rows, upper]), axis=1)]


def mode_set(M: np.ndarray, B: np.ndarray, C: np.ndarray,
             derivatives: tuple[np.ndarray, np.ndarray, np.ndarray] | Derivatives | None = None
             ) -> ModeSet:
    """Modes of ``M q'' + B q' + C q = 0`` and, with ``(dM, dB, dC)``, their gradients.

    A stack of ``k`` systems (operating conditions) is solved as one stacked eigenproblem;
    the :class:`ModeSet`'s arrays then have a leading axis of ``k`` (:func:`split_modes`
    gives one set per system).

    Parameters
    ----------
    M, B, C : ndarray, shape (n, n) or (k, n, n)
    derivatives : (ndarray, ndarray, ndarray) or Derivatives, optional
        dM, dB, dC, each shape (p, n, n) or (k, p, n, n) (:func:`derivatives_of` of them
        for repeated calls).
    """
    poles, vectors = state_space_poles(M, B, C)
    n = M.shape[-1]
    keep = _select_rows(poles.reshape(-1, 2 * n), n)
    rows = np.arange(len(keep))[:, None]
    lam = poles.reshape(-1, 2 * n)[rows, keep].reshape((*poles.shape[:-1], n))
    phi = vectors.reshape(-1, n, 2 * n)[rows[:, None], np.arange(n)[:, None], keep[:, None, :]]
    phi = phi.reshape(vectors.shape[:-1] + (n,))
    dpoles = None
    if derivatives is not None:
        d = derivatives if isinstance(derivatives, Derivatives) else derivatives_of(*derivatives)
        dpoles = _pole_gradients(M, B, lam, phi, d)
    return ModeSet(lam, pole_frequency_hz(lam), pole_damping_ratio(lam), -lam.real, dpoles)


def _pole_gradients(M: np.ndarray, B: np.ndarray, lam: np.ndarray, phi: np.ndarray,
                    derivatives: Derivatives) -> np.ndarray:
    """``d lambda / d v``, shape (..., n, p), by eigenvalue perturbation: the numerator's
    terms ``phi^T dX phi lambda^j`` of (dM, 2), (dB, 1), (dC, 0) summed in that order, each
    over the parameters that move ``X``."""
    den = np.einsum("...kr,...rkl,...lr->...r", phi,
                    2 * lam[..., None, None] * M[..., None, :, :] + B[..., None, :, :], phi)
    num = np.zeros((*lam.shape, derivatives.count), complex)
    lam = lam[..., None]
    for used, d, factor in zip(derivatives.moved, derivatives.matrices, (lam ** 2, lam, None)):
        if used.size:
            term = np.einsum("...kr,...pkl,...lr->...rp", phi, d, phi)
            num[..., used] += term if factor is None else term * factor
    return -num / den[..., None]


def split_modes(modes: ModeSet) -> tuple[ModeSet, ...]:
    """One :class:`ModeSet` per system of a stacked one (:func:`mode_set` of a stack)."""
    d = modes.dpoles
    return tuple(ModeSet(modes.poles[i], modes.frequency_hz[i], modes.damping_ratio[i],
                         modes.decay_rate[i], None if d is None else d[i])
                 for i in range(len(modes.poles)))


def condition_gradients(modes: ModeSet) -> np.ndarray:
    """Gradients of every mode's condition slacks (columns of
    :func:`hopperid.model.criterion.condition_slacks`: ``-d log f``, ``d log f`` and
    ``d log(-Re lambda)``) with respect to the parameters of ``modes.dpoles``
    [log units per SI unit].

    Returns
    -------
    ndarray, shape (n_modes, 3, p)
        (k, n_modes, 3, p) for a stacked :class:`ModeSet` of ``k`` systems.
    """
    if modes.dpoles is None:
        raise ValueError("condition_gradients: the modes were computed without gradients")
    dlogf = modes.dlog_frequency
    with np.errstate(divide="ignore", invalid="ignore"):
        cols = [-dlogf, dlogf, modes.dlog_decay]
    grad = np.stack(cols, axis=-2)
    return np.where(np.isfinite(grad), grad, 0.0)


def verdict_slacks(modes: ModeSet, criterion) -> tuple[np.ndarray, np.ndarray]:
    """Every mode's clearance and settling slack (those of
    :func:`hopperid.model.criterion.clearance_slack` and ``settle_slack``) and their
    gradients (those of the nearer side) w.r.t. the parameters of ``modes.dpoles``.

    Returns
    -------
    slack : ndarray, shape (2 n_modes,)
        Clearance slacks of modes 1..n, then settling slacks [log units].
    gradient : ndarray, shape (2 n_modes, p)
    """
    from hopperid.model.criterion import clearance_slack, condition_slacks, settle_slack

    f, zeta = modes.frequency_hz, modes.damping_ratio
    cond = condition_slacks(f, zeta, criterion)
    grad = condition_gradients(modes)
    side = np.where(cond[:, 0] >= cond[:, 1], 0, 1)
    slack = np.concatenate([clearance_slack(f, zeta, criterion), settle_slack(f, zeta, criterion)])
    gradient = np.concatenate([grad[np.arange(len(f)), side], grad[:, 2]])
    return slack, gradient
