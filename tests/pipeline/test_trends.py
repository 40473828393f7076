"""Trends: a drifting support stiffness is flagged, noise only is not.

The campaigns are built from the real results document of the bundled run: each test's
document is that one with the support stiffnesses scaled by a known factor, the updated
model's modes and margins recomputed by the model stage, and the identified frequencies
those modes' with 0.1 % noise (a campaign of ten real runs would take a minute).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from hopperid.model import assemble, modal_analysis, read_model, resonance_margins, set_parameters
from hopperid.pipeline.campaign import TestRecord, campaign_table
from hopperid.experiment.trends import find_trends, fit_trend, series_trend
from tests.pipeline.conftest import DATA

SUPPORTS = ("support.c_x", "support.c_y", "support.c_z")
OPERATING_HZ = 7.957747


@pytest.fixture(scope="module")
def base(bundled_run):
    """The bundled run's document and its model."""
    return bundled_run.result.document, read_model(DATA / "models" / "scaled_hopper.toml")


def _document(base, scale: float, rng: np.random.Generator) -> dict:
    doc, model = copy.deepcopy(base[0]), base[1]
    params = doc["update"]["parameters"]
    for key in SUPPORTS:
        params[key]["value"] *= scale
    modes = modal_analysis(assemble(set_parameters(model, {k: p["value"] for k, p in params.items()})))
    doc["model_modes"]["after"] = [{"frequency_hz": f, "damping_ratio": z}
                                   for f, z in zip(modes.frequency_hz, modes.damping_ratio)]
    for m in doc["modes"]:
        m["frequency_hz"] = modes.frequency_hz[m["model_mode"] - 1] * (1 + 1e-3 * rng.standard_normal())
    doc["margins"] = [dataclasses.asdict(m) for m in resonance_margins(
        modes.frequency_hz, modes.damping_ratio, (OPERATING_HZ, OPERATING_HZ), 0.15)]
    return doc


def _records(base, scales, seed: int = 0) -> list[TestRecord]:
    """Campaign records, one test per support-stiffness scale."""
    rng = np.random.default_rng(seed)
    return [TestRecord(f"t{i:02d}", i, (f"log{i}.mcap",), "ok", "", "", False, 0.0,
                       _document(base, float(s), rng)) for i, s in enumerate(scales)]


def test_theil_sen_and_mann_kendall_on_a_known_line():
    order = np.arange(10.0)
    slope, intercept, p, monotonic = fit_trend(order, 3.0 - 0.5 * order)
    assert (slope, intercept, monotonic) == (-0.5, 3.0, True)
    assert p < 1e-5
    _, _, p_flat, mono_flat = fit_trend(order, np.tile([1.0, 2.0], 5))
    assert p_flat > 0.5 and not mono_flat


def test_support_stiffness_drifting_down_two_percent_per_test_is_flagged(base):
    rng = np.random.default_rng(3)
    scales = 0.98 ** np.arange(10) * (1 + 0.01 * rng.standard_normal(10))
    table = campaign_table(_records(base, scales))
    trends = {(t.kind, t.item): t for t in find_trends(table, required_ratio=0.15)}
    cx = trends[("parameter", "support.c_x")]
    assert cx.flagged and cx.p_value < 1e-3
    assert cx.relative_change_per_test == pytest.approx(-0.02, abs=0.005)
    assert cx.statement.startswith("support.c_x value changes -1.") or \
        cx.statement.startswith("support.c_x value changes -2.")
    assert not trends[("parameter", "rod.c")].flagged
    # mode 2 (above 7.96 Hz) moves down toward the operating band: its margin shrinks
    margin2 = trends[("margin", "mode2")]
    assert margin2.flagged and margin2.slope_per_test < 0    # 10.4 Hz -> ~9.5 Hz (19 %)
    assert "at this rate it falls below 0.15 in about" in margin2.statement
    # mode 1 (below) moves away: its margin grows, not flagged
    assert not trends[("margin", "mode1")].flagged
    stricter = {(t.kind, t.item): t for t in find_trends(table, required_ratio=0.25)}
    assert "already below the required ratio" in stricter[("margin", "mode2")].statement


@pytest.mark.parametrize("seed", range(5))
def test_noise_only_is_not_flagged(base, seed):
    rng = np.random.default_rng(seed)
    scales = 1 + 0.01 * rng.standard_normal(10)
    trends = find_trends(campaign_table(_records(base, scales, seed)), required_ratio=0.15)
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
