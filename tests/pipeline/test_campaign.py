"""Campaigns: Dask vs serial, a broken log, the table and the campaign files."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from hopperid.errors import PipelineFileError
from hopperid.pipeline.campaign import resolve_tests, run_campaign
from hopperid.pipeline.results import read_results
from hopperid.pipeline.settings import load_pipeline
from tests.pipeline.conftest import write_campaign
from tests.pipeline.standin import process_test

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


def test_resolve_tests_orders_folders_and_names_them(tmp_path):
    path = write_campaign(tmp_path, [1.0, 0.99, 0.98])
    specs = resolve_tests(load_pipeline(path))
    assert [(s.name, s.order) for s in specs] == [("test000", 0), ("test001", 1), ("test002", 2)]
    assert all(s.logs[0].name == "sweep.json" for s in specs)


def test_tests_glob_matching_nothing_names_glob_and_file(tmp_path):
    path = write_campaign(tmp_path, [1.0])
    path.write_text(path.read_text().replace('"campaign/*/"', '"nowhere/*/"'))
    with pytest.raises(PipelineFileError, match=r"pipeline\.toml: campaign\.tests glob '.*nowhere/\*' matches nothing"):
        resolve_tests(load_pipeline(path))


def test_dask_campaign_with_broken_log_equals_serial(tmp_path):
    path = write_campaign(tmp_path, [1.0, 0.98, 0.96, 0.94], broken=2)
    dask = run_campaign(path, tmp_path / "dask", workers=2, use_cache=False, process=process_test,
                        plots=False)
    serial = run_campaign(path, tmp_path / "serial", serial=True, use_cache=False,
                          process=process_test, plots=False)
    assert dask.mode.startswith("dask local cluster") and serial.mode == "serial"
    assert_same_campaign(dask, serial)
    [failed] = dask.failed
    assert failed.name == "test002" and "LogFormatError" in failed.error
    assert "test002/sweep.json" in failed.error
    ok = [r for r in dask.records if r.status == "ok"]
    assert len(ok) == 3 and all((tmp_path / "dask" / "tests" / r.name / "report.md").exists() for r in ok)
    table = pd.read_parquet(dask.files["table"])
    row = table[(table["test"] == "test002")]
    assert list(row["status"]) == ["failed"] and "sweep.json" in row["error"].iloc[0]
    summary = json.loads(dask.files["summary"].read_text())
    assert summary["failed"] == ["test002"]
    assert "test002" in dask.files["report"].read_text()


def test_campaign_table_holds_modes_and_parameters(tmp_path):
    path = write_campaign(tmp_path, [1.0, 0.9, 0.8, 0.7, 0.6, 0.5])
    outcome = run_campaign(path, serial=True, process=process_test, plots=False)
    t = outcome.table
    cx = t[(t["kind"] == "parameter") & (t["item"] == "support.c_x") & (t["quantity"] == "value")]
    ratio = cx["value"].to_numpy() / 2.0e4
    np.testing.assert_allclose(ratio, [1.0, 0.9, 0.8, 0.7, 0.6, 0.5], rtol=0.01)
    f1 = t[(t["kind"] == "mode") & (t["item"] == "mode1") & (t["quantity"] == "frequency_hz")]
    assert len(f1) == 6 and f1["value"].is_monotonic_decreasing
    assert any(tr.flagged and tr.item == "support.c_x" for tr in outcome.trends)
    again = run_campaign(path, serial=True, process=process_test, plots=False)
    assert all(r.cache_hit for r in again.records)
    pd.testing.assert_frame_equal(again.table, outcome.table)


def test_campaign_cli(tmp_path, monkeypatch, capsys):
    import hopperid.pipeline.stages as stages_module
    from hopperid.cli import main

    monkeypatch.setattr(stages_module, "process_test", process_test)
    path = write_campaign(tmp_path, [1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7], broken=1)
    assert main(["campaign", str(path), "--serial", "--no-plots"]) == 1
    out, err = capsys.readouterr()
    assert "7 tests on serial" in out and "FAILED test001" in out and "LogFormatError" in out
    assert "7/7 (100 %)" in err
    assert "support.c_x value changes" in out


@pytest.mark.slow
def test_fifty_test_campaign_on_dask_equals_serial(tmp_path):
    scales = list(0.995 ** np.arange(50))
    path = write_campaign(tmp_path, scales, broken=17)
    dask = run_campaign(path, tmp_path / "dask", workers=2, use_cache=False, process=process_test,
                        plots=False)
    serial = run_campaign(path, tmp_path / "serial", serial=True, use_cache=False,
                          process=process_test, plots=False)
    assert_same_campaign(dask, serial)
    assert [r.name for r in dask.failed] == ["test017"]
    assert sum(r.status == "ok" for r in dask.records) == 49
