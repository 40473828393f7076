"""Issue 16 acceptance: support designs checked by an independent eigen-solution.

Oracle: ``scipy.linalg.eig`` of the first-order state matrix built here from M, B and C of
the proposed model (``assemble(set_parameters(model, proposal))``), not the design code's
own modes; the criteria restated from the issue: ``f = |lambda| / 2 pi <= LO (1 - R)`` or
``>= HI (1 + R)``, and ``-Re(lambda) >= ln 20 / T``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from hopperid.cli import main
from hopperid.design import Criteria, design, design_space, mode_set, modes_at, \
    uncertainty_from_results
from hopperid.design.output import design_json
from hopperid.model import assemble, build_basis, get_parameter, read_model, set_parameters

MODEL = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"
SHARED = ("support.c_x", "support.c_y", "support.c_z", "support.b_x", "support.b_y",
          "support.b_z")


def independent_modes(model) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies [Hz] and decay rates [1/s] of the under-damped modes."""
    lm = assemble(model)
    n = len(lm.M)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-scipy.linalg.solve(lm.M, lm.C), -scipy.linalg.solve(lm.M, lm.B)]])
    lam = scipy.linalg.eig(a, right=False)
    lam = lam[lam.imag > 0]
    assert len(lam) == n
    return np.abs(lam) / (2 * np.pi), -lam.real


def meets_criteria(model, band, clearance, settle_s) -> tuple[bool, bool]:
    f, rate = independent_modes(model)
    clear = np.all((f <= band[0] * (1 - clearance)) | (f >= band[1] * (1 + clearance)))
    settles = settle_s is None or np.all(rate >= np.log(20) / settle_s)
    return bool(clear), bool(settles)


def proposed_model(model, doc):
    return set_parameters(model, doc["proposal"]["parameters"])


@pytest.fixture(scope="module")
def nominal():
    return read_model(MODEL)


@pytest.fixture(scope="module")
def band_design(nominal):
    return design_json(design(nominal, (7.0, 10.0), 0.15, 2.5))


def test_nominal_model_does_not_meet_the_request(nominal):
    assert meets_criteria(nominal, (7, 10), 0.15, 2.5) == (False, False)


def test_band_design_meets_both_criteria(band_design, nominal):
    assert band_design["feasible"] is True
    assert meets_criteria(proposed_model(nominal, band_design), (7, 10), 0.15, 2.5) == (True, True)
    f, _ = independent_modes(proposed_model(nominal, band_design))
    assert np.allclose(sorted(f), [m["frequency_hz"] for m in band_design["modes"]], rtol=1e-9)


def test_band_design_stays_within_default_bounds(band_design):
    assert set(band_design["proposal"]["parameters"]) == set(SHARED)
    for name, ratio in band_design["proposal"]["ratio"].items():
        lo, hi = (0.5, 2.0) if ".c_" in name else (0.25, 4.0)
        assert lo * (1 - 1e-9) <= ratio <= hi * (1 + 1e-9), name


def test_band_design_is_a_small_change(band_design, nominal):
    """No feasible point found by a seeded random search is much closer to the model."""
    space = design_space(nominal)
    rng = np.random.default_rng(5)
    box = np.log(np.c_[space.lower, space.upper] / space.initial[:, None])
    u = rng.uniform(box[:, 0], box[:, 1], (2000, len(box)))
    criteria = Criteria((7.0, 10.0), 0.15, 2.5)
    cost = [float(x @ x) for x in u if all(
        _meets(modes_at(space, space.initial * np.exp(x)), criteria))]
    proposal = np.log(np.array([band_design["proposal"]["ratio"][n] for n in space.names]))
    assert not cost or proposal @ proposal <= min(cost) + 1e-6


def _meets(modes, criteria):
    from hopperid.design import meets

    return meets(modes, criteria)


