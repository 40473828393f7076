"""Stream checks against streams built with known defects."""

import numpy as np
import pytest

from hopperid.ingest.checks import check_stream, estimate_rate

T0 = 1_700_000_000_000_000_000


def test_rate_is_exact_for_regular_stamps_and_robust_to_jitter_and_gaps():
    rng = np.random.default_rng(4)
    n, period = 20_000, 1_000_000
    keep = np.ones(n, bool)
    keep[rng.choice(np.arange(1, n - 1), 500, replace=False)] = False
    ideal = T0 + np.arange(n) * period
    jitter = rng.integers(-50_000, 50_001, n)  # +-50 us on a 1 ms period
    rate, _ = estimate_rate(ideal[keep])
    assert rate == pytest.approx(1000.0, abs=1e-9)
    rate_j, periods = estimate_rate((ideal + jitter)[keep])
    assert abs(rate_j - 1000.0) < 0.01
    assert int((periods - 1).clip(0).sum()) == 500  # every dropped sample counted


def test_gaps_duplicates_backward_are_counted_and_located():
    stamps = T0 + np.array([0, 1, 2, 5, 6, 6, 7, 4, 8, 9, 10]) * 1_000_000  # 2 missing after 2; a duplicate; a jump back
    c = check_stream("/t", stamps, np.zeros((1, stamps.size)), ["a"])
    assert c.gaps == 2 + 3 and [(g.index, g.missing) for g in c.gap_locations] == [(3, 2), (8, 3)]
    assert c.duplicates == 1 and c.duplicate_indices == (5,)
    assert c.backward == 1 and c.backward_indices == (7,)
    assert c.gap_locations[0].time_s == pytest.approx(0.002)
    assert any("5 missing samples in 2 gaps" in w for w in c.warnings)
    assert any("1 stamps go backward" in w for w in c.warnings)


def test_nonfinite_counts_per_channel_with_first_index():
    v = np.zeros((3, 100))
    v[0, [10, 20]] = np.nan
    v[2, 50] = -np.inf
    c = check_stream("/t", T0 + np.arange(100) * 1000, v, ["a", "b", "c"])
    assert [(x.channel, x.count, x.first_index) for x in c.nonfinite] == [("a", 2, 10), ("b", 0, -1), ("c", 1, 50)]


def test_clipping_at_declared_full_scale_and_flat_extreme_runs():
    t = np.arange(1000) / 1000.0
    x = 30.0 * np.sin(2 * np.pi * 5 * t)
    clipped = np.clip(x, -20.0, 20.0)
    expected = int((np.abs(x) >= 20.0).sum())
    stamps = T0 + np.arange(1000) * 1_000_000
    declared = check_stream("/t", stamps, clipped[None, :], ["a"], full_scale=[20.0])
    assert declared.clipped[0].count == expected
    inferred = check_stream("/t", stamps, clipped[None, :], ["a"])  # flat runs at the extremes
    assert inferred.clipped[0].count == expected
    clean = check_stream("/t", stamps, x[None, :], ["a"])
    assert clean.clipped[0].count == 0 and clean.warnings == ()


def test_fewer_than_two_samples_give_nan_rate():
    c = check_stream("/t", np.array([T0]), np.zeros((1, 1)), ["a"])
    assert np.isnan(c.sample_rate_hz) and c.gaps == 0


def test_full_scale_length_is_checked():
    with pytest.raises(ValueError, match="2 full-scale values for 1 channels"):
        check_stream("/t", np.arange(3), np.zeros((1, 3)), ["a"], full_scale=[1.0, 2.0])


def test_constant_fields_are_not_clipped_but_a_flat_top_still_is():
    # A force sensor's unused fields (y, z, torques) are exact zeros: no range, no clipping,
    # with or without a declared full scale; a varying channel pinned at its extremes is.
    stamps = np.arange(1000, dtype=np.int64) * 1_000_000
    x = 30.0 * np.sin(2 * np.pi * np.arange(1000) / 100.0)
    values = np.vstack([np.zeros(1000), np.full(1000, 0.25), np.clip(x, -20.0, 20.0)])
    for full_scale in (None, [50.0, 50.0, float("nan")]):
        checks = check_stream("/rig/force", stamps, values, ["fy", "tz", "fx"], full_scale)
        counts = {c.channel: c.count for c in checks.clipped}
        assert counts["fy"] == 0 and counts["tz"] == 0
        assert counts["fx"] == int(np.sum(np.abs(x) >= 20.0))
        assert len(checks.warnings) == 1 and "channel fx" in checks.warnings[0]
    # a constant channel at the declared full scale is clipped
    pinned = check_stream("/t", stamps, np.full((1, 1000), 20.0), ["a"], full_scale=[20.0])
    assert pinned.clipped[0].count == 1000
