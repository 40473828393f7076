"""Gap-aware FRF estimation (hopperid.frf.gaps) on known linear systems.

Oracles: a 3-DOF system simulated exactly (tests/frf/simulate.py) whole and with samples
removed; the whole record's values are the truth of the missing ones. The variance ratio
of random single drops against its closed form ``1 / (1 - p)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.frf.gaps import (
    LONG_RUN,
    MAX_RATIO,
    GapCost,
    gap_variance_ratio,
    refill_impact_force,
    refill_impact_gaps,
)
from hopperid.ingest.bandlimited import fill_gaps
from tests.frf.simulate import three_dof

FS = 200.0
#: Segment starts of :func:`impacts` (24000 samples, one every 2400), 2 samples early.
STARTS = np.arange(600 - 2, 24000 - 1200, 2400)


def impacts(n: int, every: int, rng: np.random.Generator) -> np.ndarray:
    """A hammer-like force: a 3-sample pulse every ``every`` samples, random peaks [N]."""
    x = np.zeros(n)
    for start in range(every // 4, n - every // 2, every):
        x[start:start + 3] = rng.uniform(50, 100) * np.array([0.5, 1.0, 0.5])
    return x[np.newaxis]


def chirp(n: int) -> np.ndarray:
    t = np.arange(n) / FS
    span = 0.8 * t[-1]
    phase = 2 * np.pi * (2 * t + 0.5 * (40 - 2) / span * t ** 2)
    return np.where(t < span, np.sin(phase), 0.0)[np.newaxis]


def guess(y: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Ingest's band-limited first guess, row by row."""
    return np.vstack([fill_gaps(row[np.newaxis], k) for row, k in zip(y, known)])


@pytest.fixture(scope="module")
def hammer_record():
    rng = np.random.default_rng(3)
    x = impacts(24000, 2400, rng)
    y = three_dof().simulate(x, FS)
    y = y + 1e-4 * np.std(y) * rng.standard_normal(y.shape)
    return x, y


def test_a_burst_in_an_impact_response_is_re_estimated_from_the_other_impacts(hammer_record):
    """Oracle: the whole record; the burst is 200 samples (1 s) starting 0.25 s after a hit."""
    x, y = hammer_record
    known = np.ones(y.shape, bool)
    known[1, 2400 * 3 + 650: 2400 * 3 + 850] = False     # 200 samples just after a hit
    first_guess = guess(y, known)
    err_guess = np.abs(first_guess - y)[~known].max()
    refilled = refill_impact_gaps(x, first_guess, known, STARTS, 2300)
    err = np.abs(refilled - y)[~known].max()
    assert err < 0.02 * np.abs(y[1]).max(), (err, err_guess)
    assert err < 0.1 * err_guess
    assert np.array_equal(refilled[known], first_guess[known])


def test_short_runs_keep_their_band_limited_fill(hammer_record):
    x, y = hammer_record
    known = np.ones(y.shape, bool)
    known[0, 5000:5000 + LONG_RUN - 1] = False
    first_guess = guess(y, known)
    refilled = refill_impact_gaps(x, first_guess, known, STARTS, 2300)
    assert np.array_equal(refilled, first_guess)


def test_random_single_drops_cost_about_the_record_length():
    rng = np.random.default_rng(4)
    x = chirp(12000)
    y = three_dof().simulate(x, FS)
    p = 0.002
    known_y = rng.random(y.shape) > p
    known_x = np.ones(x.shape, bool)
    f = np.fft.rfftfreq(12000, 1 / FS)
    ratio = gap_variance_ratio(x, y, known_x, known_y, FS, f[(f > 3) & (f < 30)])
    expected = 1 / known_y.mean(axis=1)
    assert np.all(ratio >= expected[:, None] - 1e-12)
    assert np.median(ratio) - 1 < 4 * p
    assert ratio.max() < MAX_RATIO


def test_a_sweep_burst_loses_the_band_the_sweep_crossed_then():
    """A 1 s burst while the chirp passes ~f0 takes the information at f0, not elsewhere."""
    x = chirp(12000)
    y = three_dof().simulate(x, FS)
    t = np.arange(12000) / FS
    span = 0.8 * t[-1]
    t0 = 20.0
    f0 = 2 + (40 - 2) / span * t0
    known_y = np.ones(y.shape, bool)
    known_y[:, int(t0 * FS): int(t0 * FS) + 200] = False
    f = np.linspace(3, 35, 400)
    ratio = gap_variance_ratio(x, y, np.ones(x.shape, bool), known_y, FS, f)
    cost = GapCost({"y": 600}, ratio, f)
    bands = cost.lost_bands_hz()
    assert any(a <= f0 <= b for a, b in bands), (f0, bands)
    assert sum(b - a for a, b in bands) < 5.0
    assert np.all(ratio[:, np.abs(f - f0) > 4] < 1.1)
    assert "carry no information" in cost.describe()


def test_no_gap_means_no_change(hammer_record):
    x, y = hammer_record
    known = np.ones(y.shape, bool)
    assert np.array_equal(refill_impact_gaps(x, y, known, STARTS, 2300), y)


def test_a_force_sample_dropped_at_a_pulse_is_solved_from_the_responses(hammer_record):
    """Oracle: the whole force record; the dropped sample is a pulse's peak."""
    x, y = hammer_record
    known = np.ones(x.shape, bool)
    peak = 2400 * 4 + 600 + 1
    quiet = 2400 * 6 + 700
    known[0, [peak, quiet, 2400 * 5 + 1000]] = False         # a peak and quiet samples
    first_guess = guess(x, known)
    assert abs(first_guess[0, peak] - x[0, peak]) > 0.1 * x[0, peak]
    solved, now_known = refill_impact_force(first_guess, y, known, np.ones(y.shape, bool),
                                            STARTS, 2300, 12)
    assert abs(solved[0, peak] - x[0, peak]) < 0.01 * x[0, peak]            # guess: > 10 %
    assert not now_known[0, quiet] and now_known[0, peak]    # the quiet ones keep the fill
    assert solved[0, quiet] == first_guess[0, quiet]
