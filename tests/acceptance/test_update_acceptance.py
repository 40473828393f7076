"""Issue 5 acceptance: model updates on virtual-rig logs against the rig's true parameters.

Oracle: the true parameters the rig simulated (``Truth.true_parameters``), and for what no
FRF can determine the true model itself: the combinations of support stiffnesses along
which M, B and C do not change (computed here from the assembled model, not from the
update). Logs and seeds: :mod:`tests.acceptance.rig_logs`.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.model import assemble, get_parameter, set_parameters
from hopperid.experiment.update import update_from_identification
from tests.acceptance.rig_logs import SHARED

#: Relative tolerance of stiffnesses (c) and dampings (b) from sweep + hammer.
SHARED_TOL = {"c": 0.003, "b": 0.03}
#: Per-support update: the soft support and every determined combination.
SUPPORT_TOL = 0.01
SOFT = "support.3.c_z"
PER_SUPPORT = tuple(f"support.{n}.c_{axis}" for n in range(1, 5) for axis in "xyz")
FREE = PER_SUPPORT + ("support.b_x", "support.b_y", "support.b_z", "rod.c", "rod.b")


def true_values(campaign, log: str, names) -> np.ndarray:
    true_model = set_parameters(campaign.model, campaign.truth(log).true_parameters)
    return np.array([get_parameter(true_model, n) for n in names])


@pytest.fixture(scope="module")
def soft_update(campaign, soft_identification):
    return update_from_identification(soft_identification, campaign.model, list(FREE))


# ------------------------------------------------------------------ 8 shared parameters

@pytest.mark.parametrize("name", SHARED)
def test_shared_parameters_from_sweep_and_hammer(both_update, campaign, name):
    assert both_update.converged, both_update.message
    true = true_values(campaign, "hammer", [name])[0]
    estimate = both_update.parameters[name]
    error = abs(estimate.value / true - 1)
    tol = SHARED_TOL[name.rsplit(".", 1)[1][0]]
    assert estimate.determined
    assert error <= tol, f"{name} = {estimate.value:.6g}, true {true:.6g}: {100 * error:.3f} %"


def test_sweep_alone_names_the_lateral_support_parameters_undetermined(sweep_update):
    """The magnet drives the x-z plane only: the lateral (y) support stiffness and damping
    govern modes it cannot excite."""
    named = {p for c in sweep_update.identifiability.undetermined for p in c.parameters}
    assert {"support.c_y", "support.b_y"} <= named
    assert named <= {"support.c_y", "support.b_y"}, named
    assert not sweep_update.parameters["support.c_y"].determined
    assert not sweep_update.parameters["support.b_y"].determined


# ------------------------------------------------------------------ one support softer
# Slow (a 17-parameter update of two more rig logs): tests/updating/test_updating.py
# checks the same by default on the soft rig's exact FRFs with noise (test_soft_support_*),
# and the update lowering the FRF error (test_history_starts_nominal_and_descends).

@pytest.mark.slow
def test_soft_support_found(soft_update, campaign):
    assert soft_update.converged, soft_update.message
    true = true_values(campaign, "soft_hammer", [SOFT])[0]
    estimate = soft_update.parameters[SOFT]
    assert estimate.determined
    assert abs(estimate.value / true - 1) <= SUPPORT_TOL, f"{SOFT} = {estimate.value:.6g}, true {true:.6g}"


@pytest.mark.slow
def test_soft_support_every_determined_combination_within_tolerance(soft_update, campaign):
    """Every unit combination of relative changes in the determined subspace is within 1 %
    of the truth (the norm of the log error projected on the determined directions)."""
    report = soft_update.identifiability
    estimate = np.log([soft_update.parameters[n].value for n in report.names])
    error = estimate - np.log(true_values(campaign, "soft_hammer", report.names))
    determined = report.directions[:, :report.rank]
    projected = determined.T @ error
    assert np.linalg.norm(projected) <= SUPPORT_TOL, np.round(projected, 4)
    for name, ok in zip(report.names, report.determined):
        if ok:
            value, true = soft_update.parameters[name].value, true_values(campaign, "soft_hammer", [name])[0]
            assert abs(value / true - 1) <= SUPPORT_TOL, f"{name} = {value:.6g}, true {true:.6g}"


def _stiffness_nullspace(campaign, names) -> np.ndarray:
    """Directions of ``delta ln p`` (per-support stiffnesses) leaving C unchanged, (n_p, d)."""
    model = set_parameters(campaign.model, campaign.truth("soft_hammer").true_parameters)
    p0 = np.array([get_parameter(model, n) for n in names])
    c0 = assemble(model).C
    step = 1e-6
    columns = [(assemble(set_parameters(model, {n: p * np.exp(step)})).C - c0).ravel() / step
               for n, p in zip(names, p0)]
    _, s, vt = np.linalg.svd(np.column_stack(columns))      # 49 x 12: len(s) == len(names)
    return vt[s <= 1e-7 * s[0]].T


@pytest.mark.slow
def test_soft_support_names_what_no_frf_can_determine(soft_update, campaign):
    """The reported 'not in the model' combinations span exactly the true model's nullspace."""
    null = _stiffness_nullspace(campaign, PER_SUPPORT)
    model_kind = [c for c in soft_update.identifiability.undetermined if c.kind == "model"]
    assert len(model_kind) == null.shape[1], [c.label for c in model_kind]
    names = soft_update.identifiability.names
    for combo in model_kind:
        assert combo.label and all(p in combo.label for p in combo.parameters)
        vector = np.zeros(len(PER_SUPPORT))
        for p, w in zip(combo.parameters, combo.coefficients):
            assert p in PER_SUPPORT, f"{p} is not a support stiffness ({combo.label})"
            vector[PER_SUPPORT.index(p)] = w
        residual = vector - null @ (null.T @ vector)
        assert np.linalg.norm(residual) <= 1e-6 * np.linalg.norm(vector), combo.label
    assert set(names) == set(FREE)


@pytest.mark.slow
def test_soft_support_update_lowers_the_frf_error(soft_update):
    assert soft_update.frf_error_db_after["all"] <= soft_update.frf_error_db_before["all"]
