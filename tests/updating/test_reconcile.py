"""Reconciliation on synthetic FRFs with known faults: channel gains and sensor delays are
estimated, a local resonance under one channel is found, described and left out, and the
reported std covers the truth across seeds (independent lines: the std is checkable)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hopperid.updating import ReconcileOptions, update_model
from hopperid.updating.reconcile import Exclusion, parse_exclusion
from tests.updating.synthetic import CHANNEL_NAMES as NAMES
from tests.updating.synthetic import TRUE_SHARED, measured, named, nominal_model, true_model

GRID = np.arange(2.0, 45.0, 0.1)
PANEL_HZ, PANEL_ZETA = 38.0, 0.02


def _faulty(test, gains, delays_s, panel_channel):
    """``test`` as faulty sensors read it: gains, delays per sensor, a panel on one axis."""
    f = test.frequency_hz
    s = 2j * np.pi * f
    w = 2 * np.pi * PANEL_HZ
    panel = (2 * PANEL_ZETA * w * s + w * w) / (s * s + 2 * PANEL_ZETA * w * s + w * w)
    h = test.H * gains[:, None, None] * np.exp(-s[None, None, :] * np.repeat(delays_s, 3)[:, None, None])
    k = NAMES.index(panel_channel)
    h[k] *= panel
    return replace(test, H=h, channel_names=NAMES)


@pytest.fixture(scope="module")
def faulty_result():
    rng = np.random.default_rng(11)
    truth = true_model()
    gains = 1 + 0.015 * rng.standard_normal(18)
    delays = rng.uniform(0, 0.25e-3, 6)
    tests = [_faulty(measured(truth, ref, rng, GRID, rel=0.01), gains, delays, "s3.z")
             for ref in ("magnet", "hammer")]
    return update_model(nominal_model(), tests, list(TRUE_SHARED), tolerances=True), gains, delays


def test_faults_reconciled_not_refused(faulty_result):
    result, gains, delays = faulty_result
    assert result.converged and result.status in ("reconciled", "best-effort")
    for name in ("support.c_x", "support.c_y", "support.c_z", "rod.c"):
        assert abs(result.parameters[name].value / TRUE_SHARED[name] - 1) < 0.01, name


def test_panel_channel_named_with_its_band(faulty_result):
    result = faulty_result[0]
    hits = [e for e in result.exclusions if e.channel == "s3.z"]
    assert hits, result.misfit
    assert any(e.band_hz[0] <= PANEL_HZ <= e.band_hz[1] for e in hits)
    assert any(abs(e.peak_hz - PANEL_HZ) < 1.0 and "resonance" in e.reason for e in hits)
    assert "s3.z" in result.verdict
    assert max(result.exclusions, key=lambda e: e.excess).channel == "s3.z"


def test_gains_and_delays_estimated(faulty_result):
    result, gains, delays = faulty_result
    for k, name in enumerate(NAMES):
        if name == "s3.z":
            continue
        est, std = result.measurement[f"gain.{name}"], result.measurement_std[f"gain.{name}"]
        assert abs(est - gains[k]) < max(4 * std, 0.003), (name, est, gains[k], std)
    # delays relative to the force: their differences between sensors are what FRFs fix
    est = np.array([result.measurement[f"delay_ms.{s}"] for s in ("s1", "s2", "s4", "s5", "rod")])
    true = 1e3 * delays[[0, 1, 3, 4, 5]]
    assert np.max(np.abs((est - est.mean()) - (true - true.mean()))) < 0.03


@pytest.mark.slow
def test_miswired_channel_flagged():
    rng = np.random.default_rng(5)
    truth = true_model()
    gains = np.ones(18)
    gains[NAMES.index("s2.y")] = 0.5            # half the sensitivity: a wrong range
    tests = [_faulty(measured(truth, ref, rng, GRID, rel=0.01), gains, np.zeros(6), "s1.x")
             for ref in ("magnet", "hammer")]
    tests = [replace(t, H=t.H) for t in tests]
    result = update_model(nominal_model(), tests, list(TRUE_SHARED), tolerances=True)
    assert "s2.y" in result.flagged_channels
    assert "miswired" in result.verdict


def test_user_exclusion_overrides(faulty_result):
    rng = np.random.default_rng(3)
    tests = [named(measured(true_model(), ref, rng, GRID)) for ref in ("magnet", "hammer")]
    user = parse_exclusion("s1.x:10-20")
    result = update_model(nominal_model(), tests, ["support.c_x", "rod.c"],
                          reconcile=ReconcileOptions(gross_errors=False, exclusions=[user]))
    assert result.exclusions == (Exclusion("*", "s1.x", (10.0, 20.0), "set by the user"),)
    assert "s1.x 10.0-20.0 Hz" in result.misfit
    with pytest.raises(ValueError, match="CHANNEL"):
        parse_exclusion("s1.x:ten-20")


def _z_scores(seeds, grid):
    z = []
    for seed in seeds:
        rng = np.random.default_rng(100 + seed)
        tests = [named(measured(true_model(), ref, rng, grid, rel=0.02))
                 for ref in ("magnet", "hammer")]
        result = update_model(nominal_model(), tests, list(TRUE_SHARED), tolerances=True)
        z += [(result.parameters[n].value - v) / result.parameters[n].std
              for n, v in TRUE_SHARED.items()]
    return np.abs(z)


def test_std_covers_the_truth_fast():
    """3 seeds x 8 parameters on a coarse grid: no |error| beyond 3 std, not inflated."""
    z = _z_scores(range(3), np.arange(2.0, 45.0, 0.25))
    assert np.mean(z <= 2) >= 0.8 and np.max(z) <= 3.5, np.round(z, 2)
    assert np.median(z) >= 0.3, np.round(z, 2)


@pytest.mark.slow
def test_std_covers_the_truth_over_seeds():
    """Independent noise seeds: |error| / std over 8 seeds x 8 parameters."""
    z = _z_scores(range(8), GRID)
    assert np.mean(z <= 2) >= 0.9, np.round(z, 2)
    assert np.median(z) >= 0.3, np.round(z, 2)


def test_two_column_nnls_is_scipys():
    import scipy.optimize

    from hopperid.updating.reconcile import nnls2

    rng = np.random.default_rng(5)
    for k in range(200):
        a = rng.standard_normal((30, 2)) * rng.uniform(0.1, 10, 2)
        if k % 7 == 0:
            a[:, k % 2] = 0.0        # a column without information
        b = a @ rng.normal(0, 1, 2) + 0.3 * rng.standard_normal(30)
        np.testing.assert_allclose(nnls2(a, b), scipy.optimize.nnls(a, b)[0], atol=1e-10)


def _brute_force_resonance(f, ratio, weight):
    """The grid search of local_resonance written as the plain loop: a complex least-squares
    gain and residual at every ``(zeta, f_n)``, in that order, the first best kept."""
    s = 2j * np.pi * f
    mean = np.sum(weight * ratio) / np.sum(weight)
    total = np.sum(weight * np.abs(ratio - mean) ** 2)
    best = (np.nan, np.nan, 0.0)
    for zeta in (0.005, 0.01, 0.02, 0.05, 0.1):
        for fn in np.linspace(f[0], f[-1], min(400, 4 * len(f))):
            w = 2 * np.pi * fn
            t = (2 * zeta * w * s + w * w) / (s * s + 2 * zeta * w * s + w * w)
            g = np.sum(weight * np.conj(t) * ratio) / np.sum(weight * np.abs(t) ** 2)
            share = 1 - np.sum(weight * np.abs(ratio - g * t) ** 2) / total
            if share > best[2]:
                best = (fn, zeta, share)
    return best


@pytest.mark.parametrize("n_lines", [12, 150, 1300])
def test_local_resonance_is_the_grid_search(n_lines):
    """A base-excited SDOF planted in a noisy ratio is found where the plain loop finds it,
    with the same share; a flat ratio explains nothing."""
    from hopperid.updating.reconcile import local_resonance

    rng = np.random.default_rng(n_lines)
    f = np.linspace(20.0, 60.0, n_lines)
    s, w, zeta = 2j * np.pi * f, 2 * np.pi * 41.0, 0.02
    panel = (2 * zeta * w * s + w * w) / (s * s + 2 * zeta * w * s + w * w)
    noise = 0.02 * (rng.standard_normal(n_lines) + 1j * rng.standard_normal(n_lines))
    weight = rng.uniform(0.2, 1.0, n_lines)
    ratio = 0.97 * panel + noise
    fn, z, share = local_resonance(f, ratio, weight)
    ref = _brute_force_resonance(f, ratio, weight)
    assert (fn, z) == pytest.approx(ref[:2], rel=1e-12) and share == pytest.approx(ref[2], abs=1e-12)
    if n_lines > 100:                            # enough lines to resolve the planted one
        assert abs(fn - 41.0) < 0.2 and z == 0.02 and share > 0.9
    flat = local_resonance(f, np.ones(n_lines, complex), weight)
    assert np.isnan(flat[0]) and flat[2] == 0.0
