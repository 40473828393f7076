"""Model files: round trip, parameters by name, and clear errors for bad files."""

import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hopperid.errors import ModelFileError, ParameterError
from hopperid.model import (assemble, build_basis, get_parameter, parameter_derivative,
                            parameter_names, read_model, set_parameters, write_model)

MODEL = Path(__file__).parents[2] / "data" / "models" / "scaled_hopper.toml"


@pytest.fixture()
def raw():
    return tomllib.loads(MODEL.read_text())


def write(tmp_path, raw):
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(raw))
    return path


def test_written_model_reads_back_identical(tmp_path):
    model = read_model(MODEL)
    again = read_model(write_model(model, tmp_path / "copy.toml"))
    assert again.__class__ is model.__class__
    assert again.bodies == model.bodies and again.elements == model.elements
    assert again.excitations == model.excitations and again.name == model.name
    np.testing.assert_array_equal(assemble(again).C, assemble(model).C)


@pytest.mark.parametrize("edit, match", [
    (lambda r: r["body"][0].pop("mass_kg"), r"body\[0\]\.mass_kg: missing \(required\)"),
    (lambda r: r["body"][1].update(colour="red"), r"body\[1\]\.colour: unknown key \(allowed: name, mass_kg, "),
    (lambda r: r["body"][0].update(mass_kg=-1.0), r"body\[0\].mass_kg: mass must be positive"),
    (lambda r: r["element"][2]["stiffness_n_m"].update(z=-5.0),
     r"element\[2\].stiffness_n_m.z: must be >= 0"),
    (lambda r: r["body"][0]["inertia_kg_m2"].update(xy=5.0),
     r"body\[0\].inertia_kg_m2: inertia tensor is not positive definite"),
    (lambda r: r["element"][0].update(other="frame"),
     r"element\[0\].other: element attached to unknown body 'frame'"),
    (lambda r: r["element"][4].update(body="piston"),
     r"element\[4\].body: element attached to unknown body 'piston'"),
    (lambda r: r.pop("model"), r"bad\.toml: model: missing \(required\)"),
    (lambda r: r["body"][1].update(parent="chassis"), r"body\[1\].parent: parent 'chassis'"),
    (lambda r: r["element"][1].update(name="support.1"), r"duplicate element name 'support.1'"),
    (lambda r: r["body"][0].update(joint="ball"), r"body\[0\]\.joint: 'ball' is not one of free, prismatic, fixed"),
])
def test_bad_model_file_names_file_and_key(tmp_path, raw, edit, match):
    edit(raw)
    path = write(tmp_path, raw)
    with pytest.raises(ModelFileError, match=match) as info:
        read_model(path)
    assert str(path) in str(info.value)


def test_invalid_toml_names_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[model\nname = 1")
    with pytest.raises(ModelFileError, match="broken.toml: not valid TOML"):
        read_model(path)


def test_parameters_by_name():
    model = read_model(MODEL)
    names = parameter_names(model)
    for name in ("support.c_x", "support.b_y", "support.3.c_z", "rod.c", "rod.b", "hopper.m",
                 "hopper.J_xx", "rod.m"):
        assert name in names
    assert get_parameter(model, "support.c_z") == 80e3
    assert get_parameter(model, "rod.c") == 5e3
    soft = set_parameters(model, {"support.3.c_z": 56e3})
    assert get_parameter(soft, "support.3.c_z") == 56e3
    assert get_parameter(soft, "support.1.c_z") == 80e3
    with pytest.raises(ParameterError, match="differs across its elements"):
        get_parameter(soft, "support.c_z")
    with pytest.raises(ParameterError, match=r"unknown parameter 'support.k_x'.*support.c_x"):
        get_parameter(model, "support.k_x")


def test_parameter_derivatives_are_exact():
    # M, B, C are linear in the parameters: a finite step reproduces the derivative exactly
    model = read_model(MODEL)
    basis = build_basis(model)
    base = assemble(model, basis)
    for name in ("support.c_x", "support.3.c_z", "rod.b", "hopper.m", "hopper.J_xy", "rod.m"):
        value = get_parameter(model, name)
        step = 0.5 * (abs(value) if value else 1.0)
        moved = assemble(set_parameters(model, {name: value + step}), basis)
        d_m, d_b, d_c = parameter_derivative(model, basis, name)
        for got, new, old in ((d_m, moved.M, base.M), (d_b, moved.B, base.B),
                              (d_c, moved.C, base.C)):
            np.testing.assert_allclose(got * step, new - old, atol=1e-9 * max(1, abs(old).max()))


LOADED = MODEL.with_name("scaled_hopper_loaded.toml")


def test_a_load_whose_inertia_follows_its_mass(tmp_path):
    # fill: 5 kg with an inertia per kg; its mass moves its inertia, and the derivative of
    # M with respect to fill.m holds both (M is linear in fill.m: a finite step is exact)
    model = read_model(LOADED)
    fill = next(b for b in model.bodies if b.name == "fill")
    assert fill.inertia_kg_m2.zz == pytest.approx(5.0 * 0.0267)
    heavier = set_parameters(model, {"fill.m": 8.0})
    moved = next(b for b in heavier.bodies if b.name == "fill")
    assert moved.inertia_kg_m2.xx == pytest.approx(8.0 * 0.0167)
    basis = build_basis(model)
    d_m, _, d_c = parameter_derivative(model, basis, "fill.m")
    np.testing.assert_allclose(d_m * 3.0, assemble(heavier, basis).M - assemble(model, basis).M,
                               atol=1e-12)
    np.testing.assert_allclose(d_c * 3.0, assemble(heavier, basis).C - assemble(model, basis).C,
                               atol=1e-9)
    again = read_model(write_model(heavier, tmp_path / "again.toml"))
    assert again.bodies == heavier.bodies
    assert "inertia_per_kg_m2" in (tmp_path / "again.toml").read_text()


def test_a_load_gives_one_inertia_only(tmp_path, raw):
    raw["body"][1]["inertia_per_kg_m2"] = {"xx": 1.0, "yy": 1.0, "zz": 1.0}
    with pytest.raises(ModelFileError, match=r"body\[1\]: give exactly one of inertia_kg_m2"):
        read_model(write(tmp_path, raw))
    del raw["body"][1]["inertia_per_kg_m2"], raw["body"][1]["inertia_kg_m2"]
    with pytest.raises(ModelFileError, match=r"body\[1\]: inertia_kg_m2: missing"):
        read_model(write(tmp_path, raw))
