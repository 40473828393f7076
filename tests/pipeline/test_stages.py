"""The real stages on the bundled sample data: results document, arrays and review.

Oracles: the truth sidecars the virtual rig wrote next to the bundled logs (true
parameters and modes), and the pipeline's own results.json for the review recording.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from hopperid.pipeline.results import read_results
from hopperid.pipeline.settings import load_pipeline
from tests.pipeline.conftest import BUNDLED

ROOT = Path(__file__).parents[2]
PIPELINE = ROOT / "pipelines" / "scaled_hopper.toml"


@pytest.fixture(scope="module")
def bundled(bundled_run):
    """(settings, result, results folder) of the real run on the bundled data."""
    return load_pipeline(PIPELINE), bundled_run.result, bundled_run.out_dir


def test_run_with_the_real_stages_writes_every_output(bundled_run):
    assert not bundled_run.cache_hit
    for name in ("document", "modes", "arrays", "model", "review", "review_inputs"):
        assert bundled_run.files[name].is_file(), name
    assert [p.name for p in bundled_run.logs] == ["chirp.mcap", "hammer.mcap"]


def test_review_of_the_run_folder_works_from_its_files(bundled_run, tmp_path):
    """``hopperid review DIR`` on what ``run`` wrote (its review-inputs.npz survives the
    output set being moved into place)."""
    import shutil

    from hopperid.cli import main

    folder = tmp_path / "copy"
    shutil.copytree(bundled_run.out_dir, folder)
    assert main(["review", str(folder)]) == 0
    assert (folder / "review-1.rrd").stat().st_size > 100_000


def test_a_second_run_is_a_cache_hit_with_the_same_results(bundled_run):
    from hopperid.pipeline.run import run

    again = run(PIPELINE, bundled_run.out_dir, plots=False)
    assert again.cache_hit and again.cache_key == bundled_run.cache_key
    assert read_results(again.out_dir).document == read_results(bundled_run.out_dir).document


def truth(name):
    return json.loads((ROOT / "data" / "logs" / f"{name}.truth.json").read_text())


def test_modes_match_the_rigs_truth(bundled):
    _, result, _ = bundled
    t = truth("hammer")
    modes = result.document["modes"]
    assert len(modes) == 7                       # sweep + hammer: every mode, nothing spurious
    for m in modes:
        k = m["model_mode"] - 1                  # mode numbers are 1-based in the document
        assert abs(m["frequency_hz"] / t["frequency_hz"][k] - 1) < 0.002
        assert abs(m["damping_ratio"] / t["damping_ratio"][k] - 1) < 0.03


def test_updated_parameters_match_the_rigs_truth(bundled):
    _, result, _ = bundled
    t = truth("chirp")
    true = {**t["nominal_parameters"], **t["true_parameters"]}
    params = result.document["update"]["parameters"]
    for name, p in params.items():
        expected = true.get(name)
        if expected is None:        # a parameter the rig left at its model-file value
            expected = p["initial"]
        tol = 0.003 if ".c" in name else 0.03
        assert abs(p["value"] / expected - 1) < tol, (name, p["value"], expected)


def test_results_files_round_trip(bundled):
    _, result, out = bundled
    again = read_results(out)
    assert again.document["modes"] == json.loads(json.dumps(result.document["modes"]))
    for key, value in result.arrays.items():
        np.testing.assert_array_equal(again.arrays[key], value)


def test_review_recording_holds_what_the_results_say(bundled, tmp_path):
    from hopperid.review import write_review
    from tests.review.readback import column, read_entities

    _, result, _ = bundled
    path = write_review(result.review_inputs, tmp_path / "review.rrd")
    ents = read_entities(path)
    doc = result.document
    # one FRF plot per channel and excitation, for every test (in its grid of small plots)
    titles = [t for k in ents if k.startswith("frf_grid/") and k.endswith("/frame")
              for t in column(ents[k], "Points2D:labels")[0] if " / " in t]
    titles = [t.split(" (")[0] for t in titles]   # "(updated model: no modelled response)" apart
    expected = {f"{c} / {i}" for f in doc["frfs"] for c in f["channels"] for i in f["inputs"]}
    assert set(titles) == expected and len(titles) == sum(len(f["channels"]) * len(f["inputs"]) for f in doc["frfs"])
    # one animation per mode (model and measured)
    model_modes = {k.split("/")[1] for k in ents if k.startswith("modes/") and "/model" in k}
    assert len(model_modes) == len(doc["model_modes"]["before"])
    # the modal table shows the identified values
    row = column(ents["modal/table"], "TextDocument:text")[0]
    table = row[0] if isinstance(row, list) else row
    from hopperid.formatting import uncertain_parts
    for m in doc["modes"]:   # rounded to its std
        assert f"| {uncertain_parts(m['frequency_hz'], m['frequency_std_hz'] or float('nan'))[0]} |" in table
    # one step per update iteration (the accepted ones: the count the verdict states)
    update = result.review_inputs.update
    accepted = [h for h in doc["update"]["history"] if h["accepted"]]   # the count stated
    assert update.iterations - 1 == doc["update"]["n_iterations"] == len(accepted) - 1
    np.testing.assert_allclose(update.cost, [it["cost"] for it in accepted])


def test_the_clean_bundled_run_warns_nothing(bundled):
    _, result, _ = bundled
    assert result.warnings == () and result.document["warnings"] == []
    # nor does the update leave a clean channel out (a lone band-edge line once was)
    assert result.document["update"]["exclusions"] == []


def test_the_same_model_modes_are_the_same_numbers_in_every_output(bundled, capsys):
    from hopperid.cli import main
    from hopperid.model import assemble, modal_analysis, read_model
    from hopperid.pipeline.results import modes_table

    _, result, out = bundled
    doc = result.document
    after = doc["model_modes"]["after"]
    f = np.array([m["frequency_hz"] for m in after])
    # margins, the update's mode table and the model modes: one frequency, |lambda| / 2 pi
    np.testing.assert_allclose([m["frequency_hz"] for m in doc["margins"]], f, rtol=1e-9)
    np.testing.assert_allclose([m["frequency_hz"] for m in doc["update"]["modes"]], f, rtol=1e-9)
    np.testing.assert_allclose([m["damping_ratio"] for m in doc["update"]["modes"]],
                               [m["damping_ratio"] for m in after], rtol=1e-9)
    # `hopperid modes` on the written updated model prints the same numbers
    assert main(["modes", str(out / "updated_model.toml"), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)["modes"]
    np.testing.assert_allclose([m["frequency_hz"] for m in cli], f, rtol=1e-6)
    assert [m["statement"] for m in cli] == [m["statement"] for m in doc["margins"]]
    # and they are |lambda| / 2 pi of the updated model, not its undamped frequencies
    modes = modal_analysis(assemble(read_model(out / "updated_model.toml")))
    np.testing.assert_allclose(modes.frequency_hz, f, rtol=1e-6)
    assert np.max(np.abs(modes.undamped_frequency_hz / f - 1)) > 1e-4
    # identified modes name their model mode from 1, in results.json and modes.csv alike
    paired = [m["model_mode"] for m in doc["modes"]]
    assert sorted(paired) == list(range(1, 8))
    # and say which model: the initial one they pair with, the updated one the update pairs it with
    before = [m["frequency_hz"] for m in doc["model_modes"]["before"]]
    pairs = {m["mode_before"]: m["mode"] for m in doc["update"]["modes"]}
    for m in doc["modes"]:
        assert m["initial_model_frequency_hz"] == pytest.approx(before[m["model_mode"] - 1], rel=1e-12)
        assert m["updated_model_mode"] == pairs[m["model_mode"]]
        assert m["updated_model_frequency_hz"] == pytest.approx(f[m["updated_model_mode"] - 1], rel=1e-12)
    table = modes_table(doc)
    assert list(table["model_mode"]) == paired
    assert "model_frequency_hz" not in table.columns
    np.testing.assert_allclose(table["updated_model_frequency_hz"],
                               [f[m["updated_model_mode"] - 1] for m in doc["modes"]], rtol=1e-12)
    np.testing.assert_allclose(table["initial_model_frequency_hz"], [before[k - 1] for k in paired], rtol=1e-12)
    from hopperid.figures.report import report_markdown
    from hopperid.pipeline.report import report_options
    report = report_markdown(result.document, result.warnings, report_options(bundled[0]), [])
    header = next(line for line in report.splitlines() if line.startswith("| mode | f [Hz]"))
    assert "| initial model mode | initial model f [Hz] | updated model mode | updated model f [Hz] |" in header
    assert [m["mode"] for m in after] == [m["mode"] for m in doc["margins"]] == list(range(1, 8))
    # one margin statement per mode, and one iteration count
    assert not any("statement" in m for m in doc["update"]["modes"])
    n = doc["update"]["n_iterations"]
    assert f"in {n} iterations" in doc["verdict"]


def _png_size(path):
    import struct

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.mark.slow
def test_report_draws_every_figure_at_screen_size(bundled, tmp_path):
    """The figures of the report (slow: drawing them is most of a run's time; the report's
    text is checked in the default suite without them)."""
    from hopperid.pipeline.report import write_report

    settings, result, _ = bundled
    _, plots = write_report(result, settings, tmp_path)
    names = {p.name for p in plots}
    assert names == {"frf_0_chirp.png", "frf_0_chirp_all.png", "frf_1_hammer.png",
                     "frf_1_hammer_all.png", "stabilization.png", "mode_shapes.png",
                     "margins.png", "coverage.png"}   # the bundled logs have truth sidecars
    for p in plots:                      # no 18-row strips: every figure fits a screen
        width, height = _png_size(p)
        assert width <= 1800 and height <= 1400, (p.name, width, height)
    assert all(f"]({p.name})" in (tmp_path / "report.md").read_text() for p in plots)


def test_report_reads_like_a_modal_test_report(bundled, tmp_path):
    from hopperid.formatting import format_value
    from hopperid.model import read_model
    from hopperid.ingest import load_setup
    from hopperid.measurement.driving import driving_channels
    from hopperid.pipeline.report import write_report

    settings, result, _ = bundled
    report, _ = write_report(result, settings, tmp_path, plots=False)
    # the driving points: the magnet drives the rod along x, the hammer hits near s1
    doc = result.document
    setup, model = load_setup(settings.pipeline.setup), read_model(settings.pipeline.model)
    channels = [[f["channels"][c] for c in driving_channels(f, setup, model)]
                for f in doc["frfs"]]
    assert channels == [["rod.x"], ["s1.x"]]
    text = report.read_text()
    # numbers rounded to their uncertainty, with units in the headers
    assert "83 997 ± 2" in text and "e+0" not in text and "+-" not in text
    assert "| mode | f [Hz] | ζ [%] |" in text
    assert "| parameter | unit | initial | updated ± std |" in text
    for m in doc["margins"]:             # the margins table shows the document's numbers
        assert f"| {m['mode']} | {format_value(m['frequency_hz'], decimals=2)} |" in text
    assert "| 7 | 34.00 |" in text
    n = doc["update"]["n_iterations"]
    assert f"after; {n} iterations." in text and f"in {n} iterations" in text
    assert "the nearest is" not in text and "## Warnings\n\nNone." in text


def test_the_truth_sidecars_use_the_same_frequency_definition(bundled):
    from hopperid.model import assemble, modal_analysis, read_model, set_parameters

    settings, _, _ = bundled
    t = truth("chirp")
    true_model = set_parameters(read_model(settings.pipeline.model), t["true_parameters"])
    modes = modal_analysis(assemble(true_model))
    np.testing.assert_allclose(modes.frequency_hz, t["frequency_hz"], rtol=1e-9)
    np.testing.assert_allclose(modes.damping_ratio, t["damping_ratio"], rtol=1e-9)


def _campaign_modes(outcome) -> dict:
    """``{"modeK": f}`` of a one-test campaign's table (K the model mode) [Hz]."""
    assert not outcome.failed and len(outcome.records) == 1
    table = outcome.table
    frequencies = table[(table.kind == "mode") & (table.quantity == "frequency_hz")]
    return dict(zip(frequencies["item"], frequencies["value"]))


