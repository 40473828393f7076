"""``identify_logs(..., workers=2)`` (what ``hopperid identify`` runs): the tests are
identified in forked processes at once, with the very result of one after the other and
every warning re-issued in the caller, in log order."""

from __future__ import annotations

import warnings

import pytest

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


@pytest.mark.slow
def test_update_with_two_workers_gives_the_same_update(campaign):
    """``update_from_logs(..., workers=2)`` (what ``hopperid update`` runs on idle cores)
    reads and estimates the logs' FRFs in forked processes: the same parameters, std and
    warnings as one after the other."""
    from hopperid.experiment.update import update_from_logs

    logs = [campaign.log("sweep"), campaign.log("hammer")]
    free = ["support.c_x", "support.c_z", "rod.c"]
    results = []
    for workers in (1, 2):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = update_from_logs(logs, campaign.setups["bundled"], campaign.model, free,
                                      workers=workers)
        results.append((result, [str(w.message) for w in caught]))
    (one, warned_one), (two, warned_two) = results
    assert one.converged and list(one.parameters) == free
    assert one.parameters == two.parameters and one.measurement == two.measurement
    assert one.verdict == two.verdict and warned_one == warned_two
