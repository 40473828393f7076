"""Modal analysis of the linear model and resonance margins to an operating band.

A mode has one frequency and one damping ratio, defined as for identified modes: the
state-space poles ``lambda`` of ``M q'' + B q' + C q = 0`` give ``frequency_hz =
|lambda| / 2 pi`` and ``damping_ratio = -Re(lambda) / |lambda|``. The undamped frequencies
of ``C phi = omega^2 M phi`` (the paper's "natural frequencies") are kept apart as
``undamped_frequency_hz``; ``damped_frequency_hz`` is ``Im(lambda) / 2 pi``.
Conventions: ``docs/conventions.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.model.assignment import assignment
from hopperid.model.criterion import Criterion, Verdict, judge
from hopperid.model.lagrange import LinearModel
from hopperid.model.poles import oscillatory, pole_damping_ratio, real_poles, state_space_poles

#: The paper's operating frequency: the electromagnet at 50 rad/s [Hz].
PAPER_OPERATING_HZ = 50.0 / (2.0 * np.pi)


@dataclass(frozen=True)
class Modes:
    """Modes of a linear model, sorted by ascending undamped natural frequency.

    Attributes
    ----------
    coordinates : tuple of str
    frequency_hz : ndarray, shape (n_modes,)
        Natural frequencies ``|lambda| / 2 pi`` [Hz] (the definition of identified modes).
    shapes : ndarray, shape (n_dof, n_modes)
        Real undamped shapes, unit-normalised, largest component positive.
    damped_frequency_hz : ndarray, shape (n_modes,)
        ``Im(lambda) / 2 pi`` [Hz].
    undamped_frequency_hz : ndarray, shape (n_modes,)
        Undamped natural frequencies ``sqrt(eig(C, M)) / 2 pi`` [Hz] (the paper's).
    damping_ratio : ndarray, shape (n_modes,)
        ``-Re(lambda) / |lambda|``.
    poles : ndarray, shape (n_modes,)
        ``lambda`` with positive imaginary part [rad/s].
    complex_shapes : ndarray, shape (n_dof, n_modes)
        Damped shapes, unit-normalised, largest component real and positive.
    kind : tuple of str
        ``"under-damped"``, ``"overdamped"`` (two real poles ``lambda_1, lambda_2``: natural
        frequency ``sqrt(lambda_1 lambda_2) / 2 pi``, damping ratio >= 1, ``Im = 0``) or
        ``"rigid-body"`` (zero stiffness: frequency 0, damping ratio NaN), per mode.
    """

    coordinates: tuple[str, ...]
    frequency_hz: np.ndarray
    shapes: np.ndarray
    damped_frequency_hz: np.ndarray
    undamped_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    poles: np.ndarray
    complex_shapes: np.ndarray
    kind: tuple[str, ...] = ()


def shape_scale(shapes: np.ndarray) -> np.ndarray:
    """The divisor of each shape column that makes it unit-norm with its largest component
    real and positive: ``||s|| s_max / |s_max|`` (1 for a zero column), shape (n_modes,).

    The one shape normalisation of hopperid (the model's modes, the identified shapes of
    :func:`hopperid.modal.shapes.normalise_shape`).
    """
    shapes = np.asarray(shapes)
    norms = np.linalg.norm(shapes, axis=0)
    largest = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = norms * (largest / np.abs(largest))
    return np.where(norms == 0, 1.0, scale)


def normalise_shapes(shapes: np.ndarray) -> np.ndarray:
    """Unit-normalise shape columns and rotate each so its largest component is real > 0
    (by :func:`shape_scale`; a zero column is left as it is)."""
    shapes = np.asarray(shapes)
    out = shapes / shape_scale(shapes)
    return out.real if np.isrealobj(shapes) else out


def dominant_coordinates(shape: np.ndarray, share: float) -> list[int]:
    """Indices of the coordinates holding at least ``share`` [-] of a shape's energy
    ``|s_k|^2 / sum |s|^2``, largest first (the one such ranking: ``hopperid modes``'s
    listing, the update's explanation of an undetermined combination)."""
    energy = np.abs(shape) ** 2 / np.sum(np.abs(shape) ** 2)
    return [int(k) for k in np.argsort(-energy) if energy[k] >= share]


def participation(phi: np.ndarray, M: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Share [-] of each vector in each undamped mode, by mass-orthogonality.

    With M-orthonormal undamped shapes (``phi^T M phi = I``) every vector is
    ``psi = phi c`` with modal coordinates ``c = phi^T M psi``; the share of mode ``r`` is
    ``|c_r|^2 / sum_s |c_s|^2``. The shares of a vector sum to 1, so a damped eigenvector
    is attributed to the undamped mode that carries it (unlike a MAC against each mode
    apart, which ignores the mass and the other modes).

    Parameters
    ----------
    phi : ndarray, shape (n_dof, n_dof)
        Undamped shapes, M-orthonormal (as :func:`generalized_eigh` returns them).
    M : ndarray, shape (n_dof, n_dof)
        Mass matrix [kg, kg m, kg m^2].
    psi : ndarray, shape (n_dof, n_vectors)
        Vectors (complex or real), e.g. displacement parts of state-space eigenvectors.

    Returns
    -------
    ndarray, shape (n_dof, n_vectors)
        ``share[r, k]`` of vector ``k`` in mode ``r``; 0 for a zero vector.
    """
    c2 = np.abs(phi.T @ M @ np.asarray(psi)) ** 2
    total = c2.sum(axis=0)
    return c2 / np.where(total > 0, total, np.inf)


def modal_analysis(lm: LinearModel) -> Modes:
    """Undamped and damped modes of ``lm``.

    Damped modes are paired with undamped ones by their mass-weighted participation
    (:func:`participation`) and frequency; for light or proportional damping the pairing
    is one to one. A mode without an under-damped pole is legal: it is
    reported overdamped (a pair of real poles) or rigid-body (zero natural frequency), see
    :attr:`Modes.kind`.

    Parameters
    ----------
    lm : LinearModel
        The assembled model (M, B, C; :func:`assemble`).

    Returns
    -------
    Modes
        Natural frequencies [Hz], damping ratios [-], shapes and poles, ascending.
    """
    omega2, phi = generalized_eigh(lm.C, lm.M)
    rigid = omega2 <= 1e-12 * max(float(np.max(np.abs(omega2))), 1e-300)
    frequency_hz = np.where(rigid, 0.0, undamped_frequency_hz(omega2))
    shapes = normalise_shapes(phi)
    poles, psi = state_space_poles(lm.M, lm.B, lm.C)
    upper, real = oscillatory(poles), real_poles(poles)
    share = participation(phi, lm.M, psi)
    cols, rows = _pair(share[:, upper], frequency_hz, poles[upper])
    n = shapes.shape[1]
    pole, vec = np.zeros(n, complex), np.zeros(shapes.shape, complex)
    pole[rows], vec[:, rows] = poles[upper][cols], normalise_shapes(psi[:, upper])[:, cols]
    wn = np.abs(pole)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = pole_damping_ratio(pole)
    rest = np.setdiff1d(np.arange(n), rows)
    pole[rest], wn[rest], zeta[rest], vec[:, rest] = _real_pairs(
        share[rest][:, real], poles[real].real, normalise_shapes(psi[:, real].real))
    zeta[rigid] = np.nan
    kind = tuple("rigid-body" if rigid[k] else "under-damped" if k in rows else "overdamped"
                 for k in range(n))
    return Modes(lm.coordinates, wn / (2 * np.pi), shapes, pole.imag / (2 * np.pi),
                 frequency_hz, zeta, pole, vec, kind)


def generalized_eigh(C: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``C phi = w M phi`` for symmetric C and positive definite M, as LAPACK's sygv does
    it (Cholesky ``M = L L^T``, then ``eigh(L^-1 C L^-T)``), with numpy alone so that
    ``hopperid modes`` and the update need not import scipy.linalg (half a second).

    Parameters
    ----------
    C, M : ndarray, shape (n, n)
        Stiffness [N/m, N m/rad] and mass [kg, kg m^2] matrices.

    Returns
    -------
    w : ndarray, shape (n,)
        Eigenvalues ``omega^2`` [rad^2/s^2], ascending.
    phi : ndarray, shape (n, n)
        M-orthonormal shapes (columns): ``phi^T M phi = I``.
    """
    L = np.linalg.cholesky(M)
    A = np.linalg.solve(L, np.linalg.solve(L, C).T)
    w, y = np.linalg.eigh(0.5 * (A + A.T))
    return w, np.linalg.solve(L.T, y)


def undamped_frequency_hz(omega2: np.ndarray) -> np.ndarray:
    """Undamped natural frequencies ``sqrt(omega^2) / 2 pi`` [Hz] of the eigenvalues
    ``omega^2`` [rad^2/s^2] of :func:`generalized_eigh` (round-off below 0 taken as 0)."""
    return np.sqrt(np.clip(omega2, 0.0, None)) / (2 * np.pi)


def _assignment(cost: np.ndarray) -> np.ndarray:
    """Columns of the least-cost one-to-one assignment of rows to columns.

    When every row's cheapest column is a different one, that is the optimum (each row at
    its own minimum); otherwise the shortest-augmenting-path solver (:func:`assignment`).
    """
    cols = np.argmin(cost, axis=1)
    if np.unique(cols).size == cols.size:
        return cols
    return assignment(cost)[1]


def _pair(share: np.ndarray, frequency_hz: np.ndarray,
          poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Damped eigenvectors (columns of ``share``, their participation in each undamped
    mode) and the undamped modes (rows) they pair with, by participation and frequency."""
    if share.shape[1] == 0:
        return np.zeros(0, int), np.zeros(0, int)
    with np.errstate(divide="ignore"):
        distance = np.abs(np.log(np.abs(poles)[None, :] / (2 * np.pi * frequency_hz[:, None])))
    cost = (1.0 - share) + np.minimum(distance, 1e6)
    if cost.shape[0] == cost.shape[1]:
        return _assignment(cost), np.arange(cost.shape[0])
    rows, cols = assignment(cost)
    return cols, rows


def _real_pairs(share: np.ndarray, real_poles: np.ndarray, vectors: np.ndarray):
    """Pole, natural frequency, damping ratio and shape of modes without an under-damped pole.

    ``share[r, k]``: the participation of real pole ``k``'s vector in mode ``r`` (rows: the
    modes without an under-damped pole). Each mode takes the two real poles whose vectors
    it carries most:
    ``omega = sqrt(lambda_1 lambda_2)`` [rad/s], ``zeta = -(lambda_1 + lambda_2) / (2 omega)``
    (>= 1); its pole is the slower of the two (the one that dominates the response).
    """
    m = share.shape[0]
    if real_poles.size < 2 * m:
        raise ValueError(f"modal analysis: {real_poles.size} real poles for {m} modes "
                         "without an under-damped pole")
    if m == 0:
        return np.zeros(0, complex), np.zeros(0), np.zeros(0), np.zeros((vectors.shape[0], 0))
    _, cols = assignment(1.0 - np.repeat(share, 2, axis=0))
    pairs = real_poles[cols].reshape(m, 2)
    omega = np.sqrt(np.clip(pairs[:, 0] * pairs[:, 1], 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = -pairs.sum(axis=1) / (2.0 * omega)
    slow = pairs[np.arange(m), np.argmin(np.abs(pairs), axis=1)]
    return slow.astype(complex), omega, zeta, vectors[:, cols[::2]]


#: A mode against the operating band: :class:`hopperid.model.criterion.Verdict`.
Margin = Verdict


def resonance_margins(frequency_hz: np.ndarray, damping_ratio: np.ndarray,
                      band_hz: tuple[float, float] = (PAPER_OPERATING_HZ, PAPER_OPERATING_HZ),
                      required_ratio: float = 0.15,
                      settle_s: float | None = None) -> tuple[Margin, ...]:
    """Margins between natural frequencies and an operating frequency or band.

    The verdicts are :func:`hopperid.model.criterion.judge`'s, the one criterion of every
    output (docs/criterion.md): clear when ``required_ratio`` off the nearest band edge and
    the half-power band ``f (1 +- zeta)`` does not reach the band; settles when
    ``zeta 2 pi f >= ln 20 / settle_s``.

    Parameters
    ----------
    frequency_hz, damping_ratio : array_like, shape (n_modes,)
        Natural frequencies [Hz] and damping ratios.
    band_hz : (float, float)
        Operating band [Hz]; equal edges for one operating frequency (default the paper's
        50 rad/s = 7.96 Hz).
    required_ratio : float
        Separation required for a mode to count as clear, as a fraction of the nearest
        band edge (default 15 %).
    settle_s : float, optional
        Settling time to 5 % [s]; None: no settling requirement (every mode settles).

    A rigid-body (zero-frequency) or overdamped (``damping_ratio >= 1``) mode has no
    resonance: it is clear, and its statement says so.
    """
    lo, hi = sorted(float(v) for v in band_hz)
    return judge(frequency_hz, damping_ratio, Criterion((lo, hi), required_ratio, settle_s))


def mode_rows(modes: Modes) -> list[dict]:
    """A model's modes as results rows: ``mode`` (from 1), ``frequency_hz`` [Hz],
    ``damping_ratio`` [-] and ``shape`` (coordinate -> value)."""
    return [{"mode": k + 1, "frequency_hz": float(modes.frequency_hz[k]),
             "damping_ratio": float(modes.damping_ratio[k]),
             "shape": dict(zip(modes.coordinates, map(float, modes.shapes[:, k])))}
            for k in range(len(modes.frequency_hz))]


def margin_rows(margins: Sequence[Margin]) -> list[dict]:
    """Resonance margins as results rows: ``mode`` (from 1), ``frequency_hz`` [Hz],
    ``damping_ratio``, ``margin_hz`` [Hz], ``margin_ratio``, ``side``, ``clear``,
    ``statement``."""
    return [{"mode": k + 1, "frequency_hz": g.frequency_hz, "damping_ratio": g.damping_ratio,
             "margin_hz": g.margin_hz, "margin_ratio": g.margin_ratio, "side": g.side,
             "clear": g.clear, "statement": g.statement} for k, g in enumerate(margins)]


def summary_rows(lm: LinearModel, band_hz: tuple[float, float], required_ratio: float
                 ) -> tuple[list[dict], list[dict]]:
    """A model's mode rows (:func:`mode_rows`) and their resonance margins to the operating
    band [Hz] (:func:`margin_rows`), from one modal analysis."""
    modes = modal_analysis(lm)
    return mode_rows(modes), margin_rows(resonance_margins(
        modes.frequency_hz, modes.damping_ratio, band_hz, required_ratio))
