"""``hopperid.run`` / ``hopperid run`` with the stand-in process_test."""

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
from hopperid.pipeline.results import read_results
from hopperid.pipeline.run import run
from tests.pipeline.standin import process_test, write_fake_log

pytestmark = pytest.mark.filterwarnings("ignore:review.rrd not written")


def test_every_output_written_and_round_trips(project):
    outcome = run(project, process=process_test)
    out = project.parent / "results"
    for name in ("results.json", "modes.csv", "arrays.npz", "updated_model.toml", "report.md"):
        assert (out / name).is_file(), name
    back = read_results(out)
    assert back.document == json.loads(json.dumps(outcome.result.document))
    assert back.updated_model_toml == outcome.result.updated_model_toml
    assert set(back.arrays) == set(outcome.result.arrays)
    for key, value in outcome.result.arrays.items():
        np.testing.assert_array_equal(back.arrays[key], value)
    assert np.iscomplexobj(back.arrays["frf.sweep.H"])


def test_modes_csv_matches_the_document(project):
    outcome = run(project, process=process_test, plots=False)
    table = pd.read_csv(outcome.files["modes"])
    modes = outcome.result.document["modes"]
    assert len(table) == len(modes)
    np.testing.assert_allclose(table["frequency_hz"], [m["frequency_hz"] for m in modes])
    np.testing.assert_allclose(table["damping_ratio_std"], [m["damping_ratio_std"] for m in modes])
    np.testing.assert_allclose(table["shape.theta_z1"], [m["shape"]["theta_z1"] for m in modes])
    assert list(table["model_mode"]) == [m["model_mode"] for m in modes]


def test_report_references_pngs_that_exist(project):
    outcome = run(project, process=process_test)
    again = run(project, process=process_test)
    assert again.cache_hit and again.files == outcome.files     # outputs reused, not redrawn
    text = outcome.files["report"].read_text()
    linked = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    # the stand-in's model file is a placeholder: no mode-shape wireframes (warned)
    assert set(linked) == {"frf_sweep.png", "frf_sweep_all.png", "stabilization.png",
                           "margins.png"}
    for name in linked:
        data = (outcome.out_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert outcome.result.document["verdict"] in text


def test_cache_hit_on_rerun_and_miss_after_log_change(project):
    calls = []

    def counted(settings, logs):
        calls.append(logs)
        return process_test(settings, logs)

    first = run(project, process=counted, plots=False)
    second = run(project, process=counted, plots=False)
    assert (first.cache_hit, second.cache_hit, len(calls)) == (False, True, 1)
    assert second.cache_key == first.cache_key
    assert second.result.document == first.result.document
    write_fake_log(project.parent / "logs" / "hammer.json", 1.0, 99)
    third = run(project, process=counted, plots=False)
    assert not third.cache_hit and len(calls) == 2 and third.cache_key != first.cache_key
    fourth = run(project, use_cache=False, process=counted, plots=False)
    assert not fourth.cache_hit and len(calls) == 3


def test_rerun_with_plots_after_a_run_without_draws_them(project):
    run(project, process=process_test, plots=False)
    second = run(project, process=process_test)
    assert second.cache_hit and (second.out_dir / "margins.png").is_file()
    assert "plot.margins" in second.files


def test_cache_misses_when_a_setting_or_the_model_changes(project):
    first = run(project, process=process_test, plots=False)
    project.write_text(project.read_text().replace("required_ratio = 0.15", "required_ratio = 0.2"))
    assert run(project, process=process_test, plots=False).cache_key != first.cache_key
    (project.parent / "model.toml").write_text("[model]\nname = 'changed'\n")
    assert not run(project, process=process_test, plots=False).cache_hit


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
    assert "processing 2 log(s)" in err
    assert "computed; cache stored" in out and "verdict: clear" in out
    assert re.search(r"mode 1: f = 6\.\d\d ± 0\.01 Hz, zeta = 0\.0\d\d ± 0\.001, MAC 0\.950 to model mode 1\n", out)
    assert "support.c_x = 20 000 ± 200 N/m (initial 20 000 N/m)" in out
    assert main(["run", str(project), "--json", "--quiet", "--no-plots"]) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["cache_hit"] is True and doc["results"]["verdict"] == "clear" and err == ""


def test_cli_bad_pipeline_exits_2(project, capsys):
    project.write_text(project.read_text() + "\n[frf]\n")
    assert main(["run", str(project)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