def _modes_of(document: dict) -> dict:
    return {f"mode{m['model_mode']}": m["frequency_hz"] for m in document["modes"]}


def test_a_campaign_of_the_hammer_project_tabulates_what_run_gives(tmp_path, tmp_path_factory):
    """A campaign's table holds the modes ``run`` gives, on the small hammer project of
    tests/pipeline/conftest.py, both through stages_once (the real stages, computed once
    per cache key: the campaign's test has the run's key, its [campaign] section and log
    paths left out of it). The bundled sweep + hammer pipeline's campaign, computed again,
    is the slow test below."""
    from hopperid.pipeline.campaign import run_campaign
    from hopperid.pipeline.run import run
    from tests.pipeline.conftest import HAMMER, fixed_project, stages_once

    project = fixed_project(tmp_path_factory)
    single = run(project, tmp_path / "single", process=stages_once, plots=False)
    folder = tmp_path / "campaign" / "2025-03-01_hammer"
    folder.mkdir(parents=True)
    (folder / "hammer.mcap").symlink_to(HAMMER)
    project.write_text(project.read_text() + f'\n[campaign]\ntests = "{tmp_path}/campaign/*/"\n'
                                              'logs = ["*.mcap"]\n')
    outcome = run_campaign(project, tmp_path / "out", serial=True, process=stages_once, plots=False)
    assert _campaign_modes(outcome) == _modes_of(single.result.document)   # same as `run`


