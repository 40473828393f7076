"""Issue 11 acceptance: the update's std against the truth over many virtual rigs, and
reconciliation of rigs with the ordinary lab faults (:mod:`tests.acceptance.coverage`:
random true parameters within +-8 %, a 60 s sweep and a 60 s hammer test at 200 Hz, the
8 shared parameters free; faulty rigs add 3 mm mounting offsets, 1.5 % sensitivity
errors, 0-0.25 ms DAQ delays and a panel resonance under one sensor axis).

The oracle is each rig's truth sidecar. Slow (the logs are simulated once and cached).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.acceptance.coverage import SHARED, coverage, rig, update_rig

pytestmark = pytest.mark.slow

CLEAN, FAULTY = range(8), range(4)


@pytest.fixture(scope="module")
def clean():
    return [update_rig(rig(s)) for s in CLEAN]


@pytest.fixture(scope="module")
def faulty():
    return [update_rig(rig(s, True)) for s in FAULTY]


def _worst(outcomes, kind):
    return max(abs(o.relative_error[n]) for o in outcomes for n in SHARED if f".{kind}" in n)


def test_clean_rigs_no_regression(clean):
    assert _worst(clean, "c") <= 0.003 and _worst(clean, "b") <= 0.03


def test_clean_rigs_std_not_inflated(clean):
    assert coverage(clean)["median_abs_z"] >= 0.3, coverage(clean)


def test_clean_rigs_coverage(clean):
    assert coverage(clean)["within_2_std"] >= 0.9, coverage(clean)


def test_faulty_rigs_reconciled(faulty):
    assert all(o.result.converged and o.result.status != "failed" for o in faulty)
    assert _worst(faulty, "c") <= 0.01


def test_faulty_rigs_name_the_panel_and_its_band(faulty):
    for o in faulty:
        panel = o.rig.faults.panel
        hits = [e for e in o.result.exclusions if e.channel == panel.channel]
        assert hits, (panel, o.result.misfit)
        assert any(abs(e.peak_hz - panel.frequency_hz) < 1.0 and "resonance" in e.reason
                   for e in hits), (panel, [e.reason for e in hits])
        assert panel.channel in o.result.verdict


def test_faulty_rigs_coverage(faulty):
    assert coverage(faulty)["within_2_std"] >= 0.8, coverage(faulty)
