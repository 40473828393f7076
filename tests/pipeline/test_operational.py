"""``hopperid run`` of an operational (output-only) test, end to end (issue 25, item 5).

The log is the virtual rig's operating test as ``hopperid simulate --test operating`` makes it
(the magnet's lines at 7.96, 15.92 and 23.88 Hz and the flow's random force at the outlet,
accelerometers only, no force stream) of the worn rig
:data:`~tests.acceptance.rig_logs.TRUE`: 120 s at 100 Hz here (quick), the 300 s at 200 Hz
acceptance case in ``tests/acceptance/test_operational_acceptance.py`` (slow). Oracle: the
rig's truth sidecar (``LOG.truth.json``: the true modes) and its true parameters.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hopperid.cli import main
from hopperid.errors import IdentificationError, PipelineFileError, StreamError
from hopperid.pipeline.run import run
from hopperid.pipeline.settings import load_pipeline
from tests.acceptance.rig_logs import LOGS, TRUE, LogSpec
from tests.pipeline.conftest import HAMMER, write_project

#: The magnet's lines: 50 rad/s and its multiples [Hz].
LINES_HZ = np.array([1, 2, 3]) * 50 / (2 * np.pi)
FREE = ["support.c_x", "support.c_y", "support.c_z", "rod.c"]
PIPELINE = f"""
[pipeline]
name = "running_hopper"
setup = "setup.toml"
logs = ["{{log}}"]
out = "results"
[frf]
band_hz = [2.0, 40.0]
[update]
free = {json.dumps(FREE)}
{{extra}}"""


def operating_log(rig) -> Path:
    """The worn rig's operating test, 120 s at 100 Hz, seed 7: byte for byte the log of
    ``hopperid simulate MODEL --setup SETUP --test operating --duration-s 120 --rate-hz 100
    --band 2,40 --seed 7 --true TRUE`` (the command itself: tests/rig/test_operating.py),
    simulated once and kept in the rig-log cache (:mod:`tests.acceptance.rig_logs`)."""
    LOGS.setdefault("operating_120s_100hz_7", LogSpec("operating", 7, TRUE, duration_s=120.0,
                                                  rate_hz=100.0, band_hz=(2.0, 40.0)))
    return rig.log("operating_120s_100hz_7")


def project(root: Path, log: Path, extra: str = "") -> Path:
    """The bundled setup and model beside a pipeline file of the one operating ``log``."""
    path = write_project(root, log=log)
    path.write_text(PIPELINE.format(log=log.as_posix(), extra=extra), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def operating(tmp_path_factory, rig_campaign):
    """The log, its truth and ``hopperid run PIPELINE --json`` of it (plots and review)."""
    root = tmp_path_factory.mktemp("operational")
    log = operating_log(rig_campaign)
    path = project(root / "project", log, "[review]\nenabled = true\n")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["run", str(path), "--json"])
    assert code == 0, err.getvalue()
    summary = json.loads(out.getvalue())
    truth = json.loads(log.with_suffix(".truth.json").read_text(encoding="utf-8"))
    return summary, Path(summary["out_dir"]), truth


def _matched(modes: list[dict], truth: dict) -> list[tuple[int, float, float]]:
    """(true mode, relative f error, relative damping error) of each identified mode."""
    f, z = np.array(truth["frequency_hz"]), np.array(truth["damping_ratio"])
    out = []
    for m in modes:
        k = int(np.argmin(np.abs(np.log(f / m["frequency_hz"]))))
        out.append((k, m["frequency_hz"] / f[k] - 1, m["damping_ratio"] / z[k] - 1))
    return out


def test_modes_within_the_bar_harmonics_apart_no_spurious_mode(operating):
    summary, out, truth = operating
    doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert doc["identify"]["output_only"] and doc["identify"]["method"] == "ssi-cov"
    assert "no excitation stream" in doc["identify"]["output_only_reason"]
    found = np.array([h["frequency_hz"] for h in doc["harmonics"]])
    np.testing.assert_allclose(found, LINES_HZ, rtol=1e-4)
    assert [h["multiple"] for h in doc["harmonics"]] == [1, 2, 3]
    modes = np.array([m["frequency_hz"] for m in doc["modes"]])
    assert not np.any(np.abs(modes[:, None] / LINES_HZ - 1) < 0.003), modes
    matched = _matched(doc["modes"], truth)
    assert len({k for k, _, _ in matched}) == len(matched), matched       # no spurious mode
    assert all(abs(df) < 0.01 for _, df, _ in matched), matched
    good = {k for k, df, dz in matched if abs(df) < 0.01 and abs(dz) < 0.25}
    assert len(good) >= 5, matched      # a short, slow record: 1 % and 25 % (300 s: slow test)
    assert summary["warnings"] == [] and doc["warnings"] == []           # a clean run


def test_update_goes_through_the_modal_fit(operating):
    _, out, truth = operating
    doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
    update = doc["update"]
    assert update["method"].startswith("modal fit") and "frf_error_db" not in update
    assert any("mass scale is not determined" in u for u in update["undetermined"])
    for name in FREE:
        p = update["parameters"][name]
        assert p["determined"] and abs(p["value"] - TRUE[name]) < 4 * p["std"], (name, p)
    assert "mass scale is not determined" in doc["verdict"]
    assert (out / "updated_model.toml").is_file()
    # the lightly damped modes (the damping coefficients were not freed: the heavily damped
    # modes' |lambda| also moves with them) move from ~2 % off the rig's to within 0.5 %
    light = np.array(truth["damping_ratio"]) < 0.07
    true_hz = np.array(truth["frequency_hz"])[light]
    error = {when: np.abs(np.array([m["frequency_hz"] for m in doc["model_modes"][when]])[light]
                          / true_hz - 1) for when in ("before", "after")}
    assert np.all(error["after"] < 0.005) and np.all(error["before"] > 0.015), error


def test_report_has_a_harmonics_table_apart_from_the_modes(operating):
    _, out, _ = operating
    doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
    text = (out / "report.md").read_text(encoding="utf-8")
    modes_part = text[text.index("## Identified modes"):text.index("## Harmonics")]
    harmonics_part = text[text.index("## Harmonics"):text.index("## Model update")]
    for k, (f, line) in enumerate(zip(LINES_HZ, doc["harmonics"]), start=1):
        assert re.search(rf"\| h{k} \| {line['frequency_hz']:.4f} \| {k} \|", harmonics_part)
        assert f"{f:.2f}" not in modes_part
    assert modes_part.count("\n| ") == len(doc["modes"]) + 1                # header + modes
    assert "modal fit (frequencies, damping, MAC), converged" in text
    assert "FRF error" not in text
    linked = set(re.findall(r"!\[[^]]*\]\(([^)]+)\)", text))
    assert "ssi_stabilization.png" in linked and "stabilization.png" not in linked
    assert all((out / name).is_file() for name in linked)
    table = pd.read_csv(out / "modes.csv")
    assert len(table) == len(doc["modes"])
    assert not np.any(np.abs(table["frequency_hz"].to_numpy()[:, None] / LINES_HZ - 1) < 0.003)


def test_the_spectra_show_the_lines_the_identification_named(operating):
    """The response spectra in arrays.npz peak at the harmonics (the figure's and the
    review's background): each line >= 10 dB above the median level."""
    _, out, _ = operating
    with np.load(out / "arrays.npz") as npz:
        f, level = npz["spectrum.0.frequency_hz"], npz["spectrum.0.level_db"]
        assert npz["spectrum.0.psd"].shape == (18, f.size)
        assert {"stabilization.order", "stabilization.stable"} <= set(npz.files)
    for line in LINES_HZ:
        near = np.abs(f - line) < 0.1
        assert level[near].max() > np.median(level) + 10, line


def test_review_shows_the_harmonics_apart_from_the_modes(operating):
    from hopperid.review import load_inputs
    from hopperid.review.blueprint import tab_names
    from hopperid.review.modal import modal_table
    from hopperid.review.paths import HARMONICS_TABLE_PATH, SPECTRA_PATH, \
        STABILIZATION_HARMONICS_PATH
    from tests.review.readback import column, read_entities

    _, out, _ = operating
    doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
    inputs = load_inputs(out / "review-inputs.npz")
    assert "Spectra" in tab_names(inputs) and inputs.frfs == () and inputs.update is None
    np.testing.assert_allclose(inputs.spectra.harmonic_hz, LINES_HZ, rtol=1e-4)
    np.testing.assert_allclose(inputs.modal.frequency_hz, [m["frequency_hz"] for m in doc["modes"]])
    assert not any(f"{f:.3f}" in modal_table(inputs.modal) for f in LINES_HZ)
    ents = read_entities(out / "review.rrd")
    table = column(ents[HARMONICS_TABLE_PATH], "TextDocument:text")[0][0]
    assert all(f"| h{k} | {h['frequency_hz']:.4f} | {k} |" in table
               for k, h in enumerate(doc["harmonics"], start=1)), table
    for path in (f"{SPECTRA_PATH}/harmonics", STABILIZATION_HARMONICS_PATH):
        labels = column(ents[path], "Points2D:labels")[0]
        assert [t.split()[0] for t in labels] == ["h1", "h2", "h3"], (path, labels)
        strips = column(ents[path], "LineStrips2D:strips")[0]
        assert len(strips) == 3
    assert "modal fit" in inputs.notes and "mass scale is not determined" in inputs.notes


def test_the_key_forces_output_only_or_refuses_it(tmp_path, operating):
    """``output_only = true`` says so (not "no excitation stream"), with the operating
    frequency given; ``false`` refuses a log without a force stream (the FRF path's error)."""
    _, out, _ = operating
    log = Path(json.loads((out / "results.json").read_text())["inputs"]["logs"][0]["path"])
    refused = project(tmp_path / "refused", log, "[identify]\noutput_only = false\n")
    with pytest.raises(StreamError, match="no excitation stream in .*operating_120s"):
        run(refused, plots=False, use_cache=False)
    forced = project(tmp_path / "forced", log, "[identify]\noutput_only = true\n"
                     "operating_hz = [7.957747]\n[review]\nenabled = false\n")
    doc = run(forced, plots=False, use_cache=False).result.document
    assert doc["identify"]["output_only_reason"] == "identify.output_only = true"
    assert doc["identify"]["operating_hz"] == [7.957747]
    assert [h["multiple"] for h in doc["harmonics"]] == [1, 2, 3]


def test_logs_with_and_without_a_force_stream_are_not_mixed(tmp_path, operating):
    _, out, _ = operating
    log = Path(json.loads((out / "results.json").read_text())["inputs"]["logs"][0]["path"])
    path = project(tmp_path / "mixed", log)
    path.write_text(path.read_text().replace(f'logs = ["{log.as_posix()}"]',
                                             f'logs = ["{HAMMER.as_posix()}", "{log.as_posix()}"]'))
    with pytest.raises(IdentificationError, match=r"hold no excitation stream.*"
                       r"identify\.output_only = true"):
        run(path, plots=False, use_cache=False)


@pytest.mark.parametrize("extra, message", [
    ("output_only = 1", r"identify\.output_only: must be bool, got int 1"),
    ("operating_hz = [7.96, 0]", r"identify\.operating_hz\[1\]: must be > 0, got 0"),
    ("operating_hz = 7.96", r"identify\.operating_hz: must be list, got float"),
    ("output_only = false\noperating_hz = [7.96]",
     r"identify\.operating_hz: only output-only tests use it, and output_only = false"),
])
def test_bad_keys_are_named(tmp_path, extra, message):
    path = project(tmp_path, HAMMER, f"[identify]\n{extra}\n")
    with pytest.raises(PipelineFileError, match=message):
        load_pipeline(path)


def test_the_summary_lists_the_harmonics_after_the_modes(operating, capsys):
    _, out, _ = operating
    code = main(["run", str(out.parent / "pipeline.toml")])
    text = capsys.readouterr().out
    assert code == 0 and "(cache used)" in text
    lines = text.splitlines()
    heard = [i for i, line in enumerate(lines) if line.startswith("  harmonic ")]
    modes = [i for i, line in enumerate(lines) if line.startswith("  mode ") and " f = " in line]
    assert len(heard) == 3 and min(heard) > max(modes)
    assert "7.957" in lines[heard[0]] and "not a mode" in lines[heard[0]]


def test_hopperid_review_rebuilds_the_harmonics_from_the_folder(operating, tmp_path, capsys):
    """``hopperid review DIR`` (from review-inputs.npz alone) draws the same harmonics."""
    from hopperid.review.paths import HARMONICS_TABLE_PATH, STABILIZATION_HARMONICS_PATH
    from tests.review.readback import column, read_entities

    _, out, _ = operating
    again = tmp_path / "again.rrd"
    assert main(["review", str(out), "--save", str(again)]) == 0, capsys.readouterr().err
    ents, first = read_entities(again), read_entities(out / "review.rrd")
    for path in (HARMONICS_TABLE_PATH, STABILIZATION_HARMONICS_PATH):
        kind = "TextDocument:text" if path == HARMONICS_TABLE_PATH else "Points2D:labels"
        assert column(ents[path], kind) == column(first[path], kind)


def test_the_commands_decision_reads_each_logs_topics_alone(operating):
    """``hopperid identify`` decides output-only from each log's sources and topics
    (:func:`~hopperid.experiment.operational.log_outline`, one decoded log at a time):
    the same decision and note as from the recordings, and the same refusal of a mix."""
    from hopperid.experiment.operational import log_outline, output_only_test
    from hopperid.ingest import load_setup, read_log

    _, out, _ = operating
    log = Path(json.loads((out / "results.json").read_text())["inputs"]["logs"][0]["path"])
    setup = load_setup(HAMMER.parents[1] / "setup.toml")
    for logs in ([log], [HAMMER]):
        recordings = [read_log(p) for p in logs]
        outlines = [log_outline(r) for r in recordings]
        assert outlines[0].topics == recordings[0].topics and outlines[0].sources == recordings[0].sources
        assert output_only_test(outlines, setup) == output_only_test(recordings, setup)
    assert output_only_test([log_outline(read_log(log))], setup)[0] is True
    with pytest.raises(IdentificationError, match="hold no excitation stream"):
        output_only_test([log_outline(read_log(p)) for p in (HAMMER, log)], setup)
