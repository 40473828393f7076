"""Trends: a drifting support stiffness is flagged, noise only is not."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.pipeline.campaign import TestRecord, campaign_table
from hopperid.pipeline.settings import load_pipeline
from hopperid.pipeline.trends import find_trends, fit_trend, series_trend
from tests.pipeline.standin import process_test, write_fake_log


def _records(tmp_path, scales) -> list[TestRecord]:
    """Campaign records from the stand-in, one test per support-stiffness scale."""
    settings = load_pipeline(tmp_path / "pipeline.toml")
    records = []
    for i, s in enumerate(scales):
        log = write_fake_log(tmp_path / f"log{i}.json", float(s), i)
        doc = process_test(settings, [log]).document
        records.append(TestRecord(f"t{i:02d}", i, (str(log),), "ok", "", "", False, 0.0, doc))
    return records


@pytest.fixture
def settings_file(project):
    return project.parent


def test_theil_sen_and_mann_kendall_on_a_known_line():
    order = np.arange(10.0)
    slope, intercept, p, monotonic = fit_trend(order, 3.0 - 0.5 * order)
    assert (slope, intercept, monotonic) == (-0.5, 3.0, True)
    assert p < 1e-5
    _, _, p_flat, mono_flat = fit_trend(order, np.tile([1.0, 2.0], 5))
    assert p_flat > 0.5 and not mono_flat


def test_support_stiffness_drifting_down_two_percent_per_test_is_flagged(settings_file):
    rng = np.random.default_rng(3)
    scales = 0.98 ** np.arange(10) * (1 + 0.01 * rng.standard_normal(10))
    table = campaign_table(_records(settings_file, scales))
    trends = {(t.kind, t.item): t for t in find_trends(table, required_ratio=0.15)}
    cx = trends[("parameter", "support.c_x")]
    assert cx.flagged and cx.p_value < 1e-3
    assert cx.relative_change_per_test == pytest.approx(-0.02, abs=0.005)
    assert cx.statement.startswith("support.c_x value changes -1.") or \
        cx.statement.startswith("support.c_x value changes -2.")
    assert not trends[("parameter", "rod.c")].flagged
    # mode 2 (above 7.96 Hz) moves down toward the operating band: its margin shrinks
    margin2 = trends[("margin", "mode2")]
    assert margin2.flagged and margin2.slope_per_test < 0
    assert "already below the required ratio" in margin2.statement  # 9.4 Hz -> ~8.6 Hz
    # mode 1 (below) moves away: its margin grows, not flagged
    assert not trends[("margin", "mode1")].flagged


@pytest.mark.parametrize("seed", range(5))
def test_noise_only_is_not_flagged(settings_file, seed):
    rng = np.random.default_rng(seed)
    scales = 1 + 0.01 * rng.standard_normal(10)
    trends = find_trends(campaign_table(_records(settings_file, scales)), required_ratio=0.15)
    assert len(trends) > 20
    assert [t.statement for t in trends if t.flagged] == []


def test_small_but_significant_change_is_not_flagged():
    order = np.arange(12.0)
    values = 100 * (1 - 0.001 * order)       # significant but only 1.1 % over the campaign
    t = series_trend("parameter", "support.c_z", "value", order, values)
    assert t.p_value < 1e-6 and not t.flagged


def test_margin_shrinking_every_test_is_flagged_even_when_mann_kendall_is_weak():
    order = np.arange(5.0)
    values = np.array([0.40, 0.36, 0.33, 0.31, 0.30])    # n = 5: exact MK p = 0.017
    t = series_trend("margin", "mode2", "margin_ratio", order, values, direction=-1,
                     required_ratio=0.15)
    assert t.p_value > 0.01 and t.monotonic and t.flagged
    grow = series_trend("margin", "mode1", "margin_ratio", order, values[::-1], direction=-1)
    assert grow.monotonic and not grow.flagged
