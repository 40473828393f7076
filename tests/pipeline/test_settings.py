"""Pipeline file: parsing, defaults, and errors naming the key/glob and the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from hopperid.errors import PipelineFileError
from hopperid.pipeline.settings import load_pipeline, resolve_logs

REPO = Path(__file__).resolve().parents[2]


def _edit(project: Path, old: str, new: str) -> Path:
    project.write_text(project.read_text().replace(old, new))
    return project


def test_loads_and_resolves_paths_relative_to_the_file(project):
    s = load_pipeline(project)
    assert s.pipeline.setup == project.parent / "setup.toml"
    assert s.pipeline.out == project.parent / "results"
    assert s.margins.band_hz == (7.957747, 7.957747)
    assert s.identify.method == "plscf" and s.identify.orders is None    # sized to the data
    assert resolve_logs(s) == [REPO / "data" / "logs" / "hammer.mcap"]    # absolute: as given


def test_given_orders_win_over_the_sized_ones(project):
    project.write_text(project.read_text() + "\n[identify]\norders = [2, 30]\n")
    assert load_pipeline(project).identify.orders == (2, 30)


def test_unknown_key_names_key_and_file(project):
    _edit(project, "[frf]\n", "[frf]\nbandwidth = 3\n")
    with pytest.raises(PipelineFileError, match=r"pipeline\.toml: frf\.bandwidth: unknown key"):
        load_pipeline(project)


def test_unknown_section_names_it_and_the_file(project):
    project.write_text(project.read_text() + "\n[identfy]\nmethod = 'era'\n")
    with pytest.raises(PipelineFileError, match=r"pipeline\.toml: identfy: unknown key"):
        load_pipeline(project)


@pytest.mark.parametrize("old, new, match", [
    ("band_hz = [2.0, 45.0]", 'band_hz = "2-45"', r"frf\.band_hz: must be list"),
    ("band_hz = [2.0, 45.0]", "band_hz = [45.0, 2.0]", r"frf\.band_hz: must satisfy 0 <= lo < hi"),
    ("required_ratio = 0.15", "required_ratio = true", r"margins\.required_ratio: must be int or float"),
    ('name = "test_hopper"', "name = 3", r"pipeline\.name: must be str"),
    ("enabled = false", "enabled = 1", r"review\.enabled: must be bool"),
])
def test_wrong_type_names_key_and_file(project, old, new, match):
    _edit(project, old, new)
    with pytest.raises(PipelineFileError, match=rf"pipeline\.toml: {match}"):
        load_pipeline(project)


def test_bad_choice_lists_the_allowed(project):
    project.write_text(project.read_text() + '[identify]\nmethod = "ssi"\n')
    with pytest.raises(PipelineFileError, match=r"identify\.method: 'ssi' is not one of plscf, era, peak"):
        load_pipeline(project)


def test_glob_matching_nothing_names_glob_and_file(project):
    _edit(project, "logs/hammer.mcap", "logs/impact*.mcap")
    s = load_pipeline(project)
    with pytest.raises(PipelineFileError, match=r"pipeline\.toml: pipeline\.logs glob '.*logs/impact\*\.mcap' matches nothing"):
        resolve_logs(s)


def test_missing_required_key(project):
    _edit(project, 'setup = "setup.toml"\n', "")
    with pytest.raises(PipelineFileError, match=r"pipeline\.setup: missing"):
        load_pipeline(project)


def test_settings_are_frozen(project):
    s = load_pipeline(project)
    with pytest.raises(AttributeError):
        s.frf.band_hz = (1.0, 2.0)  # type: ignore[misc]


def test_bundled_pipeline_file_parses():
    s = load_pipeline(REPO / "pipelines" / "scaled_hopper.toml")
    assert s.pipeline.setup == REPO / "data" / "setup.toml"
    assert s.pipeline.model == REPO / "data" / "models" / "scaled_hopper.toml"
    assert s.update.free[0] == "support.c_x" and s.review.enabled
    if (REPO / "data" / "logs" / "chirp.mcap").exists():
        assert [p.name for p in resolve_logs(s)] == ["chirp.mcap", "hammer.mcap"]
