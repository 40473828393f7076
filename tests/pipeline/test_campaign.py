"""Campaigns: Dask vs serial, a broken log, the table and the campaign files, with the
real stages on hammer logs of the virtual rig whose supports soften from test to test."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from hopperid.errors import PipelineFileError
from hopperid.pipeline.campaign import resolve_tests, run_campaign
from hopperid.pipeline.results import read_results
from hopperid.pipeline.settings import load_pipeline
from tests.pipeline.conftest import BROKEN, SCALES, stages_once, write_campaign
from tests.acceptance.rig_logs import TRUE

process_test = stages_once
OK = [s for i, s in enumerate(SCALES) if i != BROKEN]

pytestmark = pytest.mark.filterwarnings("ignore:review.rrd not written")


def _without_time(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    doc["pipeline"].pop("created_utc")
    return doc


def assert_same_campaign(a, b) -> None:
    """Same table, same per-test documents (but creation time) and arrays."""
    pd.testing.assert_frame_equal(a.table, b.table, check_exact=True)
    assert [r.name for r in a.records] == [r.name for r in b.records]
    for ra, rb in zip(a.records, b.records):
        assert (ra.status, ra.error) == (rb.status, rb.error)
        if ra.status == "ok":
            assert _without_time(ra.document) == _without_time(rb.document)
            xa, xb = read_results(ra.out_dir).arrays, read_results(rb.out_dir).arrays
            assert xa.keys() == xb.keys()
            for k in xa:
                np.testing.assert_array_equal(xa[k], xb[k])


def test_resolve_tests_orders_folders_and_names_them(campaign_layout):
    specs = resolve_tests(load_pipeline(campaign_layout))
    assert [(s.name, s.order) for s in specs] == [(f"test{i:03d}", i) for i in range(len(SCALES))]
    assert all(s.logs[0].name == "hammer.mcap" for s in specs)


def test_tests_glob_matching_nothing_names_glob_and_file(campaign_layout):
    path = campaign_layout
    path.write_text(path.read_text().replace('"campaign/*/"', '"nowhere/*/"'))
    with pytest.raises(PipelineFileError, match=r"pipeline\.toml: campaign\.tests glob '.*nowhere/\*' matches nothing"):
        resolve_tests(load_pipeline(path))


@pytest.mark.slow
def test_dask_campaign_with_broken_log_equals_serial(campaign_project, tmp_path):
    path = campaign_project
    dask = run_campaign(path, tmp_path / "dask", workers=2, use_cache=False, plots=False)
    serial = run_campaign(path, tmp_path / "serial", serial=True, use_cache=False, plots=False)
    assert dask.mode.startswith("dask local cluster") and serial.mode == "serial"
    assert_same_campaign(dask, serial)
    [failed] = dask.failed
    assert failed.name == "test002" and "test002/hammer.mcap" in failed.error
    ok = [r for r in dask.records if r.status == "ok"]
    assert len(ok) == len(OK)
    assert all((tmp_path / "dask" / "tests" / r.name / "report.md").exists() for r in ok)
    table = pd.read_parquet(dask.files["table"])
    row = table[(table["test"] == "test002")]
    assert list(row["status"]) == ["failed"] and "hammer.mcap" in row["error"].iloc[0]
    summary = json.loads(dask.files["summary"].read_text())
    assert summary["failed"] == ["test002"]
    assert "test002" in dask.files["report"].read_text()


@pytest.mark.slow
def test_campaign_table_holds_modes_and_parameters(campaign_project, tmp_path):
    outcome = run_campaign(campaign_project, tmp_path / "out", serial=True, process=process_test,
                           plots=False)
    [failed] = outcome.failed
    assert failed.name == "test002" and "test002/hammer.mcap" in failed.error
    t = outcome.table
    for key in ("support.c_x", "support.c_y", "support.c_z"):    # the rig's true values
        row = t[(t["kind"] == "parameter") & (t["item"] == key) & (t["quantity"] == "value")]
        np.testing.assert_allclose(row["value"].to_numpy() / TRUE[key], OK, rtol=0.01)
    f1 = t[(t["kind"] == "mode") & (t["item"] == "mode1") & (t["quantity"] == "frequency_hz")]
    assert len(f1) == len(OK) and f1["value"].is_monotonic_decreasing
    assert any(tr.flagged and tr.item == "support.c_x" for tr in outcome.trends)
    again = run_campaign(campaign_project, tmp_path / "out", serial=True, process=process_test,
                         plots=False)
    assert all(r.cache_hit for r in again.records if r.status == "ok")
    pd.testing.assert_frame_equal(again.table, outcome.table)


@pytest.mark.slow
def test_campaign_cli(campaign_project, tmp_path, monkeypatch, capsys):
    import hopperid.pipeline.stages as stages_module
    from hopperid.cli import main

    monkeypatch.setattr(stages_module, "process_test", process_test)
    assert main(["campaign", str(campaign_project), "--out", str(tmp_path / "out"), "--serial",
                 "--no-plots"]) == 1
    out, err = capsys.readouterr()
    n = len(SCALES)
    assert f"{n} tests on serial" in out and "FAILED test002" in out and "LogFormatError" in out
    assert f"{n}/{n} (100 %)" in err
    assert "support.c_x value changes" in out


@pytest.mark.slow
def test_twelve_test_campaign_on_dask_equals_serial(tmp_path, rig_campaign):
    scales = list(0.97 ** np.arange(12))
    path = write_campaign(tmp_path / "twelve", rig_campaign, scales, broken=7)
    dask = run_campaign(path, tmp_path / "dask", workers=2, use_cache=False, plots=False)
    serial = run_campaign(path, tmp_path / "serial", serial=True, use_cache=False, plots=False)
    assert_same_campaign(dask, serial)
    assert [r.name for r in dask.failed] == ["test007"]
    assert sum(r.status == "ok" for r in dask.records) == 11
