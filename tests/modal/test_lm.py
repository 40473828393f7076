"""The Levenberg-Marquardt solver: a linear problem (the oracle: numpy's least squares),
a seeded damped-cosine fit against scipy's ``least_squares(method="lm", x_scale="jac")``
(same minimum, same evaluations), Rosenbrock's minimum (1, 1) and the evaluation limit."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from hopperid.modal.lm import levenberg_marquardt

T = np.linspace(0.0, 4.0, 50)
Y = 2.5 * np.exp(-1.3 * T) * np.cos(3 * T + 0.4) + 0.01 * np.random.default_rng(0).standard_normal(T.size)


def cosine(x):
    return x[0] * np.exp(-x[1] * T) * np.cos(x[2] * T + x[3]) - Y


def cosine_jac(x):
    e, c, s = np.exp(-x[1] * T), np.cos(x[2] * T + x[3]), np.sin(x[2] * T + x[3])
    return np.column_stack([e * c, -T * x[0] * e * c, -T * x[0] * e * s, -x[0] * e * s])


def test_linear_problem_is_numpys_least_squares():
    rng = np.random.default_rng(3)
    A, b = rng.standard_normal((40, 5)), rng.standard_normal(40)
    fit = levenberg_marquardt(lambda x: A @ x - b, lambda x: A, np.zeros(5), max_nfev=50)
    assert np.allclose(fit.x, np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-10, atol=1e-12)
    assert fit.status in (1, 2, 3, 4) and fit.cost == pytest.approx(0.5 * np.sum(fit.fun ** 2))


@pytest.mark.parametrize("x0", [(2.0, 1.0, 2.8, 0.0), (1.0, 0.5, 3.3, 1.0)])
def test_damped_cosine_as_scipy(x0):
    ref = least_squares(cosine, np.array(x0), jac=cosine_jac, method="lm", x_scale="jac", max_nfev=60)
    fit = levenberg_marquardt(cosine, cosine_jac, np.array(x0), max_nfev=60)
    assert np.allclose(fit.x, ref.x, rtol=1e-9)
    assert fit.nfev == ref.nfev and fit.cost == pytest.approx(ref.cost, rel=1e-12)
    assert np.allclose(fit.jac, cosine_jac(fit.x)) and np.allclose(fit.fun, cosine(fit.x))
    assert abs(fit.x[2] - 3) < 0.03 and abs(fit.x[1] - 1.3) < 0.03   # the seeded truth, 1 % noise


def test_rosenbrock_and_the_evaluation_limit():
    def f(x):
        return np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]])

    def j(x):
        return np.array([[-20 * x[0], 10.0], [-1.0, 0.0]])

    assert np.allclose(levenberg_marquardt(f, j, np.array([-1.2, 1.0]), max_nfev=100).x, [1, 1])
    short = levenberg_marquardt(f, j, np.array([-1.2, 1.0]), max_nfev=3)
    assert short.nfev == 3 and short.status == 0


def test_blockwise_factorization_is_the_svd_of_the_scaled_jacobian():
    # over several row blocks (the refinement's Jacobians are tall): the singular values,
    # the right vectors' span and s U^T f that the steps use, as one SVD of J / diag gives
    from hopperid.modal.lm import BLOCK_ROWS, _decomposed

    rng = np.random.default_rng(7)
    J = rng.standard_normal((2 * BLOCK_ROWS + 123, 6)) * [1, 10, 1e-3, 5, 1, 1e2]
    diag, f = np.abs(rng.standard_normal(6)) + 0.5, rng.standard_normal(J.shape[0])
    s, Vt, b = _decomposed(J, diag, f)
    U0, s0, Vt0 = np.linalg.svd(J / diag, full_matrices=False)
    np.testing.assert_allclose(s, s0, rtol=1e-12)
    np.testing.assert_allclose(Vt.T * (b / s ** 2), Vt0.T * (s0 * (U0.T @ f) / s0 ** 2),
                               rtol=1e-9, atol=1e-13)   # each direction's Gauss-Newton share
