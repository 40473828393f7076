"""Unit scales of the input files: a point or position in mm where m is declared, a field
named twice, an element joining a body to itself: refused, naming the file and the key
(a support point in mm gave modes at 7450 Hz and 6258 % damping)."""

from __future__ import annotations

import re

import pytest

from hopperid.errors import ModelFileError, SetupFileError
from hopperid.ingest import load_setup
from hopperid.ingest.setup import check_positions
from hopperid.model import read_model
from hopperid.model.spec import model_extent_m
from tests.faults.conftest import DATA

MODEL_TEXT = (DATA / "models" / "scaled_hopper.toml").read_text()
SETUP_TEXT = (DATA / "setup.toml").read_text().replace('"models/', f'"{DATA}/models/')
MODEL = read_model(DATA / "models" / "scaled_hopper.toml")


def _lists(text: str, key: str) -> list[re.Match]:
    return list(re.finditer(rf"(?m)^{key} = \[([^\]]*)\]", text))


def _in_mm(text: str, site: re.Match) -> str:
    numbers = [1000 * float(v) for v in site.group(1).split(",")]
    return text[:site.start(1)] + ", ".join(f"{v:g}" for v in numbers) + text[site.end(1):]


def _table_of(text: str, site: re.Match) -> tuple[str, int]:
    """The array of tables the line is in, and its index there."""
    before = text[:site.start()]
    table = re.findall(r"(?m)^\[\[(\w+)\]\]", before)[-1]
    return table, before.count(f"[[{table}]]") - 1


#: Every length of the bundled model off the origin (a point at the origin reads the same in mm).
MODEL_SITES = [(key, k) for key in ("point_m", "mass_centre_m", "origin_m")
               for k, m in enumerate(_lists(MODEL_TEXT, key)) if any(float(v) for v in m.group(1).split(","))]


@pytest.mark.parametrize("key, k", MODEL_SITES)
def test_a_model_length_in_mm_is_refused(tmp_path, key, k):
    """Element and excitation points, and the bodies' mass centres and origins (the rod's
    mass centre at 738 m was accepted: points were measured against the bodies' own)."""
    site = _lists(MODEL_TEXT, key)[k]
    table, i = _table_of(MODEL_TEXT, site)
    path = tmp_path / "model.toml"
    path.write_text(_in_mm(MODEL_TEXT, site))
    with pytest.raises(ModelFileError, match=rf"model\.toml: {table}\[{i}\]\.{key}: .* a "
                                             r"unit error \(mm given as m\)\?"):
        read_model(path)


@pytest.mark.parametrize("key, table", [("position_m", "sensor"), ("point_m", "excitation")])
def test_a_setup_position_in_mm_is_refused(tmp_path, key, table):
    for site in _lists(SETUP_TEXT, key):
        path = tmp_path / "setup.toml"
        path.write_text(_in_mm(SETUP_TEXT, site))
        table_here, i = _table_of(SETUP_TEXT, site)
        assert table_here == table
        with pytest.raises(SetupFileError, match=rf"{table}\[{i}\]\.{key}: .* \(mm given as m\)"):
            check_positions(load_setup(path), *model_extent_m(MODEL))


def test_an_element_joining_a_body_to_itself_is_refused(tmp_path):
    path = tmp_path / "model.toml"
    path.write_text(MODEL_TEXT.replace('other = "ground"', 'other = "hopper"', 1))
    with pytest.raises(ModelFileError, match=r"element\[0\]\.other: the element joins body "
                                             r"'hopper' to itself"):
        read_model(path)


@pytest.mark.parametrize("old, new, key", [
    ('[[sensor]]', '[[sensor]]\nfields = ["linear_acceleration.x", "linear_acceleration.x", '
     '"linear_acceleration.z"]', "sensor[0].fields"),
    ('fields = ["wrench.force.x", "wrench.force.y", "wrench.force.z"]',
     'fields = ["wrench.force.x", "wrench.force.x", "wrench.force.z"]', "excitation[1].fields"),
])
def test_a_field_named_twice_is_refused(tmp_path, old, new, key):
    path = tmp_path / "setup.toml"
    assert old in SETUP_TEXT
    path.write_text(SETUP_TEXT.replace(old, new, 1))
    with pytest.raises(SetupFileError, match=rf"{re.escape(key)}: names .* twice"):
        load_setup(path)


def test_the_bundled_files_pass():
    check_positions(load_setup(DATA / "setup.toml"), *model_extent_m(MODEL))


