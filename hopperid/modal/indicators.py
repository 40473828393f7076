"""Modal indicators: MAC, MPC, MPD, and pairing of identified with reference modes.

References
----------
.. [1] R. J. Allemang, "The modal assurance criterion - twenty years of use and abuse",
   Sound and Vibration 37 (2003) 14-23.
.. [2] R. S. Pappa, K. B. Elliott, A. Schenk, "Consistent-mode indicator for the
   eigensystem realization algorithm", J. Guid. Control Dyn. 16 (1993) 852-858 (MPC).
.. [3] E. Reynders, J. Houbrechts, G. De Roeck, "Fully automated (operational) modal
   analysis", Mech. Syst. Signal Process. 29 (2012) 228-250 (MPD).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.model.assignment import assignment


def mac(phi_a: np.ndarray, phi_b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion matrix ``MAC[a, b]`` [-] between shape columns [1]_.

    The one MAC of hopperid (the modal, updating, experiment and review stages use it).

    Parameters
    ----------
    phi_a : ndarray, shape (n_dof,) or (n_dof, n_a)
        Shapes (columns, complex or real).
    phi_b : ndarray, shape (n_dof,) or (n_dof, n_b)
        Shapes (columns) at the same DOFs.

    Returns
    -------
    ndarray, shape (n_a, n_b)
        ``|a^H b|^2 / ((a^H a)(b^H b))``: 1 for collinear shapes, 0 against a zero shape.
    """
    a = np.asarray(phi_a, dtype=complex)
    b = np.asarray(phi_b, dtype=complex)
    a = a[:, None] if a.ndim == 1 else a
    b = b[:, None] if b.ndim == 1 else b
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"mac: shapes have {a.shape[0]} and {b.shape[0]} DOFs")
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, 0), np.sum(np.abs(b) ** 2, 0))
    return num / np.where(den > 0, den, np.inf)


def mpc(phi: np.ndarray) -> np.ndarray:
    """Modal phase collinearity [-] of each shape column (1 for a real mode) [2]_.

    Parameters
    ----------
    phi : ndarray, shape (n_dof,) or (n_dof, n_modes)
        Complex shapes (columns).
    """
    p = np.asarray(phi, dtype=complex)
    p = p[:, None] if p.ndim == 1 else p
    sxx = np.sum(p.real**2, 0)
    syy = np.sum(p.imag**2, 0)
    sxy = np.sum(p.real * p.imag, 0)
    den = (sxx + syy) ** 2
    out = ((sxx - syy) ** 2 + 4 * sxy**2) / np.where(den > 0, den, np.inf)
    return out if np.ndim(phi) > 1 else out[0]


def mpd(phi: np.ndarray) -> np.ndarray:
    """Mean phase deviation [deg] of each shape column (0 for a real mode) [3]_.

    The magnitude-weighted mean angle between each component and the best straight
    line through the components in the complex plane.

    Parameters
    ----------
    phi : ndarray, shape (n_dof,) or (n_dof, n_modes)
        Complex shapes (columns).
    """
    p = np.asarray(phi, dtype=complex)
    single = p.ndim == 1
    p = p[:, None] if single else p
    out = np.empty(p.shape[1])
    for k in range(p.shape[1]):
        col = p[:, k]
        _, _, vt = np.linalg.svd(np.stack([col.real, col.imag], axis=1), full_matrices=False)
        direction = vt[0, 0] + 1j * vt[0, 1]
        mag = np.abs(col)
        cosang = np.abs((col * np.conj(direction)).real) / np.where(mag > 0, mag, np.inf)
        ang = np.degrees(np.arccos(np.clip(cosang, 0.0, 1.0)))
        out[k] = np.sum(mag * ang) / max(np.sum(mag), np.finfo(float).tiny)
    return out[0] if single else out


@dataclass(frozen=True, eq=False)
class ModePairing:
    """Pairs of identified and reference modes matched by MAC.

    Attributes
    ----------
    identified, reference : ndarray of int
        Indices of paired modes (same length).
    mac : ndarray
        MAC of each pair [-].
    not_observed : ndarray of int
        Reference modes with no identified partner at ``MAC >= min_mac``.
    unmatched : ndarray of int
        Identified modes with no reference partner.
    """

    identified: np.ndarray
    reference: np.ndarray
    mac: np.ndarray
    not_observed: np.ndarray
    unmatched: np.ndarray


def pair_modes(identified: np.ndarray, reference: np.ndarray,
               min_mac: float = 0.5) -> ModePairing:
    """Pair identified shapes with reference shapes by MAC (Hungarian assignment).

    Parameters
    ----------
    identified : ndarray, shape (n_dof, n_id)
        Identified shapes (columns).
    reference : ndarray, shape (n_dof, n_ref)
        Reference (e.g. model) shapes at the same DOFs.
    min_mac : float
        Pairs below this MAC are dropped; their reference modes are "not observed".

    Returns
    -------
    ModePairing
    """
    M = mac(identified, reference)
    rows, cols = assignment(-M)
    keep = M[rows, cols] >= min_mac
    rows, cols = rows[keep], cols[keep]
    return ModePairing(
        identified=rows, reference=cols, mac=M[rows, cols],
        not_observed=np.setdiff1d(np.arange(M.shape[1]), cols),
        unmatched=np.setdiff1d(np.arange(M.shape[0]), rows))
