"""Issue 24: one criterion for ``modes``, the run's margins and report, and ``design``;
honest explanations (binding mode, ``--verify``, a proposal on its limit); the grid over
an operating range.

Oracles: the criterion restated from the issue (``f <= LO (1 - R)`` or ``>= HI (1 + R)``,
``-Re(lambda) >= ln 20 / T``) on the independent eigen-solution of
:mod:`tests.design.test_design`; the rod mode's decay rate, which the supports cannot
change (7.1 1/s in the issue's numbering of |lambda|, 4.7 1/s of ``zeta 2 pi f`` here); a
synthetic slack with a dip between grid points.
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.design import design
from hopperid.design.output import design_json
from hopperid.design.verify import CheckedMode, verdict
from hopperid.model import read_model
from hopperid.model.conditions import Across, interval_ok, refine
from hopperid.model.criterion import Criterion, judge
from hopperid.design.step import design_document, design_markdown
from hopperid.pipeline.settings import load_pipeline
from hopperid.model import assemble, modal_analysis, resonance_margins
from hopperid.model.modes import margin_rows
from tests.design.test_design import MODEL, independent_modes, meets_criteria
from tests.pipeline.conftest import write_project

LOADED = MODEL.parent / "scaled_hopper_loaded.toml"


def run(*argv) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([str(a) for a in argv]) == 0
    return json.loads(out.getvalue())


@pytest.fixture(scope="module")
def nominal():
    return read_model(MODEL)


# (band, clearance, settle) of several proposals: a feasible one, a margin-0 one on its
# limit, and an infeasible best attempt with modes that do not settle.
CASES = {"feasible": ((7.0, 10.0), 0.15, 2.5, 0.02), "on_limit": ((7.0, 10.0), 0.15, 2.5, 0.0),
         "infeasible": ((7.0, 10.0), 0.15, 0.3, 0.02), "narrow": ((7.96, 7.96), 0.2, None, 0.02)}


@pytest.fixture(scope="module")
def proposals(nominal, tmp_path_factory):
    out = {}
    folder = tmp_path_factory.mktemp("proposals")
    for name, (band, clearance, settle, margin) in CASES.items():
        d = design(nominal, band, clearance, settle, margin=margin)
        path = folder / f"{name}.toml"
        from hopperid.model import write_model

        write_model(d.model, path)
        out[name] = (d, design_json(d), path)
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_design_modes_and_the_run_agree_mode_by_mode(proposals, case):
    band, clearance, settle, _ = CASES[case]
    d, doc, path = proposals[case]
    where = ["--operating-hz", band[0]] if band[0] == band[1] else \
        ["--band", f"{band[0]},{band[1]}"]
    argv = ["modes", path, *where, "--required-ratio", clearance, "--json"] + \
        ([] if settle is None else ["--settle-s", settle])
    modes_rows = run(*argv)["modes"]
    modes = modal_analysis(assemble(d.model))      # the run's margins of a model not updated
    run_margins = margin_rows(resonance_margins(modes.frequency_hz, modes.damping_ratio, band,
                                                clearance))
    f_ind, rate_ind = independent_modes(d.model)
    for row in doc["modes"]:          # match by frequency: each output orders its own way
        m = min(modes_rows, key=lambda r: abs(r["frequency_hz"] - row["frequency_hz"]))
        g = min(run_margins, key=lambda r: abs(r["frequency_hz"] - row["frequency_hz"]))
        k = int(np.argmin(np.abs(f_ind - row["frequency_hz"])))
        assert m["frequency_hz"] == pytest.approx(row["frequency_hz"], rel=1e-9)
        assert g["frequency_hz"] == pytest.approx(row["frequency_hz"], rel=1e-9)
        truth = bool(f_ind[k] <= band[0] * (1 - clearance) or f_ind[k] >= band[1] * (1 + clearance))
        assert row["clear"] == m["clear"] == g["clear"] == truth, (case, row)
        if settle is not None:
            assert row["settles"] == m["settles"] == bool(rate_ind[k] >= np.log(20) / settle)


def test_the_criterion_is_frequency_only_and_counts_overdamped_modes_clear():
    c = Criterion((7.0, 10.0), 0.15, 1.0)
    v = judge([5.95, 5.96, 11.5, 11.49, 9.0, 12.0], [0.3, 0.01, 0.3, 0.01, 1.2, 0.001], c)
    assert [x.clear for x in v] == [True, False, True, False, True, True]
    assert [x.settles for x in v] == [True, False, True, False, True, False]
    assert "overdamped" in v[4].statement


def test_feasible_proposal_keeps_the_stated_margin(proposals):
    d, doc, _ = proposals["feasible"]
    assert doc["feasible"] and not doc["on_limit"] and doc["criteria"]["margin"] == 0.02
    f, rate = independent_modes(d.model)
    clear = np.maximum(np.log(5.95 / f), np.log(f / 11.5))
    assert clear.min() >= np.log(1.02) - 1e-4
    assert np.log(rate / (np.log(20) / 2.5)).min() >= np.log(1.02) - 1e-4


def test_a_proposal_on_its_limit_says_so(proposals):
    d, doc, _ = proposals["on_limit"]
    assert doc["feasible"] and doc["on_limit"]
    assert "ON ITS LIMIT" in doc["binding"]
    from hopperid.design import check

    assert check(d) == (True, True)      # the criterion itself holds
    f, _ = independent_modes(d.model)
    closest = np.min(np.abs(np.log(np.concatenate([f / 5.95, f / 11.5]))))
    assert closest < 1e-3           # indeed on a limit (within 0.1 %)


def test_binding_names_the_rod_mode_that_cannot_settle(proposals):
    """Settling in 0.3 s needs 9.99 1/s; the rod mode (7) decays at 4.75 1/s whatever the
    supports do: it binds, and the closest attempt keeps every mode clear of the band."""
    d, doc, _ = proposals["infeasible"]
    assert doc["feasible"] is False
    assert doc["binding_constraint"]["kind"] == "settling"
    assert doc["binding_constraint"]["mode"] == 7
    f, rate = independent_modes(d.model)
    rod = int(np.argmax(f))
    assert rate[rod] < np.log(20) / 0.3 and f[rod] > 30
    assert "cannot be met within the bounds" in doc["binding"]
    assert meets_criteria(d.model, (7.0, 10.0), 0.15, None)[0] is True


def _checked(freq_hz, model_mode):
    return CheckedMode(freq_hz, 0.05, 0.001, 0.001, model_mode, "yes", "yes")


def test_verify_reports_a_mode_at_issue_it_did_not_observe_as_not_verified(proposals):
    """Identified modes all clear, but the modes near a limit were not seen: not confirmed."""
    d, _, _ = proposals["on_limit"]
    from hopperid.design.verify import at_issue

    issue = at_issue(d)
    assert issue
    from hopperid.model import assemble, modal_analysis

    f = modal_analysis(assemble(d.model)).frequency_hz
    seen = tuple(_checked(float(f[k - 1]), k) for k in range(1, 8) if k not in issue)
    v = verdict(d, seen)
    assert not v.confirmed and v.not_verified == issue
    assert "NOT VERIFIED" in v.statement and "all are clear" not in v.statement
    every = verdict(d, tuple(_checked(float(f[k - 1]), k) for k in range(1, 8)))
    assert every.confirmed and not every.not_verified
    # an identified mode the identification left unpaired, at a mode's frequency: it
    # observes that mode (said so); 2 % away it does not
    k = issue[0]
    near = verdict(d, (*seen, _checked(float(f[k - 1]) * 1.001, None)))
    assert [m.paired_by for m in near.modes][-1] == "frequency"
    assert k not in near.not_verified and "paired by frequency" in near.statement
    far = verdict(d, (*seen, _checked(float(f[k - 1]) * 1.02, None)))
    assert k in far.not_verified


def test_grid_refinement_finds_a_dip_between_grid_points():
    """s(w) = 0.02 - 0.1 exp(-((w - 3.1) / 0.4)^2): positive at the initial grid
    (0, 2.5, 5, 7.5, 10) and at its midpoints, negative near 3.1; the slopes seen at 2.5
    and 3.75 bound the interval, so the refinement must put a point in the dip."""
    def evaluate(cond):
        w = cond[0][1]
        e = np.exp(-((w - 3.1) / 0.4) ** 2)
        return np.array([0.02 - 0.1 * e]), np.array([[0.1 * e * 2 * (w - 3.1) / 0.16]])

    assert all(evaluate(((("w", w),)))[0][0] > 0 for w in np.arange(0.0, 10.01, 1.25))
    grid = refine([Across("w", 0.0, 10.0)], evaluate)
    values = [evaluate(c)[0][0] for c in grid.conditions]
    assert min(values) < 0


def test_interval_check_accepts_a_gentle_slope_and_rejects_a_steep_one():
    flat = (np.array([0.1]), np.array([0.01]))
    assert interval_ok(flat, flat, flat, 1.0)
    steep = (np.array([0.1]), np.array([1.0]))
    assert not interval_ok(steep, steep, steep, 1.0)


ACROSS = """
[design]
band_hz = [7.0, 9.0]
clearance = 0.15
settle_s = 1.0
across = {{ "fill.m" = [{low}, {high}] }}
"""


def _pipeline_design_across(tmp_path, low: float, high: float, said: str) -> None:
    settings = load_pipeline(write_project(tmp_path, ACROSS.format(low=low, high=high)))
    assert settings.design.across == (("fill.m", low, high),)
    doc = design_document(settings.design, settings.margins, read_model(LOADED), None)
    assert doc["feasible"] is True and doc["across"]["ranges"] == {"fill.m": [low, high]}
    text = "\n".join(design_markdown({"design": doc}))
    assert f"Designed across fill.m {said}" in text


def test_pipeline_design_section_designs_across_part_of_the_load(tmp_path):
    """The pipeline's [design] across key reaches the design and its report: 4-6 kg of
    fill (0.4 s; the whole 0.5-10 kg, 3.3 s, is the slow test below and, by the command
    line, tests/design/test_across.py)."""
    _pipeline_design_across(tmp_path, 4.0, 6.0, "4-6")


@pytest.mark.slow
def test_pipeline_design_section_designs_across_the_load(tmp_path):
    _pipeline_design_across(tmp_path, 0.5, 10.0, "0.5-10")


def test_across_errors_name_the_option(tmp_path):
    from hopperid.errors import HopperidError

    with pytest.raises(HopperidError, match="--across: unknown parameter 'fil.m'"):
        design(read_model(LOADED), (7.0, 9.0), 0.15, across=[Across("fil.m", 0.5, 10.0)])
    with pytest.raises(HopperidError, match="expected NAME=LO:HI"):
        from hopperid.model.conditions import parse_across

        parse_across("fill.m=10")
    with pytest.raises(HopperidError, match="--across fill.m and --vary fill.m"):
        design(read_model(LOADED), (7.0, 9.0), 0.15, vary=["fill.m"],
               across=[Across("fill.m", 0.5, 10.0)])


def test_free_vibration_matches_an_ode_solver(proposals):
    """The decay the plot draws: modal superposition against scipy's ODE solver of
    M q'' + B q' + C q = 0 with q(0) = 0, q'(0) = M^-1 Q (an impulse of 1 N s)."""
    from scipy.integrate import solve_ivp

    from hopperid.design.response import free_vibration
    from hopperid.model import assemble, build_basis, excitation_vector

    d, _, _ = proposals["feasible"]
    fv = free_vibration(d.model, 1.0, points=201)
    basis = build_basis(d.model)
    lm = assemble(d.model, basis)
    q_dot0 = np.linalg.solve(lm.M, excitation_vector(d.model, basis.chain, "magnet"))
    n = len(lm.M)

    def rhs(_, x):
        return np.concatenate([x[n:], -np.linalg.solve(lm.M, lm.C @ x[:n] + lm.B @ x[n:])])

    ref = solve_ivp(rhs, (0.0, 1.0), np.concatenate([np.zeros(n), q_dot0]), t_eval=fv.time_s,
                    rtol=1e-10, atol=1e-14, method="DOP853")
    scale = np.abs(ref.y[:n]).max(axis=1, keepdims=True)
    scale = np.maximum(scale, 1e-9 * scale.max())     # coordinates the magnet does not move
    np.testing.assert_allclose(fv.response / scale, ref.y[:n] / scale, atol=1e-6)


def test_the_plot_draws_the_lightest_and_heaviest_condition(tmp_path):
    from hopperid.design.plot import decay_cases, plot_design

    model = read_model(LOADED)
    d = design(model, (7.96, 7.96), 0.15, across=[Across("fill.m", 1.0, 9.0)])
    cases = decay_cases(d)
    assert [c[0] for c in cases] == ["fill.m = 1", "fill.m = 9"]
    from hopperid.model import get_parameter

    assert [get_parameter(m, "fill.m") for _, m in cases] == [1.0, 9.0]
    path = plot_design(d, model, tmp_path / "d.png")
    assert path.stat().st_size > 10_000


def test_modes_across_two_ranges_is_the_product_grid():
    from hopperid.model.conditions import judge_across

    grid, ranges = judge_across(read_model(LOADED), Criterion((7.0, 9.0)),
                                [Across("fill.m", 0.5, 10.0), Across("rod.c", 4e3, 6e3)])
    assert len(grid.conditions) == len(grid.axes[0]) * len(grid.axes[1]) >= 25
    rod = ranges[-1]                 # the rod mode: sqrt(c / m) moves with rod.c
    assert rod.frequency_hz[1] / rod.frequency_hz[0] == pytest.approx(np.sqrt(6 / 4), rel=0.02)


def test_bad_criteria_name_the_option():
    from hopperid.errors import OptionError

    with pytest.raises(OptionError, match=r"--required-ratio\) 1.2 must be in \[0, 1\)"):
        Criterion((7.0, 9.0), 1.2)
    with pytest.raises(OptionError, match=r"--settle-s\) -1 must be > 0"):
        Criterion((7.0, 9.0), 0.15, -1.0)
