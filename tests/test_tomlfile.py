"""One TOML reader: every input file kind names the file the same way when it is not
TOML or not UTF-8 (its own error class, so callers catch what they did before)."""

import pytest

from hopperid.design.catalogue import read_catalogue
from hopperid.errors import DesignError, ModelFileError, PipelineFileError, SetupFileError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.pipeline.settings import load_pipeline
from hopperid.tomlfile import ListOf, Number, OneOf, Table, Where, check

LOADERS = [(read_model, ModelFileError), (load_setup, SetupFileError),
           (load_pipeline, PipelineFileError), (read_catalogue, DesignError)]


@pytest.mark.parametrize("load, error", LOADERS)
def test_not_toml_and_not_utf8_name_the_file(tmp_path, load, error):
    broken = tmp_path / "broken.toml"
    broken.write_text("[model\nname = 1\n")
    with pytest.raises(error, match=r"broken\.toml: not valid TOML: "):
        load(broken)
    latin = tmp_path / "latin.toml"
    latin.write_bytes("# é\n".encode("latin-1"))
    with pytest.raises(error, match=r"latin\.toml: not UTF-8 text \(byte 2: .*save the file"):
        load(latin)


# One checker: the same mistake reads the same in every file kind.
UNKNOWN = [(read_model, ModelFileError, 'body = []\n[model]\nname = "m"\ncolour = 1\n', "model.colour",
            "name, description, gravity_m_s2"),
           (load_setup, SetupFileError, '[rig]\nmodel = "m.toml"\ncolour = 1\n', "rig.colour",
            "model, sensitivity_tolerance, mounting_tolerance_m, delay_tolerance_s"),
           (load_pipeline, PipelineFileError, '[pipeline]\nname = "p"\nsetup = "s.toml"\n'
            'colour = 1\n', "pipeline.colour", "name, setup, model, logs, out"),
           (read_catalogue, DesignError, '[[mount]]\npart = "A"\ncolour = 1\n', r"mount\[0\].colour",
            "part, stiffness_n_m, damping_n_s_m, tolerance")]


@pytest.mark.parametrize("load, error, text, key, allowed", UNKNOWN)
def test_unknown_key_reads_the_same_in_every_file_kind(tmp_path, load, error, text, key, allowed):
    path = tmp_path / "f.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(error, match=rf"f\.toml: {key}: unknown key \(allowed: {allowed}\)$"):
        load(path)


SCHEMA = Table({"name": str, "band_hz": ListOf(float, 2), "method": OneOf(("a", "b")),
                "inner": Table({"n": int}, required=("n",)), "items": ListOf(Table({"x": float})),
                "free": Table(values=str)}, required=("name",))


@pytest.mark.parametrize("doc, message", [
    ({}, r"name: missing \(required\)"),
    ({"name": 3}, "name: must be str, got int 3"),
    ({"name": "n", "band_hz": [1]}, r"band_hz: must be 2 numbers, got \[1\]"),
    ({"name": "n", "band_hz": [1, True]}, r"band_hz\[1\]: must be int or float, got bool True"),
    ({"name": "n", "band_hz": [1, float("nan")]}, r"band_hz\[1\]: must be a finite number, got nan"),
    ({"name": "n", "method": "c"}, "method: 'c' is not one of a, b"),
    ({"name": "n", "inner": {}}, r"inner\.n: missing \(required\)"),
    ({"name": "n", "inner": {"n": 1.5}}, r"inner\.n: must be int, got float 1\.5"),
    ({"name": "n", "items": [{"x": 1}, {"y": 2}]}, r"items\[1\]\.y: unknown key \(allowed: x\)"),
    ({"name": "n", "free": {"k": 1}}, r"free\.k: must be str, got int 1"),
    ({"name": "n", "inner": 5}, r"inner: must be table, got int 5"),
])
def test_check_names_file_and_key(doc, message):
    with pytest.raises(SetupFileError, match=rf"^x\.toml: {message}$"):
        check(doc, SCHEMA, Where("x.toml", SetupFileError))


def test_check_returns_floats_and_keeps_the_rest():
    doc = check({"name": "n", "band_hz": [1, 2.5], "items": [{"x": 3}], "free": {"a": "b"}},
                SCHEMA, Where("x.toml", SetupFileError))
    assert doc == {"name": "n", "band_hz": [1.0, 2.5], "items": [{"x": 3.0}], "free": {"a": "b"}}
    assert isinstance(doc["band_hz"][0], float) and isinstance(doc["items"][0]["x"], float)


@pytest.mark.parametrize("kind, value, message", [
    (Number(above=0), 0, "must be > 0, got 0.0"),
    (Number(at_least=0), -1, r"must be >= 0, got -1\.0"),
    (Number(above=0, below=1), 1.5, r"must be > 0 and < 1, got 1\.5"),
    (Number(at_least=1, integer=True), 0, "must be >= 1, got 0"),
    (Number(at_least=1, integer=True), 2.0, r"must be int, got float 2\.0"),
    (Number(above=0), float("inf"), "must be a finite number, got inf"),
    (Number(above=0), True, "must be int or float, got bool True"),
])
def test_number_bounds_read_the_same_everywhere(kind, value, message):
    with pytest.raises(SetupFileError, match=rf"^x\.toml: k: {message}$"):
        check(value, kind, Where("x.toml", SetupFileError, "k"))


def test_number_within_bounds_is_returned_typed():
    assert check(0, Number(at_least=0), Where("x.toml", SetupFileError)) == 0.0
    assert isinstance(check(3, Number(above=0), Where("x.toml", SetupFileError)), float)
    assert check(3, Number(above=0, integer=True), Where("x.toml", SetupFileError)) == 3


@pytest.mark.parametrize("load, error, text, key", [
    (load_setup, SetupFileError, '[rig]\nmodel = "m.toml"\n[[sensor]]\nname = "s"\ntopic = "/t"\n'
     'body = "hopper"\nposition_m = [0, 0, 0]\naxes = ["x", "y", "z"]\nbits = 0\n', r"sensor\[0\]\.bits"),
    (load_pipeline, PipelineFileError, '[pipeline]\nname = "p"\nsetup = "s.toml"\n[campaign]\n'
     'tests = "t"\nworkers = 0\n', r"campaign\.workers"),
])
def test_a_range_reads_the_same_in_setup_and_pipeline_files(tmp_path, load, error, text, key):
    path = tmp_path / "f.toml"
    path.write_text(text)
    with pytest.raises(error, match=rf"f\.toml: {key}: must be (>|>=) [01], got 0$"):
        load(path)
