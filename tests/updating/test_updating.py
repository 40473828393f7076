"""Acceptance of the updating stage on synthetic FRFs from a true model with seeded noise.

Oracle: the true parameters of :mod:`tests.updating.synthetic` (not the nominal ones) and,
for what the FRFs cannot determine, the rigid-body algebra of the supports: an x spring
acts on the hopper through ``t_x + theta_y z - theta_z y`` and every support sits at the
same z, so supports at the same y (1 and 3, 2 and 4) are indistinguishable along x; likewise
supports at the same x (1 and 2, 3 and 4) along y. The four z springs are all determined.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.model import get_parameter, read_model
from hopperid.updating import FitOptions, ReconcileOptions, update_model
from tests.updating.synthetic import TRUE_SHARED, measured, nominal_model, true_model

STIFFNESS = ("support.c_x", "support.c_y", "support.c_z", "rod.c")
PER_SUPPORT = tuple(f"support.{i}.c_{a}" for i in range(1, 5) for a in "xyz")


@pytest.fixture(scope="module")
def shared_tests():
    rng = np.random.default_rng(20240611)
    model = true_model()
    return [measured(model, "magnet", rng), measured(model, "hammer", rng)]


@pytest.fixture(scope="module")
def shared_result(shared_tests):
    return update_model(nominal_model(), shared_tests, list(TRUE_SHARED))


def test_shared_parameters_recovered(shared_result):
    assert shared_result.converged
    for name, truth in TRUE_SHARED.items():
        tol = 0.003 if name in STIFFNESS else 0.03
        estimate = shared_result.parameters[name]
        assert abs(estimate.value / truth - 1) < tol, name
        assert estimate.determined
        assert abs(estimate.value - truth) < 5 * estimate.std, name   # honest std
    assert shared_result.identifiability.undetermined == ()
    assert 0.8 < shared_result.residual_variance < 1.2   # the weights are the noise


def test_history_starts_nominal_and_descends(shared_result):
    history = shared_result.history
    assert history[0].parameters["support.c_x"] == pytest.approx(35e3)
    accepted = [it.cost for it in history if it.accepted]
    assert accepted == sorted(accepted, reverse=True)
    assert accepted[-1] == pytest.approx(shared_result.cost_final)
    assert shared_result.frf_error_db_after["all"] < shared_result.frf_error_db_before["all"]


def test_updated_model_file_round_trip(shared_result, tmp_path):
    path = tmp_path / "updated.toml"
    from hopperid.updating import write_updated_model

    write_updated_model(shared_result, path)
    back = read_model(path)
    assert get_parameter(back, "support.c_z") == pytest.approx(
        shared_result.parameters["support.c_z"].value)
    provenance = dict(back.provenance)
    assert "support.c_x" in provenance["update_free_parameters"]
    assert provenance["update_band_hz"] == "2-44.9833"


def test_margins_and_verdict(shared_result):
    margins = shared_result.margins
    assert len(margins) == 7 and len(shared_result.modes) == 7
    nearest = min(margins, key=lambda m: m.margin_ratio)
    assert ("NOT clear" in shared_result.verdict) == (not all(m.clear for m in margins))
    assert f"{nearest.frequency_hz:.2f} Hz" in shared_result.verdict


def test_magnet_alone_cannot_see_lateral_supports(shared_tests):
    result = update_model(nominal_model(), shared_tests[:1], list(TRUE_SHARED))
    report = result.identifiability
    undetermined = {p for c in report.undetermined for p in c.parameters}
    assert undetermined == {"support.c_y", "support.b_y"}
    combo = next(c for c in report.undetermined if "support.c_y" in c.parameters)
    assert combo.kind == "unexcited" and "magnet" in combo.reason
    assert "y component" in combo.remedy
    assert "support.c_y" in report.statement and "support.b_y" in report.statement
    assert not result.parameters["support.c_y"].determined
    assert np.isinf(result.parameters["support.b_y"].std)
    for name in set(TRUE_SHARED) - undetermined:
        tol = 0.003 if name in STIFFNESS else 0.03
        assert abs(result.parameters[name].value / TRUE_SHARED[name] - 1) < tol, name


def test_prior_bounds_an_unexcited_parameter(shared_tests):
    free = [n for n in TRUE_SHARED if n != "support.c_y"]
    free.append({"name": "support.c_y", "prior_mean": 35e3, "prior_std": 1750.0})
    result = update_model(nominal_model(), shared_tests[:1], free)
    # the data carry no information on c_y: the posterior is the prior (first order)
    assert result.parameters["support.c_y"].std == pytest.approx(1750.0, rel=1e-6)
    assert result.parameters["support.c_y"].value == pytest.approx(35e3, rel=1e-9)
    assert result.uncertainty.method == "sandwich"


@pytest.fixture(scope="module")
def soft_support():
    rng = np.random.default_rng(7)
    model = true_model({"support.3.c_z": 0.7 * TRUE_SHARED["support.c_z"]})
    tests = [measured(model, "magnet", rng), measured(model, "hammer", rng)]
    free = [*PER_SUPPORT, "support.b_x", "support.b_y", "support.b_z", "rod.c", "rod.b"]
    return model, update_model(nominal_model(), tests, free)


def test_soft_support_found(soft_support):
    truth, result = soft_support
    assert result.converged
    estimate = result.parameters["support.3.c_z"]
    assert abs(estimate.value / get_parameter(truth, "support.3.c_z") - 1) < 0.01
    others = [result.parameters[f"support.{i}.c_z"].value for i in (1, 2, 4)]
    assert min(others) > 1.2 * estimate.value          # it is the soft one


def test_soft_support_identifiable_combinations(soft_support):
    truth, result = soft_support
    report = result.identifiability
    names = list(report.names)
    theta_true = np.log([get_parameter(truth, n) for n in names])
    theta_fit = np.log([result.parameters[n].value for n in names])
    kept = report.relative_std <= report.max_relative_std
    assert kept.sum() == len(names) - 4
    error = report.directions[:, kept].T @ (theta_fit - theta_true)
    assert np.all(np.abs(error) < 0.01)
    for a, b in ((1, 3), (2, 4)):                      # what the x springs fix: the sums
        fit = sum(result.parameters[f"support.{i}.c_x"].value for i in (a, b))
        assert fit == pytest.approx(2 * TRUE_SHARED["support.c_x"], rel=0.01)


def test_soft_support_undetermined_named(soft_support):
    _, result = soft_support
    combos = result.identifiability.undetermined
    pairs = {frozenset(c.parameters) for c in combos}
    assert pairs == {frozenset({"support.1.c_x", "support.3.c_x"}),
                     frozenset({"support.2.c_x", "support.4.c_x"}),
                     frozenset({"support.1.c_y", "support.2.c_y"}),
                     frozenset({"support.3.c_y", "support.4.c_y"})}
    for c in combos:
        assert c.kind == "model" and "no FRF test can determine" in c.reason
        assert c.label == f"{c.parameters[0]} - {c.parameters[1]}"
        assert c.statement in result.identifiability.statement


def test_json_document(shared_result):
    import json

    from hopperid.updating import result_json

    doc = json.loads(json.dumps(result_json(shared_result)))
    assert set(doc["parameters"]) == set(TRUE_SHARED)
    assert doc["parameters"]["rod.c"]["value"] == pytest.approx(
        shared_result.parameters["rod.c"].value)
    assert doc["frf_error_db"]["after"]["all"] < doc["frf_error_db"]["before"]["all"]
    assert len(doc["modes"]) == 7 and doc["identifiability"]["undetermined"] == []


#: The reconciliation of test_update_from_frf_estimates: by default the fit alone (no
#: gross-error search, no diagnosis refits: 0.7 s instead of 4.3 s at load 4); the whole
#: reconciliation, as an update runs by default, under ``-m slow``.
RECONCILE_CASES = [pytest.param(ReconcileOptions(gross_errors=False, diagnose=False), id="fit"),
                   pytest.param(ReconcileOptions(), id="reconciled", marks=pytest.mark.slow)]


@pytest.mark.parametrize("reconcile", RECONCILE_CASES)
def test_update_from_frf_estimates(shared_tests, reconcile):
    from hopperid.frf import FrfEstimate
    from hopperid.updating import update_from_frfs

    estimates = {t.name: FrfEstimate(t.frequency_hz, t.H, np.ones((18, t.H.shape[2])), 1,
                                     t.variance, "H1", "hann") for t in shared_tests}
    inputs = {t.name: t.inputs for t in shared_tests}
    result = update_from_frfs(nominal_model(), estimates, inputs, shared_tests[0].sensors,
                              ["rod.c", "rod.b"], fit=FitOptions(band_hz=(4.0, 20.0)),
                              reconcile=reconcile)
    direct = update_model(nominal_model(), shared_tests, ["rod.c", "rod.b"],
                          FitOptions(band_hz=(4.0, 20.0)), reconcile)
    assert result.converged and result.band_hz == (4.0, 20.0)
    for name in ("rod.c", "rod.b"):   # the same update as on the arrays
        assert result.parameters[name].value == pytest.approx(direct.parameters[name].value,
                                                              rel=1e-9)
