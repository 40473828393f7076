"""The least-cost one-to-one assignment of rows to columns, with numpy only.

Mode pairing (model modes with undamped ones, identified with model modes, modes before
and after an update) solves small assignment problems; ``scipy.optimize`` would cost
commands such as ``hopperid identify`` a third of a second to import for them. This is
the algorithm of ``scipy.optimize.linear_sum_assignment`` (the shortest augmenting path
of Jonker and Volgenant in Crouse's form [1]_), run in the same order with the same tie
rule, so that it returns scipy's pairs.

References
----------
.. [1] D. F. Crouse, "On implementing 2D rectangular assignment algorithms", IEEE
   Transactions on Aerospace and Electronic Systems 52 (2016) 1679-1696.
"""

from __future__ import annotations

import numpy as np

from hopperid.errors import HopperidError


class AssignmentError(HopperidError, ValueError):
    """A cost matrix without a finite assignment."""


def _shortest_path(cost: np.ndarray, u: np.ndarray, v: np.ndarray, row4col: np.ndarray,
                   start: int) -> tuple[int, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Shortest augmenting path from row ``start``: sink column, its reduced cost, the
    path's predecessor rows, the rows and columns scanned and the columns' path costs."""
    n_r, n_c = cost.shape
    path, shortest = np.full(n_c, -1), np.full(n_c, np.inf)
    rows_seen, cols_seen = np.zeros(n_r, bool), np.zeros(n_c, bool)
    remaining = list(range(n_c - 1, -1, -1))
    i, low = start, 0.0
    while True:
        rows_seen[i] = True
        cand = np.array(remaining)
        reduced = low + cost[i, cand] - u[i] - v[cand]
        better = reduced < shortest[cand]
        path[cand[better]], shortest[cand[better]] = i, reduced[better]
        s, free = shortest[cand], row4col[cand] == -1
        best = s.min()
        if not np.isfinite(best):
            raise AssignmentError("assignment: no finite assignment of rows to columns")
        # scipy's scan: the first minimum, replaced by each later equal one that ends a path
        at = np.flatnonzero(s == best)
        ends = at[1:][free[at[1:]]]
        index = int(ends[-1]) if ends.size else int(at[0])
        low, j = float(best), int(cand[index])
        cols_seen[j] = True
        remaining[index] = remaining[-1]
        remaining.pop()
        if row4col[j] == -1:
            return j, low, path, rows_seen, cols_seen, shortest
        i = int(row4col[j])


def assignment(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the least-cost assignment (``linear_sum_assignment(cost)``).

    Parameters
    ----------
    cost : ndarray, shape (n_rows, n_cols)
        Cost of pairing each row with each column [-]; ``inf`` forbids a pair.

    Returns
    -------
    rows, cols : ndarray of int, shape (min(n_rows, n_cols),)
        The pairs ``(rows[k], cols[k])``, ``rows`` ascending.

    Raises
    ------
    AssignmentError
        If the cost has NaN or ``-inf`` entries or no finite assignment exists.
    """
    cost = np.asarray(cost, dtype=float)
    if cost.ndim != 2 or np.isnan(cost).any() or np.isneginf(cost).any():
        raise AssignmentError(f"assignment: need a 2-D cost without NaN or -inf, got shape "
                              f"{cost.shape}")
    if cost.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    transpose = cost.shape[1] < cost.shape[0]
    c = cost.T if transpose else cost
    n_r, n_c = c.shape
    u, v = np.zeros(n_r), np.zeros(n_c)
    col4row, row4col = np.full(n_r, -1), np.full(n_c, -1)
    for row in range(n_r):
        j, low, path, rows_seen, cols_seen, shortest = _shortest_path(c, u, v, row4col, row)
        u[row] += low
        others = rows_seen.copy()
        others[row] = False
        u[others] += low - shortest[col4row[others]]
        v[cols_seen] -= low - shortest[cols_seen]
        while True:
            i = int(path[j])
            row4col[j] = i
            col4row[i], j = j, int(col4row[i])
            if i == row:
                break
    if transpose:
        order = np.argsort(col4row)
        return col4row[order], order
    return np.arange(n_r), col4row
