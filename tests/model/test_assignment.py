"""The assignment solver: hand-worked optima (the oracle), scipy's
``linear_sum_assignment`` pairs on random, tied, rectangular and forbidden costs."""

import itertools

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from hopperid.model.assignment import AssignmentError, assignment


def brute_force(cost: np.ndarray) -> float:
    """Least total cost over every one-to-one assignment (rows <= columns)."""
    n_r, n_c = cost.shape
    return min(sum(cost[r, c] for r, c in zip(range(n_r), cols))
               for cols in itertools.permutations(range(n_c), n_r))


def test_hand_worked():
    # each row's cheapest column is column 0; the optimum is 1 + 2 + 3 = 6 on the diagonal
    cost = np.array([[1.0, 5.0, 9.0], [0.5, 2.0, 9.0], [0.5, 9.0, 3.0]])
    rows, cols = assignment(cost)
    assert rows.tolist() == [0, 1, 2] and cols.tolist() == [0, 1, 2]
    assert brute_force(cost) == 6.0
    # a wide cost: the two rows take the two cheap columns of three
    rows, cols = assignment(np.array([[4.0, 1.0, 3.5], [2.0, 0.0, 6.0]]))  # 1 + 2 < 3.5 + 0
    assert cols.tolist() == [1, 0]


@pytest.mark.parametrize("seed", range(60))
def test_equals_scipy_and_the_optimum(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(k) for k in rng.integers(1, 7, 2))
    cost = rng.integers(0, 3, shape).astype(float) if seed % 2 else rng.standard_normal(shape)
    if seed % 5 == 0:
        cost[0, 0] = np.inf
    rows, cols = assignment(cost)
    ref = linear_sum_assignment(cost)
    assert np.array_equal(rows, ref[0]) and np.array_equal(cols, ref[1])
    square = cost if shape[0] <= shape[1] else cost.T
    assert cost[rows, cols].sum() == pytest.approx(brute_force(square))


def test_errors_named():
    with pytest.raises(AssignmentError, match="without NaN or -inf"):
        assignment(np.array([[np.nan, 1.0]]))
    with pytest.raises(AssignmentError, match="no finite assignment"):
        assignment(np.array([[np.inf, np.inf], [1.0, 2.0]]))
    assert assignment(np.zeros((0, 3)))[0].size == 0
