"""Diagnostics are data: callers decide by a finding's fields, never by a warning's text."""

from __future__ import annotations

import pickle
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from hopperid import forked
from hopperid.exchange import identify as uff_identify
from hopperid.findings import (LOW_COHERENCE, NOTE, REFINEMENT_DIVERGED, Finding,
                               FindingWarning, findings_of, warn_finding)
from hopperid.frf._checks import warn_low_coherence
from hopperid.measurement.frfs import summarize_findings


def _caught(action):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        action()
    return caught


def test_the_estimators_low_coherence_is_a_finding_of_its_channel_and_bands():
    f = np.arange(10.0, 20.0, 1.0)
    coherence = np.ones((3, f.size))
    coherence[1, 2:5] = 0.1                                   # 12-14 Hz on output 1
    caught = _caught(lambda: warn_low_coherence(f, coherence, np.ones(f.size, bool), 0.5))
    [found] = findings_of(caught)
    assert (found.kind, found.channel, found.band_hz) == (LOW_COHERENCE, 1, ((12.0, 14.0),))
    assert found.values == {"min_coherence": 0.5, "lines": 3}
    assert str(caught[0].message) == found.render() == "outputs[1]: " + found.text


def test_findings_are_named_and_folded_by_kind_not_by_wording():
    found = [Finding(LOW_COHERENCE, f"worded differently {k}", channel=k) for k in range(3)]
    found.append(Finding(NOTE, "a plain note"))
    found.append(Finding(NOTE, "a plain note"))
    out = summarize_findings(found, ["a.x", "a.y", "b.z"])
    assert [f.kind for f in out] == [LOW_COHERENCE, NOTE]
    assert out[0].values["channels"] == 3 and out[0].text.startswith("3 channels (a.x, a.y, b.z)")
    two = summarize_findings(found[:2], ["a.x", "a.y", "b.z"])
    assert [f.render() for f in two] == ["a.x: worded differently 0", "a.y: worded differently 1"]


def test_a_finding_survives_pickling_and_the_forked_jobs():
    finding = Finding(REFINEMENT_DIVERGED, "text", source="s.mcap", values={"x": 1.0})
    back = pickle.loads(pickle.dumps(FindingWarning(finding)))
    assert back.finding == finding and str(back) == "s.mcap: text"
    rebuilt = FindingWarning(*FindingWarning(finding).args)    # as pytest-xdist rebuilds it
    assert str(rebuilt) == "s.mcap: text" and rebuilt.finding.kind == NOTE
    if not forked.can_fork():
        pytest.skip("no fork on this platform")

    def job():
        warn_finding(finding)
        return 1

    caught = _caught(lambda: forked.run_jobs([job, job], workers=2))
    assert findings_of(caught, REFINEMENT_DIVERGED) == [finding, finding]  # one per job


@pytest.mark.parametrize("kind, diverged", [(REFINEMENT_DIVERGED, True), (NOTE, False)])
def test_a_diverged_refinement_is_told_by_its_kind(monkeypatch, kind, diverged):
    """A divergence reworded is still one; a note that says "diverged" is not."""
    modal = SimpleNamespace(modes=(), settings={})

    def fake(f, H, band, orders, variance):
        warn_finding(Finding(kind, "the poles diverged" if kind == NOTE else "went astray"))
        return modal

    monkeypatch.setattr(uff_identify, "_identify", fake)
    monkeypatch.setattr(uff_identify, "dataclasses", SimpleNamespace(replace=lambda m, **kw: m))
    key, _, _ = uff_identify.best_attempt(np.arange(5.0), np.zeros((1, 1, 5)), (1.0, 4.0),
                                          [[2, 3], [2, 4]], None)
    assert key[0] is (not diverged)
