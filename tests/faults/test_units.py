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


@pytest.mark.parametrize("factor, guess", [
    pytest.param(1e-3, "kN logged as N", marks=pytest.mark.slow),
    pytest.param(1e3, "mN logged as N", marks=pytest.mark.slow), (0.2248, "lbf logged as N")])
def test_a_force_in_another_unit_is_questioned_and_not_fitted(tmp_path, capsys, factor, guess):
    """A force in kN labelled N gave support.c_z = 51 000 +- 1000 (true 84 000), "clear of
    resonance" and a written model: the FRF level is checked against the model's. (kN and
    mN, an identify and an update each, are slow: lbf takes the same path by default, and
    every unit's guess is checked on files by test_every_unit_mistake_of_a_file_is_questioned.)"""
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


# ---------------------------------------------------------------- universal files of FRFs
# Issue 28: a universal file of FRFs with a wrong unit label (the force in kN labelled N,
# (m/s^2)/N labelled g/N) was identified with exit 0 and no word. The truth is the bundled
# chirp log's FRF (the magnet on x2, 18 channels), whose level against the model the log
# check measures (0.80: the model's supports are off the rig's); written as a run writes
# results.uff, then scaled or relabelled by a known factor.

#: Unit mistakes of a file's FRFs: the factor they put on the values, the guess named.
LABEL_MISTAKES = [(1000.0, "kN labelled N"), (1e-3, "mN labelled N"),
                  (9.80665, "(m/s^2)/N labelled g/N, or kgf labelled N"),
                  (4.4482216152605, "lbf labelled N"), (1 / 9.80665, "g/N labelled (m/s^2)/N")]


