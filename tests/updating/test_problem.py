"""The objective, its analytic Jacobian and the input checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hopperid.errors import ParameterError, UpdateError
from hopperid.model import assemble, set_parameters
from hopperid.model.sensors import specific_force_frf
from hopperid.updating import FitOptions, build_problem, free_parameters, frf_residuals, \
    residuals, update_model
from hopperid.updating.problem import linear_model, predict
from tests.updating.synthetic import TRUE_SHARED, measured, named, nominal_model, true_model

FREE = [*TRUE_SHARED, "hopper.m", "hopper.J_yy", "support.3.b_x"]


@pytest.fixture(scope="module")
def tests_small():
    rng = np.random.default_rng(3)
    f = np.arange(3.0, 30.0, 0.25)
    model = true_model()
    return [measured(model, "magnet", rng, f), measured(model, "hammer", rng, f[::2])]


def test_jacobian_matches_central_differences(tests_small):
    free = [n for n in FREE if n != "support.b_x"]
    problem = build_problem(nominal_model(), tests_small, free)
    theta = problem.theta0 + 0.05 * np.sin(np.arange(len(free)))
    _, jac = residuals(problem, theta)
    for k in range(len(free)):
        step = np.zeros_like(theta)
        step[k] = 1e-6
        fd = (residuals(problem, theta + step, False)[0]
              - residuals(problem, theta - step, False)[0]) / 2e-6
        assert np.linalg.norm(fd - jac[:, k]) < 1e-6 * np.linalg.norm(jac[:, k]), free[k]


def test_jacobian_with_gains_and_delays_matches_central_differences(tests_small):
    tests = [named(t) for t in tests_small]
    problem = build_problem(nominal_model(), tests, ["support.c_x", "rod.b"], tolerances=True)
    theta = problem.theta0 + 0.05 * np.cos(np.arange(problem.theta0.size))
    _, jac = residuals(problem, theta)
    assert jac.shape[1] == 2 + 18 + 6
    for k in range(jac.shape[1]):
        step = np.zeros_like(theta)
        step[k] = 1e-6
        fd = (residuals(problem, theta + step, False)[0]
              - residuals(problem, theta - step, False)[0]) / 2e-6
        assert np.linalg.norm(fd - jac[:, k]) < 1e-6 * np.linalg.norm(jac[:, k]), k


def test_normal_equations_are_the_jacobians(tests_small):
    from hopperid.updating.normal import all_normal_equations

    tests = [named(t) for t in tests_small]
    free = ["support.c_x", "rod.b", {"name": "rod.c", "prior_mean": 9e4, "prior_std": 1e4}]
    problem = build_problem(nominal_model(), tests, free, tolerances=True, regularization=0.1)
    theta = problem.theta0 + 0.05 * np.sin(np.arange(problem.theta0.size))
    r, jac = residuals(problem, theta)
    r2, a, b = all_normal_equations(problem, theta)
    np.testing.assert_array_equal(r2, r)
    np.testing.assert_allclose(a, jac.T @ jac, rtol=1e-12, atol=1e-12 * np.abs(a).max())
    np.testing.assert_allclose(b, jac.T @ r, rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_fit_keeps_the_residuals_and_information_of_its_result(tests_small):
    # the solver's normal equations reuse each evaluation's kept predictions, and the fit's
    # end the residuals and J^T J of its iterate: they must be the returned theta's
    from hopperid.updating.fit import fit

    tests = [named(t) for t in tests_small]
    problem = build_problem(nominal_model(), tests, ["support.c_x", "rod.c", "rod.b"],
                            tolerances=True)
    for evaluations in (1, 4, 40):
        quick, full = (fit(problem, evaluations, jacobian=j) for j in (False, True))
        np.testing.assert_array_equal(quick.theta, full.theta)
        r, jac = residuals(problem, quick.theta)
        r = r[:full.n_residuals]
        rank = np.linalg.matrix_rank(jac[:len(r)])
        assert quick.residual_variance == pytest.approx(r @ r / (len(r) - rank), rel=1e-12)
        assert full.residual_variance == pytest.approx(quick.residual_variance, rel=1e-12)
        np.testing.assert_array_equal(full.frf_jacobian, jac[:len(r)])


def test_prediction_is_the_model_sensor_frf(tests_small):
    problem = build_problem(nominal_model(), tests_small, ["support.c_x", "rod.b"])
    theta = np.log([31e3, 2.0])
    lm = assemble(set_parameters(nominal_model(), {"support.c_x": 31e3, "rod.b": 2.0}))
    for test, arrays in zip(tests_small, problem.tests):
        expected = specific_force_frf(lm, test.frequency_hz, test.inputs, test.sensors)
        got = predict(linear_model(problem, theta), arrays)[0]
        np.testing.assert_allclose(np.moveaxis(got, 0, -1), expected, rtol=1e-9,
                                   atol=1e-12 * np.abs(expected).max())


def test_kept_predictions_are_each_problem_s_own(tests_small):
    # the kept predictions serve the same lines and model at the same ln p under other
    # weights, and nothing else: two models, more thetas than are kept, reweighted tests
    from hopperid.updating.problem import KEPT_PREDICTIONS, predictions

    models = (nominal_model(), true_model())
    problems = [build_problem(m, tests_small, ["support.c_x", "rod.b"]) for m in models]
    thetas = [np.log([31e3 + 1e3 * k, 2.0]) for k in range(KEPT_PREDICTIONS + 1)]
    for _ in range(2):
        for theta in thetas:
            for model, problem in zip(models, problems):
                values = {"support.c_x": float(np.exp(theta[0])), "rod.b": 2.0}
                lm = assemble(set_parameters(model, values))
                for test, (h, _, _) in zip(tests_small, predictions(problem, theta)):
                    expected = specific_force_frf(lm, test.frequency_hz, test.inputs,
                                                  test.sensors)
                    np.testing.assert_allclose(np.moveaxis(h, 0, -1), expected, rtol=1e-9,
                                               atol=1e-12 * np.abs(expected).max())
    reweighted = replace(problems[0], tests=tuple(replace(a, weight=2 * a.weight)
                                                  for a in problems[0].tests))
    kept = predictions(problems[0], thetas[-1])
    assert predictions(reweighted, thetas[-1]) is kept
    with pytest.raises(ValueError, match="read-only"):
        kept[0][0][0] = 0.0


def test_residuals_at_truth_are_unit_normal(tests_small):
    problem = build_problem(nominal_model(), tests_small, list(TRUE_SHARED))
    r, _ = frf_residuals(problem, np.log(list(TRUE_SHARED.values())), jacobian=False)
    assert abs(np.mean(r ** 2) - 1.0) < 0.05


def test_unknown_parameter_lists_valid_names():
    with pytest.raises(ParameterError, match=r"unknown parameter 'support\.c_q'.*support\.c_x"):
        free_parameters(nominal_model(), ["support.c_q"])


def test_bounds_must_hold_the_start():
    with pytest.raises(ParameterError, match=r"'rod\.c': bounds \[6000, 9000\].*5000"):
        free_parameters(nominal_model(), [{"name": "rod.c", "lower": 6e3, "upper": 9e3}])


def test_overlapping_and_duplicate_parameters():
    with pytest.raises(ParameterError, match=r"'support\.3\.c_z' overlaps 'support\.c_z'"):
        free_parameters(nominal_model(), ["support.c_z", "support.3.c_z"])
    with pytest.raises(ParameterError, match=r"'rod\.b' is listed twice"):
        free_parameters(nominal_model(), ["rod.b", "rod.b"])


def test_zero_start_cannot_be_log_scaled():
    with pytest.raises(ParameterError, match=r"'hopper\.J_xy' starts at 0"):
        free_parameters(nominal_model(), ["hopper.J_xy"])


def test_band_outside_the_data(tests_small):
    with pytest.raises(UpdateError, match=r"band 50-60 Hz holds no line of test 'magnet'"):
        build_problem(nominal_model(), tests_small, ["rod.c"], band_hz=(50.0, 60.0))


def test_malformed_test_rejected(tests_small):

    bad = replace(tests_small[0], variance=tests_small[0].variance[:, :, :-1])
    with pytest.raises(UpdateError, match=r"test 'magnet': variance .* must match H"):
        build_problem(nominal_model(), [bad], ["rod.c"])


def _miscalibrated(tests_small, factor):
    """A calibration error of ``factor`` on every channel: no stiffness can explain it."""

    return [replace(t, H=factor * t.H, variance=factor ** 2 * t.variance) for t in tests_small]


def test_unexplained_data_give_the_best_reconciled_model_with_where_and_why(tests_small):
    """A 30x calibration error no stiffness can explain: no refusal, the best reconciled
    model, marked as such, saying that a parameter ran to its bound."""
    free = ["support.c_z", "support.c_x", "rod.c"]
    result = update_model(nominal_model(), _miscalibrated(tests_small, 1 / 30), free)
    assert result.converged and result.status == "best-effort"
    assert "ran to its bound" in result.misfit and "BEST RECONCILED MODEL" in result.verdict
    assert result.model != nominal_model()


def test_misfit_is_reported_not_raised(tests_small):
    free = ["rod.c", "support.c_z"]
    result = update_model(nominal_model(), _miscalibrated(tests_small, 30.0), free,
                          FitOptions(on_failure="raise"))
    assert result.status == "best-effort"
    assert "Best reconciled model only" in result.misfit


def test_exhausted_evaluations_give_a_marked_result(tests_small):
    result = update_model(nominal_model(), tests_small, list(TRUE_SHARED),
                          FitOptions(max_evaluations=2))
    assert result.converged and result.status == "best-effort"
    assert "before converging" in result.misfit


def test_suggested_test_from_what_the_coordinates_move():
    """The remedy reads the coordinates' structure, not their names' characters: a free
    body's translations ask for a force, its rotations for a moment, a slide for an
    excitation along it (body 11's ``x11``, which the reading of names by character
    position took for a translation of body 1)."""
    from hopperid.model.kinematics import Coordinate
    from hopperid.updating.explain import suggested_test

    coords = [Coordinate("y1", "hopper", "free", False, "y"),
              Coordinate("theta_z1", "hopper", "free", True, "z"),
              Coordinate("x11", "carriage", "prismatic", False, "x")]
    assert suggested_test(coords) == (
        "a hammer impact with a y component, struck off the mass centre so that it gives a "
        "moment about z, an excitation of the carriage along its slide (x11: the magnet, or "
        "an impact on the carriage)")
    assert suggested_test(coords[1:2]).startswith("an impact off the mass centre")
    assert suggested_test([]) == "a reference that excites the modes it governs"
