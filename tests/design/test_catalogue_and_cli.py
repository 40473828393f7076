"""Catalogue designs (a part number per support) and the command line's input checks.

Oracle: the independent eigen-solution of :mod:`tests.design.test_design` on the model with
the chosen parts fitted, and an exhaustive check here that every cheaper assignment fails.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.design import Catalogue, design, read_catalogue
from hopperid.design.output import design_json
from hopperid.errors import DesignError
from hopperid.model import read_model, set_parameters
from tests.design.test_design import MODEL, meets_criteria

CATALOGUE = Path(__file__).resolve().parents[2] / "data" / "catalogues" / "mounts.toml"
AXES = "xyz"


def fitted(model, part, supports=(1, 2, 3, 4)):
    values = {}
    for n in supports:
        for a, (c, b) in zip(AXES, zip(part.stiffness_n_m, part.damping_n_s_m)):
            values[f"support.{n}.c_{a}"] = c
            values[f"support.{n}.b_{a}"] = b
    return set_parameters(model, values)


def cost(model, part) -> float:
    nominal = np.array([35e3, 35e3, 80e3, 98.0, 67.0, 47.0])
    return float(np.sum(np.log(np.array([*part.stiffness_n_m, *part.damping_n_s_m]) / nominal) ** 2))


@pytest.fixture(scope="module")
def nominal():
    return read_model(MODEL)


@pytest.fixture(scope="module")
def exact_parts() -> Catalogue:
    """The example catalogue with every tolerance 0."""
    cat = read_catalogue(CATALOGUE)
    return dataclasses.replace(cat, parts=tuple(dataclasses.replace(p, tolerance=0.0)
                                                for p in cat.parts))


def test_shared_catalogue_design_is_the_cheapest_part_that_meets_both(nominal, exact_parts):
    band, clearance, settle = (7.0, 10.0), 0.15, 2.5
    doc = design_json(design(nominal, band, clearance, settle, catalogue=exact_parts))
    assert doc["feasible"] is True
    chosen = doc["proposal"]["parts"]["support.1+support.2+support.3+support.4"]
    part = next(p for p in exact_parts.parts if p.part == chosen)
    assert meets_criteria(fitted(nominal, part), band, clearance, settle) == (True, True)
    for other in exact_parts.parts:
        if cost(nominal, other) < cost(nominal, part):
            assert meets_criteria(fitted(nominal, other), band, clearance, settle) != (True, True)


def test_tolerance_picks_the_part_that_stays_clear(nominal):
    """With 3 % tolerance the cheapest exact answer (AV-26-50-D, 1 % from a limit) is
    not clear with 95 % probability; the answer must be a part that is."""
    doc = design_json(design(nominal, (7.0, 10.0), 0.15, 2.5,
                             catalogue=read_catalogue(CATALOGUE), samples=500))
    assert doc["feasible"] is True
    assert doc["proposal"]["parts"]["support.1+support.2+support.3+support.4"] == "AV-27-56-D"
    assert doc["robust"]["lower_bound"] >= 0.95


def test_worn_support_gets_one_part(nominal):
    worn = set_parameters(nominal, {"support.3.c_z": 0.7 * 80e3})
    cat = read_catalogue(CATALOGUE)
    doc = design_json(design(worn, (7.96, 9.0), 0.15, 6.0, vary=["support.3.*"], catalogue=cat,
                             samples=300))
    assert doc["feasible"] is True
    part = next(p for p in cat.parts if p.part == doc["proposal"]["parts"]["support.3"])
    assert meets_criteria(fitted(worn, part, (3,)), (7.96, 9.0), 0.15, 6.0) == (True, True)


def test_catalogue_needs_every_axis_of_a_support(nominal):
    with pytest.raises(DesignError, match=r"vary all of them .*support\.3\.\*"):
        design(nominal, (7.0, 10.0), 0.15, vary=["support.3.c_z"],
               catalogue=read_catalogue(CATALOGUE))


def test_bad_catalogue_entry_is_named(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[[mount]]\npart = "A"\nstiffness_n_m = { x = -1 }\n'
                    'damping_n_s_m = { x = 1 }\n', encoding="utf-8")
    with pytest.raises(DesignError, match=r"bad\.toml: mount\[0\]\.stiffness_n_m\.x: must be >= 0"):
        read_catalogue(path)


@pytest.mark.parametrize("args, message", [
    (["--operating-hz", "7-10"], "--operating-hz '7-10'"),
    (["--operating-hz", "10,7"], "need 0 < LO <= HI"),
    (["--operating-hz", "7,10", "--vary", "support.q"], "unknown parameter 'support.q'"),
    (["--operating-hz", "7,10", "--bounds", "support.c_x=1"], "expected NAME=LO:HI"),
    (["--operating-hz", "7,10", "--bounds", "rod.b=1:2"], "'rod.b' is not a varied"),
    (["--operating-hz", "7,10", "--vary", "support.c_z,support.3.c_z"], "set the same element"),
    (["--operating-hz", "7,10", "--verify"], "--verify needs --setup SETUP.toml"),
])
def test_bad_options_exit_2_with_one_line(capsys, args, message):
    assert main(["design", str(MODEL), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_out_never_overwrites_the_model(tmp_path, capsys):
    model = tmp_path / "m.toml"
    model.write_text(MODEL.read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["design", str(model), "--operating-hz", "7.96", "--out", str(model)]) == 2
    assert "overwrite" in capsys.readouterr().err
    assert model.read_text(encoding="utf-8") == MODEL.read_text(encoding="utf-8")


def test_plot_and_out_files(tmp_path, capsys):
    out, png = tmp_path / "proposed.toml", tmp_path / "modes.png"
    assert main(["design", str(MODEL), "--operating-hz", "7,10", "--settle-s", "2.5",
                 "--out", str(out), "--plot", str(png), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert png.stat().st_size > 10_000
    assert meets_criteria(read_model(out), (7, 10), 0.15, 2.5) == (True, True)
    assert doc["plot"] == str(png)


def test_uncertainty_read_from_either_results_layout(tmp_path):
    from hopperid.design import read_uncertainty

    entries = {"support.c_z": {"value": 80e3, "std": 800.0, "initial": 80e3},
               "support.b_x": {"value": 98.0, "std": None, "initial": 98.0}}
    for doc in ({"update": {"parameters": entries}}, {"parameters": entries}):
        path = tmp_path / "results.json"
        path.write_text(json.dumps(doc), encoding="utf-8")
        unc = read_uncertainty(path)
        assert unc.names == ("support.c_z",) and np.allclose(unc.relative_std, [0.01])
        assert unc.skipped == ("support.b_x",)
    path.write_text(json.dumps({"modes": []}), encoding="utf-8")
    with pytest.raises(DesignError, match="results.json: no 'parameters'"):
        read_uncertainty(path)


@pytest.mark.parametrize("given, written", [("DIR", "DIR/design.png"), ("DIR/modes", "DIR/modes.png")])
def test_plot_into_a_folder_or_without_suffix_is_where_it_says(tmp_path, capsys, given, written):
    """``--plot DIR`` wrote nothing there (matplotlib saved DIR.png beside it)."""
    given, written = (p.replace("DIR", str(tmp_path)) for p in (given, written))
    assert main(["design", str(MODEL), "--operating-hz", "7,10", "--plot", given, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plot"] == written
    assert Path(written).stat().st_size > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == [Path(written).name]


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_outputs_into_a_missing_folder_are_refused_first(tmp_path, capsys, option):
    assert main(["design", str(MODEL), "--operating-hz", "7,10", option,
                 str(tmp_path / "none" / "x.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
