"""Issues 11 and 23 acceptance: the update's std against the truth over many virtual rigs,
reconciliation of rigs with the ordinary lab faults, and rigs whose truth the model cannot
reach (a 3-10 kg load in the hopper, a rod 12 % heavier: :func:`model_form_rig`) (:mod:`tests.acceptance.coverage`:
random true parameters within +-8 %, a 60 s sweep and a 60 s hammer test at 200 Hz, the
8 shared parameters free; faulty rigs add 3 mm mounting offsets, 1.5 % sensitivity
errors, 0-0.25 ms DAQ delays and a panel resonance under one sensor axis).

The oracle is each rig's truth sidecar. Slow (the logs are simulated once and cached).
"""

from __future__ import annotations

import pytest

from hopperid.rig.sensors import LabFaults
from tests.acceptance.coverage import LOADED_MODEL_FILE, SHARED, Rig, coverage, model_form_rig, \
    rig, update_rig
from tests.updating.synthetic import blamed_channels

pytestmark = pytest.mark.slow

CLEAN, FAULTY, FORM = range(8), range(4), range(4)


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


def test_faulty_rigs_call_no_healthy_channel_a_sensor_fault(faulty):
    for o in faulty:
        assert not blamed_channels(o.result), (o.rig.faults, o.result.verdict)


@pytest.fixture(scope="module")
def panel_27():
    return [update_rig(rig(s, True, panel_hz=27.0)) for s in FAULTY]


def test_27_hz_panels_named_no_sensor_blamed_stiffness_within_1_percent(panel_27):
    # issue 23's lab-fault rigs: the panel at 27 Hz under one hopper sensor axis
    for o in panel_27:
        r, panel = o.result, o.rig.faults.panel
        hits = [e for e in r.exclusions if e.channel == panel.channel
                and e.kind == "local-resonance" and abs(e.peak_hz - 27.0) < 1.0]
        assert hits and f"{panel.channel}: a resonance near 27" in r.verdict, r.verdict
        assert not blamed_channels(r), r.verdict
        assert max(abs(o.relative_error[n]) for n in SHARED if ".c" in n) <= 0.01


@pytest.fixture(scope="module")
def model_form():
    return [update_rig(model_form_rig(s)) for s in FORM]


@pytest.fixture(scope="module")
def model_form_freed():
    out = []
    for s in FORM:
        r = model_form_rig(s)
        out.append(update_rig(r, SHARED + ("fill.m",), LOADED_MODEL_FILE) if r.form == "load"
                   else update_rig(r, SHARED + ("rod.m",)))
    return out


def test_model_form_rigs_say_so_and_name_the_mass(model_form):
    for o in model_form:
        r = o.result
        assert r.status != "reconciled", r.verdict
        assert not blamed_channels(r), r.verdict
        named = [c.name for c in r.diagnosis.candidates]
        want = ("hopper.m",) if o.rig.form == "load" else ("rod.m",)
        assert named and named[0] in want, (o.rig, named)
        assert named[0] in r.verdict


def test_model_form_rigs_mass_found_when_freed(model_form_freed):
    for o in model_form_freed:
        mass = "fill.m" if o.rig.form == "load" else "rod.m"
        assert abs(o.relative_error[mass]) <= 0.02 and abs(o.z[mass]) <= 3, (o.rig, o.z)
        assert max(abs(o.relative_error[n]) for n in SHARED if ".c" in n) <= 0.01, o.relative_error
        assert not blamed_channels(o.result), o.result.verdict


def test_a_halved_sensitivity_and_a_flipped_sign_are_named_as_sensor_faults():
    # the converse: the model is right, two sensors are not
    base = rig(20)
    faulty = Rig(base.seed, base.true, LabFaults(sensitivity={"s2.y": 0.5, "s4.z": -1.0}))
    o = update_rig(faulty)
    kinds = {e.channel: e.kind for e in o.result.exclusions}
    assert kinds == {"s2.y": "sensor-gain", "s4.z": "sensor-sign"}, o.result.verdict
    assert set(o.result.flagged_channels) == {"s2.y", "s4.z"}
    assert max(abs(o.relative_error[n]) for n in SHARED if ".c" in n) <= 0.01