@pytest.fixture(scope="module")
def chirp():
    """The chirp log's measurement, FRF and level ratio by the log check (variance-aware)."""
    import warnings

    from hopperid.experiment.quality import frf_level_ratio
    from hopperid.ingest import read_log
    from hopperid.measurement import measurement_from_recording
    from hopperid.measurement.frfs import test_frf
    from hopperid.model import assemble, build_basis

    setup = load_setup(DATA / "setup.toml")
    basis = build_basis(MODEL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = measurement_from_recording(read_log(DATA / "logs" / "chirp.mcap"), setup, MODEL,
                                       basis.chain)
        estimate = test_frf(m, (2.0, 45.0))[1]
    return setup, m, estimate, frf_level_ratio(m, estimate, assemble(MODEL, basis))


def _results_uff(path, chirp, factor=1.0, **changes):
    """The chirp FRF (times ``factor``, a number or one per line) as ``hopperid run`` writes results.uff, every
    dataset 58 with ``changes`` (a unit label, a reference node)."""
    from hopperid.exchange.results import results_datasets
    from hopperid.exchange.write import write_uff

    setup, m, estimate, _ = chirp
    doc = {"pipeline": {"name": "units"}, "modes": [],
           "frfs": [{"key": "0", "channels": list(m.channel_names), "inputs": list(m.input_names)}]}
    arrays = {"frf.0.frequency_hz": estimate.frequency_hz, "frf.0.H": estimate.H * factor}
    sets = [{**d, **changes} if d["type"] == 58 else d
            for d in results_datasets(doc, arrays, setup, MODEL)]
    return write_uff(path, sets)


def _file_check(path, setup):
    """The level check of a file's FRFs over their band (as ``identify`` makes it), and
    the warnings it gives."""
    import warnings

    from hopperid.exchange.identify import default_band
    from hopperid.experiment.uff_identify import level_check, read_frf_files, warn_level
    from hopperid.model import assemble, build_basis

    basis = build_basis(MODEL)
    frfs = read_frf_files([path])
    check = level_check(frfs, default_band(frfs.estimate.frequency_hz), setup, MODEL,
                        basis.chain, assemble(MODEL, basis))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_level(check, [str(path)])
    return check, [w.message for w in caught]


def _identify_json(path, capsys) -> tuple[dict, str]:
    import json

    from hopperid.cli import main

    code = main(["identify", str(path), "--setup", str(DATA / "setup.toml"), "--max-order",
                 "20", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out), err


def test_a_universal_file_at_the_models_level_passes(chirp, tmp_path):
    """The clean file: no warning, and the level the log check finds for the same test
    (file 0.796, log 0.800: the file carries no variance, so only the lines near each
    channel's modelled peak count)."""
    import warnings

    from hopperid.experiment.uff_identify import identify_uff

    path = _results_uff(tmp_path / "results.uff", chirp)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = identify_uff([path], setup=chirp[0], model=MODEL, orders=range(2, 21))
    assert [str(w.message) for w in caught] == []
    check = found.level_check
    assert check.reason == "" and check.references == ("301+X",) and check.not_used == ()
    assert 0.5 < check.ratio < 2.0
    assert check.ratio == pytest.approx(chirp[3], rel=0.03)


def test_a_force_in_kn_labelled_n_is_questioned(chirp, tmp_path, capsys):
    """The values x 1000 ((m/s^2)/kN labelled (m/s^2)/N): a warning on stderr naming the
    file, the ratio and the guess; the JSON on stdout intact, with the ratio."""
    path = _results_uff(tmp_path / "kn.uff", chirp, 1000.0)
    doc, err = _identify_json(path, capsys)
    assert "the files' unit label is likely wrong (kN labelled N?)" in err
    clean = _file_check(_results_uff(tmp_path / "clean.uff", chirp), chirp[0])[0].ratio
    assert doc["level_check"]["ratio"] == pytest.approx(1000 * clean, rel=1e-9)
    assert f"warning: {path}: the measured FRFs are {1000 * clean:.3g} x the model's" in err


def test_g_labelled_data_in_m_s2_are_questioned(chirp, tmp_path):
    """(m/s^2)/N values labelled g/N: read 9.81 x too high, and said so."""
    from hopperid.findings import FORCE_SCALE

    clean = _file_check(_results_uff(tmp_path / "clean.uff", chirp), chirp[0])[0]
    check, [warning] = _file_check(_results_uff(tmp_path / "g.uff", chirp,
                                                ordinate_axis_units_lab="g"), chirp[0])
    assert check.ratio / clean.ratio == pytest.approx(9.80665, rel=1e-9)
    assert warning.finding.kind == FORCE_SCALE
    assert "(m/s^2)/N labelled g/N" in str(warning)


@pytest.mark.parametrize("factor, guess", LABEL_MISTAKES)
def test_every_unit_mistake_of_a_file_is_questioned(chirp, tmp_path, factor, guess):
    """The class: each mistake scales the level by its factor exactly, is warned as a
    force-scale finding with its ratio and named; the clean file is not warned."""
    from hopperid.findings import FORCE_SCALE

    clean, none = _file_check(_results_uff(tmp_path / "clean.uff", chirp), chirp[0])
    assert none == [] and 0.5 < clean.ratio < 2.0
    check, [warning] = _file_check(_results_uff(tmp_path / "x.uff", chirp, factor), chirp[0])
    assert check.ratio == pytest.approx(factor * clean.ratio, rel=1e-9)
    assert warning.finding.kind == FORCE_SCALE
    assert warning.finding.values["ratio"] == check.ratio
    assert f"({guess}?)" in str(warning)


@pytest.mark.parametrize("power, code, label, scale", [(-1, 11, "m/s", 1.0),
                                                      (-2, 8, "mm", 1e3)])
def test_mobility_and_receptance_files_are_checked_as_accelerance(chirp, tmp_path, power,
                                                                  code, label, scale):
    """The same FRF as mobility [m/(N s)] or receptance in mm/N: the same level (to the
    single precision a dataset 58 stores its frequency lines in)."""
    import numpy as np

    clean = _file_check(_results_uff(tmp_path / "clean.uff", chirp), chirp[0])[0]
    factor = scale * (2j * np.pi * chirp[2].frequency_hz) ** power
    path = _results_uff(tmp_path / "other.uff", chirp, factor, ordinate_spec_data_type=code,
                        ordinate_axis_units_lab=label)
    check, warned = _file_check(path, chirp[0])
    assert warned == [] and check.ratio == pytest.approx(clean.ratio, rel=1e-5)


def test_a_foreign_file_is_not_checked_and_says_why(chirp, tmp_path, capsys):
    """References that are none of the setup's excitations (node 7 of another numbering):
    no guess, no warning, the reason in the document; even with the values x 1000."""
    path = _results_uff(tmp_path / "foreign.uff", chirp, 1000.0, ref_node=7)
    doc, err = _identify_json(path, capsys)
    assert err == ""
    assert doc["level_check"]["ratio"] is None and doc["level_check"]["references"] == []
    assert doc["level_check"]["reason"] == (
        "no reference maps to an excitation of the setup (7+X: node 7 is none of the "
        "setup's excitations (nodes 301..302))")


@pytest.mark.parametrize("node, direction, reason", [
    (0, 0, "node 0 is none of the setup's excitations"),
    (302, 1, "excitation 'hammer' is a force vector: its direction comes from the record"),
])
def test_a_reference_without_a_known_force_is_left_out(chirp, tmp_path, node, direction,
                                                       reason):
    """A reference at node 0, or at the hammer (a force vector whose direction hopperid
    takes from its record; results.uff gives the axis of its first field): not checked."""
    path = _results_uff(tmp_path / "ref.uff", chirp, 1000.0, ref_node=node, ref_dir=direction)
    check, warned = _file_check(path, chirp[0])
    assert warned == [] and check.ratio != check.ratio          # nan: not made
    assert reason in check.reason and reason in check.not_used[0][1]


def test_a_reference_off_its_excitations_axis_is_left_out(chirp, tmp_path):
    """A one-axis hammer (a force cell along z) whose file reference says X: not checked;
    along Z it is (the direction is the setup's, the sign immaterial to a level)."""
    path = tmp_path / "setup.toml"
    path.write_text(SETUP_TEXT.replace('fields = ["wrench.force.x", "wrench.force.y", '
                                       '"wrench.force.z"]', 'fields = ["wrench.force.z"]'))
    setup = load_setup(path)
    check = _file_check(_results_uff(tmp_path / "x.uff", chirp, ref_node=302), setup)[0]
    assert check.reason.endswith("(302+X: excitation 'hammer' acts along Z, the file's "
                                 "reference is 302+X)")
    check = _file_check(_results_uff(tmp_path / "z.uff", chirp, ref_node=302, ref_dir=-3),
                        setup)[0]
    assert check.reason == "" and check.references == ("302-Z",) and check.ratio > 0
