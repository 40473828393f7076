"""Average-linkage (UPGMA) clustering cut at a distance, with numpy only.

The pole selection's clustering without ``scipy.cluster`` and ``scipy.spatial`` (about
0.7 s of start-up each): the same algorithm as ``scipy.cluster.hierarchy.linkage(D,
method="average")`` followed by ``fcluster(Z, t, criterion="distance")``, step for step
(the nearest-neighbour chain of Murtagh [1]_, as scipy and fastcluster run it, its ties
broken the same way, and fcluster's numbering of the flat clusters), so that the clusters
and their order are scipy's.

References
----------
.. [1] F. Murtagh, "A survey of recent advances in hierarchical clustering algorithms",
   The Computer Journal 26 (1983) 354-359.
.. [2] D. Müllner, "Modern hierarchical, agglomerative clustering algorithms",
   arXiv:1109.2378 (2011).
"""

from __future__ import annotations

import numpy as np

from hopperid.errors import IdentificationError


def _nearest(D: np.ndarray, active: np.ndarray, x: int, previous: int | None) -> int:
    """Nearest active cluster to ``x``; ``previous`` (the chain's last) wins a tie."""
    row = np.where(active, D[x], np.inf)
    row[x] = np.inf
    y = int(np.argmin(row))
    if previous is not None and not row[y] < D[x, previous]:
        return previous
    return y


def _nn_chain(D: np.ndarray) -> np.ndarray:
    """Merges ``(x, y, distance, size)`` in the order the chain finds them, ``x < y`` the
    points that represent the two clusters (the merged one is kept at ``y``)."""
    n = D.shape[0]
    D = D.copy()
    size = np.ones(n)
    Z = np.empty((n - 1, 4))
    chain: list[int] = []
    for k in range(n - 1):
        if not chain:
            chain.append(int(np.flatnonzero(size > 0)[0]))
        while True:
            x = chain[-1]
            previous = chain[-2] if len(chain) > 1 else None
            y = _nearest(D, size > 0, x, previous)
            if y == previous:
                break
            chain.append(y)
        del chain[-2:]
        x, y = min(x, y), max(x, y)
        nx, ny, d = size[x], size[y], D[x, y]
        Z[k] = x, y, d, nx + ny
        size[x], size[y] = 0.0, nx + ny
        new = (nx * D[x] + ny * D[y]) / (nx + ny)
        keep = size > 0
        keep[y] = False
        D[y, keep] = D[keep, y] = new[keep]
    return Z


def _relabel(Z: np.ndarray, n: int) -> np.ndarray:
    """Merges sorted by distance (stable), clusters numbered as scipy's linkage matrix:
    point ``i`` is ``i``, the cluster of merge ``k`` is ``n + k``, smaller child first."""
    Z = Z[np.argsort(Z[:, 2], kind="mergesort")]
    parent = np.arange(2 * n - 1)

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    for k in range(n - 1):
        a, b = sorted((find(int(Z[k, 0])), find(int(Z[k, 1]))))
        Z[k, 0], Z[k, 1] = a, b
        parent[a] = parent[b] = n + k
    return Z


def _flat_labels(Z: np.ndarray, n: int, cutoff: float) -> np.ndarray:
    """fcluster's ``criterion="distance"`` labels (1, 2, ...): a pre-order walk from the
    root; a subtree whose largest merge distance is ``<= cutoff`` is one cluster."""
    top = np.empty(n - 1)
    for k in range(n - 1):
        kids = [top[int(c) - n] for c in Z[k, :2] if c >= n]
        top[k] = max([Z[k, 2], *kids])
    labels = np.zeros(n, dtype=int)
    count, leader = 0, -1
    stack, visited = [2 * n - 2], set()
    while stack:
        root = stack[-1] - n
        left, right = int(Z[root, 0]), int(Z[root, 1])
        if leader == -1 and top[root] <= cutoff:
            leader, count = root, count + 1
        pending = [c for c in (left, right) if c >= n and c not in visited]
        if pending:
            visited.add(pending[0])
            stack.append(pending[0])
            continue
        for leaf in (c for c in (left, right) if c < n):
            count += leader == -1
            labels[leaf] = count
        if leader == root:
            leader = -1
        stack.pop()
    return labels


def average_linkage_clusters(D: np.ndarray, cutoff: float) -> np.ndarray:
    """Flat clusters of average linkage cut at ``cutoff``: labels 1, 2, ... per point.

    Parameters
    ----------
    D : ndarray, shape (n, n)
        Symmetric distances between the points, zero diagonal [-].
    cutoff : float
        Largest average-linkage distance within a cluster [-].

    Returns
    -------
    ndarray of int, shape (n,)
        Cluster label of each point, numbered as ``scipy.cluster.hierarchy.fcluster``.
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != D.shape[1] or not np.all(np.isfinite(D)):
        raise IdentificationError(f"average_linkage_clusters: need a finite square distance "
                                  f"matrix, got shape {D.shape}")
    n = D.shape[0]
    if n == 1:
        return np.ones(1, dtype=int)
    return _flat_labels(_relabel(_nn_chain(D), n), n, cutoff)
