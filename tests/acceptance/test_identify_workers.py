"""``identify_logs(..., workers=2)`` (what ``hopperid identify`` runs): the tests are
identified in forked processes at once, with the very result of one after the other and
every warning re-issued in the caller, in log order."""

from __future__ import annotations

import warnings

import hopperid.experiment.identify as identify_module
from hopperid.experiment.identify import identification_document, identify_logs


def test_two_workers_give_the_same_identification_and_warnings(campaign, both_identification,
                                                                monkeypatch):
    real = identify_module.read_log_cached

    def reading(path, **kw):  # a warning raised inside the worker (fork keeps the patch)
        warnings.warn(f"reading {path}", UserWarning)
        return real(path, **kw)

    monkeypatch.setattr(identify_module, "read_log_cached", reading)
    logs = [campaign.log("sweep"), campaign.log("hammer")]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel = identify_logs(logs, campaign.setups["bundled"], campaign.model, workers=2)
    assert [str(w.message) for w in caught if str(w.message).startswith("reading")] == \
        [f"reading {p}" for p in logs]
    assert identification_document(parallel) == identification_document(both_identification)
    assert parallel.warnings == both_identification.warnings
