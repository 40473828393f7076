"""Stacked eigenproblems: the modes and pole gradients of several systems in one call.

Oracle: the closed-form poles of single-DOF oscillators ``m x'' + b x' + k x = 0``,
``lambda = -b / 2m + i sqrt(k/m - (b / 2m)^2)`` (under-damped) and the slower real root
``(-b + sqrt(b^2 - 4 m k)) / 2m`` (over-damped), and their derivatives by hand; and each
system solved alone (the same numbers, bit for bit).
"""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.design.problem import Criteria
from hopperid.design.robust import violations
from hopperid.model import get_parameter, read_model, set_parameters
from hopperid.model.criterion import Criterion, clearance_slack, condition_slacks, settle_slack
from hopperid.model.poles import condition_gradients, derivatives_of, mode_set, split_modes

from tests.design.test_design import MODEL, independent_modes

#: (m [kg], b [N s/m], k [N/m]): two under-damped oscillators and an over-damped one.
SYSTEMS = np.array([[2.0, 12.0, 8.0e3], [1.0, 3.0, 500.0], [1.0, 100.0, 500.0]])
#: Parameters: m, b, k, one that scales b and k together, one that moves nothing.
DM = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
DB = np.array([0.0, 1.0, 0.0, 1.0, 0.0])
DC = np.array([0.0, 0.0, 1.0, 1.0, 0.0])


def closed_form(m: float, b: float, k: float) -> tuple[complex, np.ndarray]:
    """The pole [rad/s] and its derivatives w.r.t. (m, b, k) by hand."""
    a = b / (2 * m)
    if k / m > a ** 2:
        w = np.sqrt(k / m - a ** 2)
        lam = complex(-a, w)
        d_m = complex(a / m, (-k / m ** 2 + 2 * a ** 2 / m) / (2 * w))
        d_b = complex(-1 / (2 * m), -a / (2 * m * w))
        d_k = complex(0.0, 1 / (2 * m * w))
    else:
        root = np.sqrt(b ** 2 - 4 * m * k)
        lam = (-b + root) / (2 * m)
        d_m, d_b, d_k = -k / (m * root) - lam / m, (-1 + b / root) / (2 * m), -1 / root
    return lam, np.array([d_m, d_b, d_k, d_b + d_k, 0.0])


def stacked(systems: np.ndarray):
    M, B, C = (systems[:, i].reshape(-1, 1, 1) for i in range(3))
    d = tuple(np.broadcast_to(x.reshape(1, -1, 1, 1), (len(systems), len(x), 1, 1))
              for x in (DM, DB, DC))
    return mode_set(M, B, C, d)


def test_stacked_poles_and_gradients_are_the_closed_form():
    modes = stacked(SYSTEMS)
    assert modes.poles.shape == (3, 1) and modes.dpoles.shape == (3, 1, 5)
    for s, (m, b, k) in enumerate(SYSTEMS):
        lam, grad = closed_form(m, b, k)
        np.testing.assert_allclose(modes.poles[s, 0], lam, rtol=1e-12)
        np.testing.assert_allclose(modes.dpoles[s, 0], grad, rtol=1e-9, atol=1e-15)
    assert modes.dpoles[2, 0].imag.max() == 0 and modes.decay_rate[2, 0] == -modes.poles[2, 0].real


@pytest.mark.parametrize("systems", [SYSTEMS[:2], SYSTEMS], ids=["under-damped", "mixed"])
def test_each_system_of_a_stack_is_the_system_alone(systems):
    modes = split_modes(stacked(systems))
    for s, one in enumerate(modes):
        alone = mode_set(*(systems[s, i].reshape(1, 1) for i in range(3)),
                         (DM.reshape(-1, 1, 1), DB.reshape(-1, 1, 1), DC.reshape(-1, 1, 1)))
        assert np.array_equal(one.poles, alone.poles)
        assert np.array_equal(one.dpoles, alone.dpoles)
        assert np.array_equal(condition_gradients(one), condition_gradients(alone))


def test_derivatives_keep_the_parameters_each_matrix_moves():
    d = derivatives_of(*(x.reshape(-1, 1, 1) for x in (DM, DB, DC)))
    assert d.count == 5
    assert [list(i) for i in d.moved] == [[0], [1, 3], [2, 3]]
    assert [x.shape for x in d.matrices] == [(1, 1, 1), (2, 1, 1), (2, 1, 1)]


def test_slacks_of_a_stack_are_those_of_each_system():
    modes = stacked(SYSTEMS)
    crit = Criterion((2.0, 3.0), 0.1, 1.5)
    for s, one in enumerate(split_modes(modes)):
        args = (one.frequency_hz, one.damping_ratio, crit)
        stacked_args = (modes.frequency_hz, modes.damping_ratio, crit)
        assert np.array_equal(condition_slacks(*stacked_args)[s], condition_slacks(*args))
        assert np.array_equal(clearance_slack(*stacked_args)[s], clearance_slack(*args))
        assert np.array_equal(settle_slack(*stacked_args)[s], settle_slack(*args))


@pytest.mark.parametrize("block", [1, 7, 250])
def test_monte_carlo_blocks_match_an_independent_eigen_solution(block, monkeypatch):
    """The sampled violations, whatever the block of stacked samples, against scipy's
    eigenvalues of each scaled model built by ``set_parameters``."""
    import hopperid.design.robust as robust

    monkeypatch.setattr(robust, "SAMPLE_BLOCK", block)
    model = read_model(MODEL)
    names = ("support.c_z", "support.b_z")
    factors = np.exp(0.3 * np.random.default_rng(7).standard_normal((20, 2)))
    criteria = Criteria((7.0, 10.0), 0.15, 2.5)
    got = violations(model, names, factors, criteria)
    start = np.array([get_parameter(model, n) for n in names])
    lo, hi = 7.0 * 0.85, 10.0 * 1.15
    for s, row in enumerate(factors):
        f, rate = independent_modes(set_parameters(model, dict(zip(names, start * row))))
        clear = np.max(np.minimum(np.log(f / lo), np.log(hi / f)))
        settle = np.max(np.log(np.log(20) / 2.5 / rate))
        np.testing.assert_allclose(got[s], [clear, settle], rtol=1e-9, atol=1e-12)


def test_two_dof_stack_sorts_each_system_by_frequency():
    """Two-mass chains of three stiffnesses: each system's modes sorted by ``|lambda|``,
    the same as alone and as the eigenvalues of ``M^-1 C`` (light damping)."""
    M = np.diag([1.0, 2.0])
    stack = []
    for k1, k2 in ((1e3, 4e3), (5e3, 2e2), (2e3, 2e3)):
        stack.append(np.array([[k1 + k2, -k2], [-k2, k2]]))
    C = np.array(stack)
    B = 1e-3 * C
    modes = mode_set(np.broadcast_to(M, C.shape), B, C)
    for s in range(3):
        alone = mode_set(M, B[s], C[s])
        assert np.array_equal(modes.poles[s], alone.poles)
        undamped = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, C[s])).real))
        np.testing.assert_allclose(np.abs(modes.poles[s]), undamped, rtol=1e-5)
