"""Automatic selection of physical poles from a stabilization diagram (no GUI).

Stable poles (frequency, damping and participation vector stable across orders) with a
damping ratio in ``damping_range`` are clustered hierarchically (average linkage) on the
distance ``|df| / f + |d zeta| + (1 - MAC)`` of frequency, damping ratio and participation
vector; clusters with at least ``min_stable`` poles are modes, reported as mean and
standard deviation over the cluster. ``near_hz`` overrides the automatic choice: for each
given frequency the cluster (of any size) nearest to it is returned.

References
----------
.. [1] E. Reynders, J. Houbrechts, G. De Roeck, "Fully automated (operational) modal
   analysis", Mech. Syst. Signal Process. 29 (2012) 228-250.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal.indicators import mac
from hopperid.modal.linkage import average_linkage_clusters
from hopperid.modal.results import RejectedCandidate, StabilizationDiagram


@dataclass(frozen=True, eq=False)
class PoleSelection:
    """Poles chosen from a stabilization diagram.

    Attributes
    ----------
    poles_rad_s : ndarray, shape (n_modes,)
        Representative pole of each cluster (the member nearest the cluster median)
        [rad/s], ascending frequency.
    frequency_hz, frequency_std_hz : ndarray
        Mean and standard deviation of the natural frequency over the cluster [Hz].
    damping_ratio, damping_ratio_std : ndarray
        Mean and standard deviation of the damping ratio over the cluster [-].
    participation : ndarray, shape (n_inputs, n_modes)
        Participation vector of each representative pole.
    n_stable : ndarray of int
        Cluster sizes.
    rejected : tuple of RejectedCandidate
        Clusters not taken, with the reason.
    """

    poles_rad_s: np.ndarray
    frequency_hz: np.ndarray
    frequency_std_hz: np.ndarray
    damping_ratio: np.ndarray
    damping_ratio_std: np.ndarray
    participation: np.ndarray
    n_stable: np.ndarray
    rejected: tuple[RejectedCandidate, ...]


def _distance(f: np.ndarray, z: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Symmetric distance matrix between candidate poles."""
    df = np.abs(f[:, None] - f[None, :]) / np.maximum(f[:, None], f[None, :])
    dz = np.abs(z[:, None] - z[None, :])
    D = df + dz + (1.0 - mac(L, L))
    np.fill_diagonal(D, 0.0)
    return np.clip((D + D.T) / 2, 0, None)


def _clusters(flat: dict[str, np.ndarray], keep: np.ndarray, cluster_tol: float
              ) -> list[np.ndarray]:
    """Indices (into ``flat``) of each cluster of the kept poles."""
    idx = np.flatnonzero(keep)
    if idx.size == 0:
        return []
    if idx.size == 1:
        return [idx]
    D = _distance(flat["frequency_hz"][idx], flat["damping_ratio"][idx],
                  flat["participation"][:, idx])
    labels = average_linkage_clusters(D, cluster_tol)
    return [idx[labels == lab] for lab in np.unique(labels)]


def _summary(flat: dict[str, np.ndarray], members: np.ndarray) -> dict[str, float | int]:
    f, z = flat["frequency_hz"][members], flat["damping_ratio"][members]
    rep = members[np.argmin(np.abs(f - np.median(f)) / np.median(f)
                            + np.abs(z - np.median(z)))]
    return {"rep": int(rep), "f": float(f.mean()), "fs": float(f.std(ddof=1)) if f.size > 1
            else float("nan"), "z": float(z.mean()),
            "zs": float(z.std(ddof=1)) if z.size > 1 else float("nan"), "n": int(f.size)}


def select_poles(diagram: StabilizationDiagram, *, near_hz: Sequence[float] | None = None,
                 min_stable: int | None = None, cluster_tol: float = 0.02,
                 damping_range: tuple[float, float] = (0.0, 0.3)) -> PoleSelection:
    """Physical poles from a stabilization diagram by clustering stable poles.

    Parameters
    ----------
    diagram : StabilizationDiagram
        Poles per order with stability flags.
    near_hz : sequence of float, optional
        Manual override: return, for each frequency [Hz], the cluster nearest to it
        (any size; falls back to all poles when no stable pole is near).
    min_stable : int, optional
        Smallest cluster reported as a mode; default ``max(3, n_orders // 6)``.
    cluster_tol : float
        Cut-off of the average-linkage distance ``|df|/f + |d zeta| + 1 - MAC`` [-].
    damping_range : (float, float)
        Open interval of admissible damping ratios [-].

    Returns
    -------
    PoleSelection
    """
    if min_stable is None:
        min_stable = max(3, len(diagram.orders) // 6)
    flat = diagram.flattened()
    damp_ok = (flat["damping_ratio"] > damping_range[0]) & \
        (flat["damping_ratio"] < damping_range[1])
    groups = [_summary(flat, m) for m in _clusters(flat, flat["stable"] & damp_ok,
                                                   cluster_tol)]
    if near_hz is not None:
        return _override(flat, groups, near_hz, damp_ok, cluster_tol)
    chosen = [g for g in groups if g["n"] >= min_stable]
    rejected = tuple(RejectedCandidate(g["f"], g["z"], g["n"],
                                       f"only {g['n']} stable poles (< {min_stable})")
                     for g in groups if g["n"] < min_stable)
    return _selection(flat, chosen, rejected)


def _override(flat: dict[str, np.ndarray], groups: list[dict], near_hz: Sequence[float],
              damp_ok: np.ndarray, cluster_tol: float) -> PoleSelection:
    """For each asked frequency, the nearest stable cluster (or nearest pole cluster)."""
    chosen = []
    for f0 in near_hz:
        pool = groups if groups else []
        near = [g for g in pool if abs(g["f"] - f0) / f0 < 0.05]
        if not near:  # no stable cluster near: cluster every admissible pole instead
            near = [_summary(flat, m) for m in _clusters(flat, damp_ok, cluster_tol)]
            near = [g for g in near if abs(g["f"] - f0) / f0 < 0.05]
        if not near:
            raise IdentificationError(
                f"select_poles: no pole within 5 % of near_hz={f0:g} Hz")
        chosen.append(min(near, key=lambda g: (abs(g["f"] - f0), -g["n"])))
    unique = {g["rep"]: g for g in chosen}
    return _selection(flat, list(unique.values()), ())


def _selection(flat: dict[str, np.ndarray], chosen: list[dict],
               rejected: tuple[RejectedCandidate, ...]) -> PoleSelection:
    chosen = sorted(chosen, key=lambda g: g["f"])
    rep = np.array([g["rep"] for g in chosen], dtype=int)
    n_in = flat["participation"].shape[0]
    return PoleSelection(
        poles_rad_s=flat["pole"][rep],
        frequency_hz=np.array([g["f"] for g in chosen]),
        frequency_std_hz=np.array([g["fs"] for g in chosen]),
        damping_ratio=np.array([g["z"] for g in chosen]),
        damping_ratio_std=np.array([g["zs"] for g in chosen]),
        participation=flat["participation"][:, rep] if rep.size else np.zeros((n_in, 0)),
        n_stable=np.array([g["n"] for g in chosen], dtype=int),
        rejected=rejected)
