"""Mode shapes: from residues, normalisation, and mapping onto generalized coordinates."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.model.modes import shape_scale


def normalise_shape(shape: np.ndarray) -> tuple[np.ndarray, complex]:
    """Unit-normalise a complex shape and rotate its largest component real positive
    (:func:`hopperid.model.modes.shape_scale`; a zero shape is left as it is).

    Returns
    -------
    shape : ndarray
        The normalised shape.
    factor : complex
        ``normalised = factor * shape``.
    """
    s = np.asarray(shape, dtype=complex)
    scale = shape_scale(s[:, None])[0]
    return s / scale, complex(1.0 / scale)


def shape_from_residue(residue: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rank-one split ``R[output, input] ~ shape participation^T`` of one mode's residues.

    Returns
    -------
    shape : ndarray, shape (n_out,)
        Normalised as in :func:`normalise_shape`.
    participation : ndarray, shape (n_in,)
        Complex participation such that ``shape[:, None] * participation[None, :]`` is
        the best rank-one approximation of the residue matrix.
    """
    U, S, Vh = np.linalg.svd(np.asarray(residue, dtype=complex), full_matrices=False)
    shape, factor = normalise_shape(U[:, 0])
    return shape, S[0] * Vh[0] / factor


def shapes_to_coordinates(shapes: np.ndarray, T: np.ndarray, coordinates: Sequence[str],
                          names: Sequence[str]) -> np.ndarray:
    """Least-squares generalized-coordinate shapes from shapes at sensor DOFs.

    Solves ``shapes = T[:, asked] @ q_shapes`` in the least-squares sense.

    Parameters
    ----------
    shapes : ndarray, shape (n_sensor_dofs, n_modes)
        Shapes at the sensor DOFs (complex or real).
    T : ndarray, shape (n_sensor_dofs, n_coordinates)
        Linear map ``sensor_dofs = T @ q`` (rigid-body kinematics of the model).
    coordinates : sequence of str
        Coordinates to resolve, a subset of ``names``.
    names : sequence of str
        Names of the columns of ``T`` (e.g. ``x1 y1 z1 theta_x1 ...``).

    Returns
    -------
    ndarray, shape (len(coordinates), n_modes)
        Shapes in the asked coordinates.

    Raises
    ------
    IdentificationError
        If the shapes and ``T`` disagree in size, a coordinate is unknown, or ``T``
        restricted to the asked coordinates is rank deficient (the message names the
        coordinates that cannot be resolved).
    """
    shapes = np.asarray(shapes)
    shapes = shapes[:, None] if shapes.ndim == 1 else shapes
    T = np.asarray(T, dtype=float)
    names = list(names)
    if T.ndim != 2 or T.shape[1] != len(names):
        raise IdentificationError(
            f"shapes_to_coordinates: T has shape {T.shape}, names has {len(names)} entries")
    if shapes.shape[0] != T.shape[0]:
        raise IdentificationError(
            f"shapes_to_coordinates: shapes have {shapes.shape[0]} DOFs, T has {T.shape[0]}")
    unknown = [c for c in coordinates if c not in names]
    if unknown:
        raise IdentificationError(f"shapes_to_coordinates: unknown coordinates {unknown}")
    cols = [names.index(c) for c in coordinates]
    Ta = T[:, cols]
    _check_rank(Ta, list(coordinates))
    return np.linalg.lstsq(Ta, shapes, rcond=None)[0]


def _check_rank(Ta: np.ndarray, coordinates: list[str]) -> None:
    """Raise naming the coordinates outside the column space resolved by the sensors."""
    n = Ta.shape[1]
    if n == 0:
        raise IdentificationError("shapes_to_coordinates: no coordinates asked")
    _, s, Vh = np.linalg.svd(Ta, full_matrices=True)
    tol = max(Ta.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0) * 1e3
    rank = int(np.sum(s > tol))
    if rank == n:
        return
    null = Vh[rank:].T  # (n, n - rank): combinations the sensors do not see
    weight = np.sum(null**2, axis=1)
    bad = [c for c, wgt in zip(coordinates, weight) if wgt > 1e-6]
    raise IdentificationError(
        f"shapes_to_coordinates: too few sensors for the shapes asked: T has rank {rank} "
        f"< {n} coordinates; cannot resolve {bad} (need independent sensor readings)")
