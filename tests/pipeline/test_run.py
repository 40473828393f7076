"""``hopperid.run`` / ``hopperid run`` with the real stages on the bundled hammer log
(each distinct input computed once: ``tests/pipeline/conftest.py``)."""

from __future__ import annotations

import json
import re
import sys
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hopperid.pipeline.stages as stages_module
from hopperid.cli import main
from hopperid.pipeline.cache import cache_key, load_cached
from hopperid.pipeline.results import read_results
from hopperid.pipeline.run import run
from hopperid.pipeline.settings import load_pipeline, resolve_logs
from tests.pipeline.conftest import HAMMER, stages_once

process_test = stages_once

pytestmark = pytest.mark.filterwarnings("ignore:review.rrd not written")


def test_every_output_written_and_round_trips(plotted):
    _, outcome = plotted
    out = outcome.out_dir
    for name in ("results.json", "modes.csv", "arrays.npz", "updated_model.toml", "report.md"):
        assert (out / name).is_file(), name
    back = read_results(out)
    assert back.document == json.loads(json.dumps(outcome.result.document))
    assert back.updated_model_toml == outcome.result.updated_model_toml
    assert set(back.arrays) == set(outcome.result.arrays)
    for key, value in outcome.result.arrays.items():
        np.testing.assert_array_equal(back.arrays[key], value)
    assert np.iscomplexobj(back.arrays["frf.0.H"])


def test_modes_csv_matches_the_document(project):
    outcome = run(project, process=process_test, plots=False)
    table = pd.read_csv(outcome.files["modes"])
    modes = outcome.result.document["modes"]
    assert len(table) == len(modes) == 7
    np.testing.assert_allclose(table["frequency_hz"], [m["frequency_hz"] for m in modes])
    np.testing.assert_allclose(table["damping_ratio_std"], [m["damping_ratio_std"] for m in modes])
    np.testing.assert_allclose(table["shape.theta_z1"], [m["shape"]["theta_z1"] for m in modes])
    assert list(table["model_mode"]) == [m["model_mode"] for m in modes]
    # no [identify] orders: sized to the hammer log (4 summed-power peaks, 1 reference:
    # 12 x 4 = 48, raised to the least, 60), and recorded
    test, = outcome.result.document["identify"]["tests"]
    assert test["orders"] == [2, 60] and test["orders_sized"] is True