def test_impossible_band_is_infeasible_and_names_clearance(capsys):
    code = main(["design", str(MODEL), "--operating-hz", "2,40", "--clearance", "0.15",
                 "--settle-s", "2.5", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert doc["feasible"] is False
    assert doc["binding"].startswith("clearance")
    assert doc["binding_constraint"]["kind"] == "clearance"
    assert doc["worst_violation"] > 1.0          # 1.7 Hz / 46 Hz are far out of reach
    assert "misses" in doc["closest_attempt"]


def test_unreachable_settling_is_named(nominal):
    """Clearance alone is easy at 7.96 Hz; a 0.2 s settling is not (the rod mode's
    damping is not varied)."""
    doc = design_json(design(nominal, (7.96, 7.96), 0.15, 0.2))
    assert doc["feasible"] is False
    assert doc["binding_constraint"]["kind"] == "settling"


def test_per_support_design_repairs_a_worn_support(nominal):
    """Support 3 worn to 0.7 c_z (what the update finds on the soft rig, see the slow
    acceptance test) puts mode 2 too close to a 7.96-9 Hz band; fitting a new support 3
    alone clears it."""
    worn = set_parameters(nominal, {"support.3.c_z": 0.7 * 80e3})
    band, clearance, settle = (7.96, 9.0), 0.15, 6.0
    assert meets_criteria(nominal, band, clearance, settle) == (True, True)
    assert meets_criteria(worn, band, clearance, settle)[0] is False
    doc = design_json(design(worn, band, clearance, settle, vary=["support.3.*"]))
    assert doc["feasible"] is True
    assert set(doc["proposal"]["parameters"]) == {f"support.3.{k}_{a}" for k in "cb"
                                                  for a in "xyz"}
    repaired = proposed_model(worn, doc)
    assert meets_criteria(repaired, band, clearance, settle) == (True, True)
    for n in (1, 2, 4):
        assert get_parameter(repaired, f"support.{n}.c_z") == 80e3


def test_sensitivities_match_finite_differences(nominal):
    space = design_space(nominal)
    modes = modes_at(space, space.initial, gradients=True)
    h = 1e-6
    for j in range(len(space.names)):
        v = space.initial.copy()
        v[j] *= np.exp(h)
        shifted = modes_at(space, v)
        fd = (shifted.frequency_hz - modes.frequency_hz) / h
        assert np.allclose(modes.frequency_hz * modes.dlog_frequency[:, j] * space.initial[j],
                           fd, rtol=1e-4, atol=1e-6)
        fd_zeta = (shifted.damping_ratio - modes.damping_ratio) / h
        assert np.allclose(modes.ddamping_ratio[:, j] * space.initial[j], fd_zeta,
                           rtol=1e-4, atol=1e-8)


def test_settling_criterion_on_one_dof():
    """m x'' + c x' + k x = 0 decays as exp(-c t / 2m): 5 % after 2 m ln 20 / c."""
    m, k, c = 2.0, 8000.0, 12.0
    modes = mode_set(np.array([[m]]), np.array([[c]]), np.array([[k]]))
    assert np.isclose(modes.decay_rate[0], c / (2 * m))
    assert np.isclose(modes.frequency_hz[0], np.sqrt(k / m) / (2 * np.pi))
    t5 = 2 * m * np.log(20) / c
    from hopperid.design import meets

    assert meets(modes, Criteria((1.0, 1.0), 0.0, t5 * 1.001, limit_margin=0.0))[1]
    assert not meets(modes, Criteria((1.0, 1.0), 0.0, t5 * 0.999, limit_margin=0.0))[1]
    # the stated margin: decay 2 % faster than ln 20 / T
    assert meets(modes, Criteria((1.0, 1.0), 0.0, t5 * 1.021))[1]
    assert not meets(modes, Criteria((1.0, 1.0), 0.0, t5 * 1.019))[1]


def test_forced_response_reported_before_and_after(band_design, nominal):
    r = band_design["forced_response"]
    assert r["excitation"] == "magnet"
    from hopperid.model import excitation_vector, frf

    basis = build_basis(nominal)
    q = excitation_vector(nominal, basis.chain, "magnet")
    h = np.abs(frf(assemble(nominal, basis), np.array([7.0]), q, method="direct"))[:, 0, 0]
    assert np.allclose([r["before"][c][0] for c in basis.chain.coordinates], h, rtol=1e-9)
    assert r["after"]["x1"][0] > 0


def robust_check(nominal, band, clearance, settle_s, stds, samples, seed=2024):
    """The robust design's stated probability and one from a Monte Carlo here (another
    seed): log-normal factors with the results' relative std on every uncertain
    parameter of the proposed model."""
    results = {"parameters": {n: {"value": get_parameter(nominal, n),
                                  "std": s * get_parameter(nominal, n)} for n, s in stds.items()}}
    d = design(nominal, band, clearance, settle_s,
               uncertainty=uncertainty_from_results(results), samples=samples)
    doc = design_json(d)
    assert doc["feasible"] is True
    assert doc["robust"]["lower_bound"] >= 0.95
    proposed = proposed_model(nominal, doc)
    rng = np.random.default_rng(seed)
    basis = build_basis(proposed)
    n, hits = 1500, 0
    for _ in range(n):
        values = {k: get_parameter(proposed, k) * np.exp(s * rng.standard_normal())
                  for k, s in stds.items()}
        f, rate = _modes_fast(assemble(set_parameters(proposed, values), basis))
        hits += bool(np.all((f <= band[0] * (1 - clearance)) | (f >= band[1] * (1 + clearance)))
                     and (settle_s is None or np.all(rate >= np.log(20) / settle_s)))
    return doc["robust"]["probability"], hits / n, n


@pytest.mark.parametrize("case", [
    pytest.param(((7.96, 9.0), 0.15, 6.0, {f"support.{k}_{a}": 0.04 for k in "cb" for a in "xyz"},
                  600), id="7.96-9Hz"),
    pytest.param(((7.0, 10.0), 0.15, 2.5, {"support.c_x": 0.02, "support.c_y": 0.02,
                                           "support.c_z": 0.02, "support.b_x": 0.05,
                                           "support.b_y": 0.05, "support.b_z": 0.05,
                                           "rod.c": 0.01}, 1000),
                 id="7-10Hz", marks=pytest.mark.slow),
])
def test_robust_design_holds_its_stated_probability(nominal, case):
    band, clearance, settle_s, stds, samples = case
    stated, p, n = robust_check(nominal, band, clearance, settle_s, stds, samples)
    assert p >= 0.95 - 3 * np.sqrt(0.95 * 0.05 / n)
    se = np.sqrt(stated * (1 - stated) / samples + max(p * (1 - p), 1e-4) / n)
    assert abs(p - stated) <= 4 * se


def _modes_fast(lm):
    n = len(lm.M)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(lm.M, lm.C), -np.linalg.solve(lm.M, lm.B)]])
    lam = np.linalg.eigvals(a)
    lam = lam[lam.imag > 0]
    return np.abs(lam) / (2 * np.pi), -lam.real


def test_shared_design_on_a_worn_model_fits_four_equal_supports(nominal):
    """A group name over differing supports starts from their geometric mean; the answer
    (read with set_parameters, as any user would) sets all four to one value."""
    worn = set_parameters(nominal, {"support.3.c_z": 0.7 * 80e3})
    doc = design_json(design(worn, (7.96, 9.0), 0.15, 6.0))
    assert doc["feasible"] is True
    assert np.isclose(doc["proposal"]["initial"]["support.c_z"], 80e3 * 0.7 ** 0.25)
    f, _ = independent_modes(worn)
    assert np.allclose(sorted(f), [m["frequency_hz"] for m in doc["modes_before"]], rtol=1e-9)
    assert meets_criteria(proposed_model(worn, doc), (7.96, 9.0), 0.15, 6.0) == (True, True)