@pytest.mark.slow
def test_a_campaign_runs_the_real_stages(tmp_path, bundled_run):
    from hopperid.pipeline.campaign import run_campaign

    folder = tmp_path / "campaign" / "2025-03-01_full"
    folder.mkdir(parents=True)
    for name in ("chirp.mcap", "hammer.mcap"):
        (folder / name).symlink_to(ROOT / "data" / "logs" / name)
    text = PIPELINE.read_text().replace('"../', f'"{ROOT}/').replace("enabled = true",
                                                                     "enabled = false")
    pipeline = tmp_path / "campaign.toml"
    pipeline.write_text(text + f'\n[campaign]\ntests = "{tmp_path}/campaign/*/"\n'
                               'logs = ["*.mcap"]\n')
    outcome = run_campaign(pipeline, tmp_path / "out", serial=True, plots=False)
    assert _campaign_modes(outcome) == _modes_of(bundled_run.result.document)  # same as `run`


def test_the_review_counts_the_update_as_the_report_does(bundled_run):
    """The review said "10 iterations; cost ... (-99.6 %)" where the CLI and the report said
    "converged in 2 iterations: FRF error 2.89 dB -> 2.51 dB": one count, one measure."""
    from hopperid.review.store import load_inputs
    from hopperid.review.update import parameter_table

    import re

    document = bundled_run.result.document
    update = load_inputs(bundled_run.files["review_inputs"]).update
    said = re.search(r"in (\d+) iterations: (FRF error [\d.]+ dB -> [\d.]+ dB)", document["verdict"])
    assert f"{said.group(1)} iterations: {said.group(2)}" in parameter_table(update)
    assert update.iterations - 1 == int(said.group(1))


def test_the_runs_margins_are_the_updates_own(bundled_run):
    """results.json's margins are the update's (computed once, by the update, on its linear
    model), no longer a second modal analysis of the written model file. They agree with one
    to round-off (1e-12), which is why results.json is not byte-identical to the run before
    this change: its margins were recomputed from the file, and differed in the last digit."""
    from hopperid.model import assemble, modal_analysis, read_model, resonance_margins
    from hopperid.model.modes import margin_rows

    doc = json.loads(bundled_run.files["document"].read_text())
    settings = load_pipeline(BUNDLED)
    modes = modal_analysis(assemble(read_model(bundled_run.files["model"])))
    fresh = margin_rows(resonance_margins(modes.frequency_hz, modes.damping_ratio,
                                          settings.margins.band_hz, settings.margins.required_ratio))
    assert [m["statement"] for m in doc["margins"]] == [m["statement"] for m in fresh]
    for kept, again in zip(doc["margins"], fresh):
        for key in ("frequency_hz", "damping_ratio", "margin_hz", "margin_ratio"):
            assert kept[key] == pytest.approx(again[key], rel=1e-12, abs=1e-14)
