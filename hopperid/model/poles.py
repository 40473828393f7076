"""Modes sorted by natural frequency with their exact gradients (eigenvalue perturbation).

One pole per mode of ``M q'' + B q' + C q = 0`` (``Im >= 0``; an over-damped pair counts
its slower real pole), sorted by ``f = |lambda| / 2 pi``, and, given the derivatives of M,
B and C with respect to parameters, the pole gradients from eigenvalue perturbation of the
quadratic eigenproblem (M, B, C symmetric, so the left vectors are the right ones):
``d lambda = -phi^T (lambda^2 dM + lambda dB + dC) phi / phi^T (2 lambda M + B) phi``.
Used by the design's solver and by the operating-condition grids of ``hopperid modes``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ModeSet:
    """Modes at one design point, sorted by natural frequency, with gradients.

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
        lam = self.poles[:, None]
        return np.real(np.conj(lam) * self.dpoles) / np.abs(lam) ** 2

    @property
    def dlog_decay(self) -> np.ndarray:
        """``d log(-Re lambda) / d v_j``, shape (n, p)."""
        return -np.real(self.dpoles) / self.decay_rate[:, None]

    @property
    def ddamping_ratio(self) -> np.ndarray:
        """``d zeta / d v_j``, shape (n, p)."""
        lam = self.poles[:, None]
        absl = np.abs(lam)
        dabs = np.real(np.conj(lam) * self.dpoles) / absl
        return -np.real(self.dpoles) / absl + np.real(lam) * dabs / absl ** 2


def _select(poles: np.ndarray, n: int) -> np.ndarray:
    """Indices of one pole per mode: the ``Im > 0`` ones, then the slowest real ones."""
    upper = np.flatnonzero(poles.imag > 1e-9 * np.abs(poles))
    if len(upper) < n:
        real = np.flatnonzero(np.abs(poles.imag) <= 1e-9 * np.abs(poles))
        real = real[np.argsort(np.abs(poles[real].real))]
        upper = np.concatenate([upper, real[: n - len(upper)]])
    return upper[np.argsort(np.abs(poles[upper]))]


def mode_set(M: np.ndarray, B: np.ndarray, C: np.ndarray,
             derivatives: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> ModeSet:
    """Modes of ``M q'' + B q' + C q = 0`` and, with ``(dM, dB, dC)``, their gradients.

    Parameters
    ----------
    M, B, C : ndarray, shape (n, n)
    derivatives : (ndarray, ndarray, ndarray), each shape (p, n, n), optional
    """
    n = len(M)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, C), -np.linalg.solve(M, B)]])
    poles, vectors = np.linalg.eig(a)
    keep = _select(poles, n)
    lam, phi = poles[keep], vectors[:n, keep]
    dpoles = None
    if derivatives is not None:
        dM, dB, dC = derivatives
        den = np.einsum("kr,rkl,lr->r", phi, 2 * lam[:, None, None] * M + B, phi)
        num = (np.einsum("kr,pkl,lr->rp", phi, dM, phi) * lam[:, None] ** 2
               + np.einsum("kr,pkl,lr->rp", phi, dB, phi) * lam[:, None]
               + np.einsum("kr,pkl,lr->rp", phi, dC, phi))
        dpoles = -num / den[:, None]
    f = np.abs(lam) / (2 * np.pi)
    return ModeSet(lam, f, -lam.real / np.abs(lam), -lam.real, dpoles)


def condition_gradients(modes: ModeSet) -> np.ndarray:
    """Gradients of every mode's condition slacks (columns of
    :func:`hopperid.model.criterion.condition_slacks`: ``-d log f``, ``d log f`` and
    ``d log(-Re lambda)``) with respect to the parameters of ``modes.dpoles``
    [log units per SI unit].

    Returns
    -------
    ndarray, shape (n_modes, 3, p)
    """
    if modes.dpoles is None:
        raise ValueError("condition_gradients: the modes were computed without gradients")
    dlogf = modes.dlog_frequency
    with np.errstate(divide="ignore", invalid="ignore"):
        cols = [-dlogf, dlogf, modes.dlog_decay]
    return np.nan_to_num(np.stack(cols, axis=1), nan=0.0, posinf=0.0, neginf=0.0)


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
