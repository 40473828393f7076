"""The optional ``[design]`` section of a pipeline file: parsed, run on a model, reported."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.errors import PipelineFileError
from hopperid.model import read_model, set_parameters
from hopperid.design.step import design_document, design_markdown
from hopperid.pipeline.settings import load_pipeline
from tests.design.test_design import MODEL, meets_criteria
from tests.pipeline.conftest import write_project

DESIGN = """
[design]
band_hz = [7.0, 10.0]
clearance = 0.15
settle_s = 2.5
"""


def test_design_section_defaults_and_values(tmp_path):
    plain = load_pipeline(write_project(tmp_path / "a"))
    assert plain.design is None
    settings = load_pipeline(write_project(tmp_path / "b", DESIGN))
    assert settings.design.band_hz == (7.0, 10.0)
    assert settings.design.settle_s == 2.5
    assert settings.design.vary[0] == "support.c_x" and not settings.design.robust


@pytest.mark.parametrize("text, key", [
    ("[design]\nclearance = 1.5\n", "design.clearance"),
    ("[design]\nsettle = 2\n", "design.settle"),
    ("[design]\nbounds = { 'support.c_x' = [1] }\n", "design.bounds.support.c_x"),
    ("[design]\noperating_hz = 8.0\nband_hz = [7.0, 9.0]\n", "design.operating_hz"),
])
def test_bad_design_keys_are_named(tmp_path, text, key):
    with pytest.raises(PipelineFileError, match=rf"pipeline\.toml: {key}"):
        load_pipeline(write_project(tmp_path, text))


def test_design_step_runs_on_the_updated_model_and_reports(tmp_path):
    settings = load_pipeline(write_project(tmp_path, DESIGN))
    updated = set_parameters(read_model(MODEL), {"support.c_z": 84e3, "support.b_x": 105.0})
    doc = design_document(settings.design, settings.margins, updated, {"parameters": {}})
    assert doc["feasible"] is True
    proposal = set_parameters(updated, doc["proposal"]["parameters"])
    assert meets_criteria(proposal, (7.0, 10.0), 0.15, 2.5) == (True, True)
    assert np.isclose(doc["proposal"]["initial"]["support.c_z"], 84e3)
    text = "\n".join(design_markdown({"design": doc}))
    assert "## Design" in text and "**feasible**" in text and "support.c_x" in text


def test_robust_design_step_without_an_update_says_why(tmp_path):
    settings = load_pipeline(write_project(tmp_path, DESIGN + "robust = true\n"))
    doc = design_document(settings.design, settings.margins, read_model(MODEL), None)
    assert "not updated" in doc["error"]
    assert design_markdown({"design": doc})[-1] == doc["error"]


def test_design_goes_into_the_review_overview():
    """Into ``ReviewInputs.notes`` (a stand-in with that field: no rerun import here)."""
    import dataclasses

    from hopperid.review.run_inputs import with_design_notes

    @dataclasses.dataclass(frozen=True)
    class Inputs:
        notes: str = ""

    doc = {"design": {"error": "design not run: because"}}
    review = with_design_notes(Inputs(notes="pipeline x"), doc)
    assert review.notes.startswith("pipeline x") and "## Design" in review.notes
    assert with_design_notes(None, doc) is None