def test_report_references_pngs_that_exist(plotted, project):
    _, outcome = plotted
    again = run(project, outcome.out_dir, process=process_test)
    assert again.cache_hit and again.files == outcome.files     # outputs reused, not redrawn
    text = outcome.files["report"].read_text()
    linked = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert set(linked) == {"frf_0_hammer.png", "frf_0_hammer_all.png", "stabilization.png",
                           "margins.png", "mode_shapes.png", "coverage.png"}
    for name in linked:
        data = (outcome.out_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert outcome.result.document["verdict"] in text


def test_cache_hit_on_rerun_and_miss_after_log_change(project, tmp_path):
    calls = []

    def counted(settings, logs):
        calls.append(logs)
        return process_test(settings, logs)

    first = run(project, process=counted, plots=False)
    second = run(project, process=counted, plots=False)
    assert (first.cache_hit, second.cache_hit, len(calls)) == (False, True, 1)
    assert second.cache_key == first.cache_key
    assert second.result.document == first.result.document
    # the key holds every log's content: a changed log is a miss (checked on the key,
    # which is what the cache looks up, without recomputing the test)
    settings = load_pipeline(project)
    copy = tmp_path / "hammer.mcap"
    copy.write_bytes(HAMMER.read_bytes())
    before = cache_key(settings, [copy])
    copy.write_bytes(HAMMER.read_bytes() + b"\0")
    after = cache_key(settings, [copy])
    assert len({before, after, first.cache_key}) == 3
    fourth = run(project, use_cache=False, process=counted, plots=False)
    assert not fourth.cache_hit and len(calls) == 2


def test_rerun_with_plots_after_a_run_without_draws_them(plotted):
    first, second = plotted
    assert not first.cache_hit and "plot.margins" not in first.files
    assert second.cache_hit and (second.out_dir / "margins.png").is_file()
    assert "plot.margins" in second.files


def test_cache_misses_when_a_setting_or_the_model_changes(project):
    first = run(project, process=process_test, plots=False)
    cache = first.out_dir / ".cache"
    logs = resolve_logs(load_pipeline(project))
    project.write_text(project.read_text().replace("required_ratio = 0.15", "required_ratio = 0.2"))
    setting = cache_key(load_pipeline(project), logs)
    model = project.parent / "model.toml"
    model.write_text(model.read_text().replace('name = "scaled_hopper"', 'name = "changed"', 1))
    changed = cache_key(load_pipeline(project), logs)
    assert len({first.cache_key, setting, changed}) == 3
    assert load_cached(cache, first.cache_key) is not None
    assert load_cached(cache, setting) is None and load_cached(cache, changed) is None


def test_out_overrides_and_review_written_when_available(project, tmp_path, monkeypatch):
    written = []
    fake = types.ModuleType("hopperid.review")
    fake.write_review = lambda inputs, path: (written.append(inputs), Path(path).write_bytes(b"rrd"))
    fake.INPUTS_FILE = "review-inputs.npz"
    fake.save_inputs = lambda inputs, path: (Path(path).write_bytes(b"npz"), Path(path))[1]
    monkeypatch.setitem(sys.modules, "hopperid.review", fake)
    project.write_text(project.read_text().replace("enabled = false", "enabled = true"))
    outcome = run(project, tmp_path / "elsewhere", process=process_test, plots=False)
    assert outcome.files["review"] == tmp_path / "elsewhere" / "review.rrd"
    assert written == [outcome.result.review_inputs]


def test_a_failing_review_is_a_warning_not_a_failure(project, monkeypatch):
    def fail(inputs, path):
        raise OSError("disk full")

    fake = types.ModuleType("hopperid.review")
    fake.write_review = fail
    fake.INPUTS_FILE = "review-inputs.npz"
    fake.save_inputs = lambda inputs, path: (Path(path).write_bytes(b"npz"), Path(path))[1]
    monkeypatch.setitem(sys.modules, "hopperid.review", fake)
    project.write_text(project.read_text().replace("enabled = false", "enabled = true"))
    with pytest.warns(UserWarning, match="review.rrd not written: OSError: disk full"):
        outcome = run(project, process=process_test, plots=False)
    assert "review" not in outcome.files and (outcome.out_dir / "results.json").exists()


def test_cli_summary_json_and_cache(project, monkeypatch, capsys):
    monkeypatch.setattr(stages_module, "process_test", process_test)
    assert main(["run", str(project), "--no-plots"]) == 0
    out, err = capsys.readouterr()
    assert "processing 1 log(s)" in err
    assert "computed; cache stored" in out and "verdict: 7 modes identified" in out
    assert "the operating frequency 7.96 Hz is clear of resonance" in out
    # the bundled hammer log: the worn rig's first mode at 6.06 Hz, c_x = 33 000 N/m
    assert re.search(r"mode 1: f = 6\.05\d+ ± 0\.0000\d Hz, zeta = 0\.015\d+ ± 0\.00000\d, "
                     r"MAC 1\.000 to initial model mode 1 \(updated model mode 1\)\n", out)
    assert re.search(r"support\.c_x = 33 0\d\d ± \d\d N/m \(initial 35 000 N/m\)", out)
    assert main(["run", str(project), "--json", "--quiet", "--no-plots"]) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["cache_hit"] is True and doc["results"]["verdict"].startswith("7 modes") and err == ""


def test_cli_bad_pipeline_exits_2(project, capsys):
    project.write_text(project.read_text() + "\n[frf]\n")
    assert main(["run", str(project)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