@pytest.mark.parametrize("factor, guess", [(1e-3, "kN logged as N"), (1e3, "mN logged as N"),
                                           (0.2248, "lbf logged as N")])
def test_a_force_in_another_unit_is_questioned_and_not_fitted(tmp_path, capsys, factor, guess):
    """A force in kN labelled N gave support.c_z = 51 000 +- 1000 (true 84 000), "clear of
    resonance" and a written model: the FRF level is checked against the model's."""
    import dataclasses

    from hopperid.cli import main
    from hopperid.ingest import read_log
    from hopperid.ingest.writers import write_log

    rec = read_log(DATA / "logs" / "hammer.mcap")
    streams = tuple(dataclasses.replace(s, values=s.values * factor)
                    if s.topic == "/rig/hammer" else s for s in rec.streams)
    log = tmp_path / "scaled.mcap"
    write_log(dataclasses.replace(rec, streams=streams), log)
    setup = str(DATA / "setup.toml")
    assert main(["identify", str(log), "--setup", setup]) == 0
    assert f"the force's declared unit is likely wrong ({guess}?)" in capsys.readouterr().err
    out = tmp_path / "u.toml"
    assert main(["update", str(log), "--setup", setup, "--free", "support.c_z",
                 "--out", str(out)]) == 2
    assert "fix the unit first" in capsys.readouterr().err and not out.exists()


def test_the_bundled_logs_are_at_the_models_level():
    import warnings

    from hopperid.experiment.quality import frf_level_ratio
    from hopperid.ingest import read_log
    from hopperid.measurement import measurement_from_recording
    from hopperid.measurement.frfs import test_frf
    from hopperid.model import assemble, build_basis

    setup = load_setup(DATA / "setup.toml")
    basis = build_basis(MODEL)
    for name in ("hammer", "chirp"):
        m = measurement_from_recording(read_log(DATA / "logs" / f"{name}.mcap"), setup, MODEL,
                                       basis.chain)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            estimate = test_frf(m, (2.0, 45.0))[1]
        assert 0.7 < frf_level_ratio(m, estimate, assemble(MODEL, basis)) < 1.3


def _scaled_numbers(text: str, key: str, factor: float) -> str:
    """``text`` with every number of ``key = <number or inline table>`` times ``factor``."""
    def scale(m: re.Match) -> str:
        return m.group(1) + re.sub(r"-?\d+(?:\.\d*)?(?:e-?\d+)?",
                                   lambda n: f"{factor * float(n.group()):g}", m.group(2))
    return re.sub(rf"(?m)^({key} = )(.*)$", scale, text)


@pytest.mark.parametrize("ratio", [24.3, 1 / 31.6, 0.3, 3.0])
def test_a_model_far_from_the_identified_modes_is_questioned(ratio):
    from hopperid.experiment.checks import model_scale_warnings

    f = [6.06, 10.49, 12.27, 14.62]
    [text] = model_scale_warnings([(v, v / ratio) for v in f], "m.toml")
    assert text.startswith(f"m.toml: the identified modes are {ratio:.3g} x the frequencies")
    assert "a mass in g, or a stiffness in kN/m" in text
    assert model_scale_warnings([(v, v * 1.2) for v in f], "m.toml") == []   # a model-form error
    assert model_scale_warnings([(v, float("nan")) for v in f], "m.toml") == []
    assert model_scale_warnings([], "m.toml") == []


def test_stiffnesses_in_kn_per_m_are_questioned_by_identify(tmp_path, capsys):
    """Stiffnesses in kN/m where N/m is declared put every model mode 31.6 x too low; the
    modes still paired by shape (10.49 Hz with a model mode at 0.33 Hz), with no word."""
    from hopperid.cli import main

    text = _scaled_numbers(MODEL_TEXT, "stiffness_n_m", 1e-3)
    assert text != MODEL_TEXT
    model = tmp_path / "kn.toml"
    model.write_text(text)
    setup = str(DATA / "setup.toml")
    assert main(["identify", str(DATA / "logs" / "hammer.mcap"), "--setup", setup,
                 "--model", str(model)]) == 0
    err = capsys.readouterr().err
    assert re.search(rf"{re.escape(str(model))}: the identified modes are 3\d(\.\d)? x the "
                     r"frequencies of the model", err), err
    assert main(["identify", str(DATA / "logs" / "hammer.mcap"), "--setup", setup]) == 0
    assert "x the frequencies of the model" not in capsys.readouterr().err
