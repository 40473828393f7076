"""One consistent set of outputs: stale files, foreign folders, changed files, inputs
(the real stages on the bundled hammer log, each distinct input computed once)."""

from __future__ import annotations

import json
import shutil

import pytest

from hopperid.errors import OutputError
from hopperid.pipeline.cache import file_sha256
from hopperid.pipeline.outputs import OUTPUTS_MARKER
from hopperid.pipeline.run import run
from tests.pipeline.conftest import model_text, stages_once

process_test = stages_once

pytestmark = pytest.mark.filterwarnings("ignore:review.rrd not written")


def test_marker_hashes_every_file_and_a_changed_file_is_rewritten(project):
    first = run(project, process=process_test, plots=False)
    marker = json.loads((first.out_dir / OUTPUTS_MARKER).read_text())
    assert marker["state"] == "complete"
    assert {first.out_dir / r for r in marker["files"].values()} == set(first.files.values())
    for rel, digest in marker["sha256"].items():
        assert file_sha256(first.out_dir / rel) == digest
    (first.out_dir / "results.json").write_text("{}")    # another run's file, say
    with pytest.raises(OutputError, match="results.json: changed since hopperid wrote it"):
        run(project, process=process_test, plots=False)
    again = run(project, process=process_test, plots=False, force=True)
    assert again.cache_hit and json.loads((again.out_dir / "results.json").read_text())


def test_no_stale_file_from_an_earlier_set(project, plotted):
    out = project.parent / "results"
    shutil.copytree(plotted[1].out_dir, out)     # an earlier set, with plots
    shutil.rmtree(out / ".cache")                # ... whose result is not cached here
    pngs = {p.name for p in out.glob("*.png")}
    assert pngs
    second = run(project, process=process_test, plots=False)     # a new set, without plots
    assert not second.cache_hit and not list(second.out_dir.glob("*.png"))
    assert set(p.name for p in second.out_dir.iterdir()) == \
        {p.name for p in second.files.values()} | {OUTPUTS_MARKER, ".cache"}


def test_a_foreign_folder_is_refused_unless_forced(project):
    out = project.parent / "results"
    out.mkdir()
    (out / "updated_model.toml").write_text("# mine\n")
    (out / "notes.txt").write_text("mine\n")
    with pytest.raises(OutputError, match=r"results: --out \(pipeline.out\) is a non-empty "
                                          "folder that hopperid did not write"):
        run(project, process=process_test, plots=False)
    assert (out / "updated_model.toml").read_text() == "# mine\n"
    run(project, process=process_test, plots=False, force=True)
    assert (out / "notes.txt").read_text() == "mine\n"


def test_an_input_inside_the_output_set_is_never_written(project):
    model = project.parent / "results" / "updated_model.toml"
    model.parent.mkdir()
    model.write_text(model_text())
    setup = project.parent / "setup.toml"
    setup.write_text(setup.read_text().replace('"model.toml"', '"results/updated_model.toml"'))
    with pytest.raises(OutputError, match="updated_model.toml: an output of the run is also "
                                          "one of its inputs"):
        run(project, process=process_test, plots=False, force=True)
    assert model.read_text() == model_text()
