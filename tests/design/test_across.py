"""Issue 24 acceptance: a design for every operating mode, judged by one criterion.

Oracle: an eigen-solution of the paper's 7-DOF hopper + rod system (Nukeshev et al., eqs.
14-21) written here from Table 1's geometry (restated below from
shared/reference/TABLE1.md, as data/models/scaled_hopper.toml holds it), NOT through
``hopperid.model``: M from the kinetic energy of rigid bodies (eqs. 14-15), C from the
supports' and the rod spring's potential plus the weights' (eqs. 16-17, with the paper's
first-order rotation matrix ``I + [theta]`` of eq. 4, so the weights' stiffness is the
rod's ``theta_y``-``x2`` coupling alone), B from the dissipation (eqs. 18-19); the fill is a
point mass with inertia rigidly attached 8 cm below the hopper's mass centre. It
reproduces the paper's natural frequencies (section 4) within 0.1 % before it is trusted
with a proposal. The acceptance is also checked with the weights' exact second-order
potential (``[theta x (theta x r)]_z / 2``: a fill 8 cm below the hopper's centre stiffens
the rocking by ``m g 0.08``), a model-form variant the paper leaves out.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from hopperid.cli import main

DATA = Path(__file__).resolve().parents[2] / "data" / "models"
LOADED = DATA / "scaled_hopper_loaded.toml"
NOMINAL = DATA / "scaled_hopper.toml"

# Table 1 (shared/reference/TABLE1.md): hopper, rod, supports, rod spring.
G = 9.81
HOPPER_KG, HOPPER_J = 25.13, np.diag([1.727, 1.6575, 1.7261])
ROD_KG, ROD_J, ROD_AT = 0.1068, np.diag([6e-6, 5.6e-5, 5.6e-5]), np.array([0.7383, 0.0, 0.2669])
SUPPORTS = np.array([[0.110, 0.260, -0.173], [0.110, -0.260, -0.173],
                     [-0.109, 0.260, -0.173], [-0.109, -0.260, -0.173]])
SUPPORT_C = {"x": 35e3, "y": 35e3, "z": 80e3}
SUPPORT_B = {"x": 98.0, "y": 67.0, "z": 47.0}
ROD_C, ROD_B = 5e3, 1.0
# The fill of data/models/scaled_hopper_loaded.toml: 8 cm below the hopper's mass centre,
# inertia per kg of a 0.4 x 0.4 x 0.2 m bed.
FILL_AT, FILL_J_PER_KG = np.array([0.0, 0.0, -0.08]), np.diag([0.0167, 0.0167, 0.0267])
# Section 4, natural frequencies [Hz].
PAPER_HZ = np.array([5.95, 10.40, 12.58, 14.96, 17.92, 20.26, 34.59])
LOADS_KG = (0.5, 2.5, 5.0, 7.5, 10.0)
LN20 = np.log(20.0)


def skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def point_map(r, slide=False):
    """Velocity (small displacement) of a point r of the hopper [m per q], q = [x y z thx
    thy thz x2]: t + theta x r (+ x2 e_x for a point on the sliding rod)."""
    out = np.zeros((3, 7))
    out[:, :3] = np.eye(3)
    out[:, 3:6] = -skew(r)
    if slide:
        out[0, 6] = 1.0
    return out


def weight_hessian(r, slide=False, second_order=False):
    """d^2 z / dq^2 of a point r of the hopper: ``-theta_y x2`` on the rod (eq. 4's
    first-order rotation times the slide); with ``second_order`` also the rotation's
    ``[theta x (theta x r)]_z / 2``."""
    h = np.zeros((7, 7))
    if second_order:
        for i in range(3):
            for j in range(3):
                h[3 + i, 3 + j] = 0.5 * ((i == 2) * r[j] + (j == 2) * r[i]) - r[2] * (i == j)
    if slide:
        h[4, 6] = h[6, 4] = -1.0
    return h


def body(mass, inertia, r, slide=False, second_order=False):
    """(M, C_weight) of a rigid body of the hopper (or the rod) with its centre at r."""
    m = mass * point_map(r, slide).T @ point_map(r, slide)
    m[3:6, 3:6] += inertia
    return m, mass * G * weight_hessian(r, slide, second_order)


def matrices(support, fill_kg, second_order=False):
    """M, B, C of the hopper with ``support`` = {"c_x": ..., "b_z": ...} on all four
    supports and a fill of ``fill_kg``."""
    parts = [body(HOPPER_KG, HOPPER_J, np.zeros(3), False, second_order),
             body(ROD_KG, ROD_J, ROD_AT, True, second_order)]
    if fill_kg:
        parts.append(body(fill_kg, fill_kg * FILL_J_PER_KG, FILL_AT, False, second_order))
    M = sum(p[0] for p in parts)
    C = sum(p[1] for p in parts)
    B = np.zeros((7, 7))
    k = np.diag([support[f"c_{a}"] for a in "xyz"])
    b = np.diag([support[f"b_{a}"] for a in "xyz"])
    for p in SUPPORTS:
        d = point_map(p)
        C = C + d.T @ k @ d
        B = B + d.T @ b @ d
    C[6, 6] += ROD_C
    B[6, 6] += ROD_B
    return M, B, C


def eigen(support, fill_kg, second_order=False):
    """Natural frequencies |lambda| / 2 pi [Hz] and decay rates -Re(lambda) [1/s], sorted."""
    M, B, C = matrices(support, fill_kg, second_order)
    a = np.block([[np.zeros((7, 7)), np.eye(7)],
                  [-scipy.linalg.solve(M, C), -scipy.linalg.solve(M, B)]])
    lam = scipy.linalg.eig(a, right=False)
    lam = lam[lam.imag > 0]
    assert len(lam) == 7
    order = np.argsort(np.abs(lam))
    return np.abs(lam[order]) / (2 * np.pi), -lam[order].real


def nominal_support():
    return {**{f"c_{a}": v for a, v in SUPPORT_C.items()},
            **{f"b_{a}": v for a, v in SUPPORT_B.items()}}


def support_of(doc):
    p = doc["proposal"]["parameters"]
    return {k.split(".")[-1]: v for k, v in p.items()}


def run(*argv) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([str(a) for a in argv]) == 0
    return json.loads(out.getvalue())


@pytest.mark.parametrize("second_order", [False, True])
def test_the_independent_model_reproduces_the_paper(second_order):
    M, _, C = matrices(nominal_support(), 0.0, second_order)
    undamped = np.sqrt(scipy.linalg.eigh(C, M, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(undamped, PAPER_HZ, rtol=1e-3)


@pytest.fixture(scope="module")
def acceptance(tmp_path_factory):
    """``hopperid design MODEL --operating-hz 7,9 --clearance 0.15 --settle-s 1
    --across fill.m=0.5:10 --json --out P.toml`` on the loaded model."""
    out = tmp_path_factory.mktemp("across") / "P.toml"
    doc = run("design", LOADED, "--operating-hz", "7,9", "--clearance", "0.15", "--settle-s",
              "1", "--across", "fill.m=0.5:10", "--json", "--out", out)
    return doc, out


@pytest.mark.parametrize("second_order", [False, True])
def test_design_across_the_load_is_feasible_by_the_independent_solution(acceptance,
                                                                        second_order):
    doc, _ = acceptance
    assert doc["feasible"] is True
    support = support_of(doc)
    for load in LOADS_KG:
        f, rate = eigen(support, load, second_order)
        assert np.all((f <= 7 * 0.85) | (f >= 9 * 1.15)), (load, f)
        assert np.all(rate >= LN20 / 1.0), (load, rate)


def test_no_mode_crosses_a_limit_between_the_grid_points(acceptance):
    """A dense scan (191 loads) by the independent solution: the grid certificate holds."""
    doc, _ = acceptance
    support = support_of(doc)
    worst = np.inf
    for load in np.linspace(0.5, 10.0, 191):
        f, rate = eigen(support, load)
        clear = np.maximum(np.log(5.95 / f), np.log(f / 10.35))
        worst = min(worst, clear.min(), np.log(rate / LN20).min())
    assert worst >= 0
    grid = doc["across"]["grid"]["fill.m"]
    assert grid[0] == 0.5 and grid[-1] == 10.0 and doc["across"]["unresolved_intervals"] == 0


def test_the_worst_condition_per_constraint_is_reported(acceptance):
    doc, _ = acceptance
    worst = {(w["mode"], w["kind"]): w for w in doc["across"]["worst"]}
    assert len(worst) == 14
    # a load lowers every hopper mode: mode 1's clearance (below the band) is worst
    # empty, mode 2's (above) full
    assert worst[(1, "clearance")]["condition"] == {"fill.m": 0.5}
    assert worst[(2, "clearance")]["condition"] == {"fill.m": 10.0}
    support = support_of(doc)
    f_full, _ = eigen(support, 10.0)
    assert worst[(2, "clearance")]["slack"] == pytest.approx(np.log(f_full[1] / 10.35), abs=1e-6)


def test_modes_of_the_proposal_calls_every_mode_clear(acceptance):
    _, out = acceptance
    doc = run("modes", out, "--band", "7,9", "--json")
    assert [m["clear"] for m in doc["modes"]] == [True] * 7


def test_modes_across_the_load(acceptance):
    """``hopperid modes --across``: the frequency range of each mode over the load, against
    the independent solution at the ends, and the nominal loaded model's mode 2 too close."""
    _, out = acceptance
    doc = run("modes", out, "--band", "7,9", "--settle-s", "1", "--across", "fill.m=0.5:10",
              "--json")
    rows = doc["across"]["modes"]
    assert all(r["clear"] and r["settles"] for r in rows)
    proposal = _support_from_file(out)
    light, heavy = eigen(proposal, 0.5)[0], eigen(proposal, 10.0)[0]
    np.testing.assert_allclose(rows[0]["frequency_hz_range"], [heavy[0], light[0]], rtol=1e-6)
    np.testing.assert_allclose(rows[6]["frequency_hz_range"], sorted([heavy[6], light[6]]),
                               rtol=1e-6)
    nominal = run("modes", LOADED, "--band", "7,9", "--across", "fill.m=0.5:10", "--json")
    f_full, _ = eigen(nominal_support(), 10.0)
    assert nominal["across"]["modes"][1]["clear"] is False and f_full[1] < 10.35


def _support_from_file(path) -> dict:
    import tomllib

    doc = tomllib.loads(Path(path).read_text())
    element = next(e for e in doc["element"] if e["name"] == "support.1")
    return {**{f"c_{a}": v for a, v in element["stiffness_n_m"].items()},
            **{f"b_{a}": v for a, v in element["damping_n_s_m"].items()}}
