"""Modes of pyuff-written FRF files of a known 8-DOF system (truth: its eigenproblem).

Tolerances are those of the modal tests (tests/modal/test_modal_plscf.py): 0.05 % in
frequency and 2 % in damping ratio for well-excited modes, 0.5 % and 10 % for the weak or
heavily damped one (mode 4, 8 % damping).
"""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.exchange.identify import identify_frf_set
from hopperid.exchange.functions import frf_set
from hopperid.exchange.read import read_uff
from hopperid.findings import FORCE_SCALE, findings_of
from hopperid.modal import mac
from hopperid.experiment.uff_identify import identify_uff
from tests.exchange.uff_system import (make_system, true_damping_ratio, true_frequency_hz,
                                       write_with_pyuff)

HEAVY = 4


def _check(modes, system, heavy_tol=(5e-3, 0.10), band=(0.0, np.inf)):
    f_true, z_true = true_frequency_hz(system), true_damping_ratio(system)
    inside = np.flatnonzero((f_true > band[0]) & (f_true < band[1]))
    assert len(modes) == inside.size, [round(m.frequency_hz, 3) for m in modes]
    for k, mode in zip(inside, sorted(modes, key=lambda m: m.frequency_hz)):
        tol = heavy_tol if k == HEAVY else (5e-4, 0.02)
        assert abs(mode.frequency_hz / f_true[k] - 1) < tol[0], (k, mode.frequency_hz)
        assert abs(mode.damping_ratio / z_true[k] - 1) < tol[1], (k, mode.damping_ratio)


@pytest.fixture(scope="module")
def ascii_result(ascii_file):
    return identify_uff([ascii_file])


def test_ascii_modes_within_modal_tolerances(ascii_result, system):
    _check(ascii_result.modes.modal.modes, system)
    assert not ascii_result.modes.reciprocal
    assert ascii_result.modes.modal.settings["refined"]


def test_shapes_at_the_measured_dofs(ascii_result, system):
    for k, mode in enumerate(ascii_result.modes.modal.modes):
        assert mac(mode.shape, system.shapes[:, k])[0, 0] > 0.99, k
    assert [d.node for d in ascii_result.modes.shape_dofs] == list(system.response_nodes)


def _roving_hammer(s, path, band=None):
    path = write_with_pyuff(path, s, binary=True, unit="mm/s^2/N", roving_hammer=True)
    found = identify_frf_set(frf_set(read_uff(path).functions), band_hz=band)
    assert found.reciprocal and found.frf.estimate.H.shape[:2] == (1, s.H.shape[0])
    _check(found.modal.modes, s, band=band or (0.0, np.inf))
    assert [d.node for d in found.shape_dofs] == list(s.response_nodes)
    return found


def test_roving_hammer_binary_by_reciprocity(system, uff_dir):
    """One response, twelve hammer references, 58b in mm/s^2/N, the band 5-110 Hz with
    the close pair and the heavily damped mode: modes at the references."""
    _roving_hammer(system, uff_dir / "hammer.uff", band=(5.0, 110.0))


@pytest.mark.slow
def test_close_pair_with_ten_hammer_points(tmp_path):
    """Ten hammer points (the unweighted pass merges the close pair into one mode of low
    MPC at the suggested order): every mode within tolerance."""
    _roving_hammer(make_system(n_responses=10), tmp_path / "h.uff")


def test_cli_identify_uff_json(binary_file, capsys, system):
    assert main(["identify", str(binary_file), "--band", "5,60", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    f_true = true_frequency_hz(system)
    found = [m["frequency_hz"] for m in doc["modes"]]
    assert len(found) == 4 and doc["frf_type"] == "accelerance"
    np.testing.assert_allclose(found, f_true[:4], rtol=5e-4)
    assert set(doc["modes"][0]["shape"]) == {f"{n}+Z" for n in system.response_nodes}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [21, 22, 23])
def test_heavier_noise_and_more_channels(seed, tmp_path):
    """30 channels, 3 % noise: still every mode, no spurious one."""
    s = make_system(n_responses=30, seed=seed, relative_noise=0.03, floor_snr=150.0)
    path = write_with_pyuff(tmp_path / "n.uff", s, binary=True)
    _check(identify_uff([path]).modes.modal.modes, s, heavy_tol=(5e-3, 0.10))


def _hopper_frfs(f: np.ndarray, seed: int = 3):
    """The hopper model's FRFs (magnet and an oblique hammer) on ``f`` with 0.3 % noise:
    (setup, model, undamped truth, H, noisy H)."""
    from pathlib import Path

    from hopperid.ingest import load_setup
    from hopperid.model import assemble, build_basis, modal_analysis, read_model
    from hopperid.model.lagrange import generalized_force
    from hopperid.model.response import excitation_vector
    from hopperid.model.sensors import specific_force_frf
    from hopperid.measurement.measurement import sensor_map

    setup = load_setup(Path(__file__).resolve().parents[2] / "data" / "setup.toml")
    model = read_model(setup.model)
    basis = build_basis(model)
    lm = assemble(model, basis)
    inputs = np.column_stack([
        excitation_vector(model, basis.chain, "magnet"),
        generalized_force(basis.chain, "hopper", np.array([0.1, 0.2, 0.3]),
                          np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5]))])
    H = specific_force_frf(lm, f, inputs, sensor_map(setup, model, basis.chain))
    rng = np.random.default_rng(seed)
    noisy = H + 0.003 * np.abs(H) * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
    return setup, model, modal_analysis(lm), H, noisy


def _frf_entry(key: str, setup) -> dict:
    from hopperid.measurement.measurement import channel_names

    return {"key": key, "channels": list(channel_names(setup)), "inputs": ["magnet", "hammer"]}


@pytest.mark.parametrize("lines_per_hz", [16, pytest.param(32, marks=pytest.mark.slow)])
def test_hopper_results_uff_read_back_mapped_and_paired(tmp_path, lines_per_hz):
    """The hopper model's FRFs with noise, written by hopperid as results.uff (with the
    model FRFs beside them), identified with --setup: modes paired with the model's (on
    16 lines per Hz by default, 1.5 s; on 32, 4.6 s, slow)."""
    from hopperid.pipeline.results import TestResult
    from hopperid.exchange.results import write_results_uff

    f = np.arange(2.0, 45.0, 1 / lines_per_hz)
    setup, model, truth, H, noisy = _hopper_frfs(f)
    doc = {"pipeline": {"name": "readback"}, "modes": [], "frfs": [_frf_entry("0", setup)]}
    result = TestResult(document=doc, arrays={"frf.0.frequency_hz": f, "frf.0.H": noisy,
                                              "frf.0.model_initial": H})
    path = write_results_uff(result.document, result.arrays, setup.path, None, tmp_path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = identify_uff([path], band_hz=(3.0, 42.0), setup=setup, model=model)
    assert not [w for w in caught if "x the frequencies of the model" in str(w.message)]
    assert found.modes.frf.estimate.settings["model_frfs_left_out"] == H.shape[0] * 2
    assert len(found.modes.modal.modes) == 7
    assert found.model_mode == tuple(range(7)) and min(found.mac) > 0.95
    error = [m.frequency_hz for m in found.modes.modal.modes] / truth.frequency_hz - 1
    heavy = truth.damping_ratio > 0.1                 # modes 3 and 4: 10.5 % and 12 %
    assert np.all(np.abs(error[~heavy]) < 5e-4) and np.all(np.abs(error[heavy]) < 5e-3), error


def _two_tests_uff(folder) -> Path:
    """results.uff of two tests on two grids (1/32 and 1/20 Hz), test 0 with both models."""
    from hopperid.exchange.results import write_results_uff

    f0, f1 = np.arange(2.0, 45.0, 1 / 32), np.arange(2.0, 45.0, 1 / 20)
    setup, model, _, H0, noisy0 = _hopper_frfs(f0)
    _, _, _, H1, noisy1 = _hopper_frfs(f1, seed=4)
    doc = {"pipeline": {"name": "two"}, "modes": [],
           "frfs": [_frf_entry("0", setup), _frf_entry("1", setup)]}
    arrays = {"frf.0.frequency_hz": f0, "frf.0.H": noisy0, "frf.0.model_initial": H0,
              "frf.0.model_updated": H0, "frf.1.frequency_hz": f1, "frf.1.H": noisy1}
    return write_results_uff(doc, arrays, setup.path, None, folder)


def test_results_uff_of_two_tests_names_its_models_and_lets_the_user_pick(tmp_path, capsys):
    """Two tests on two grids: ``hopperid identify results.uff`` failed on the grids; each
    FRF now says which model it is (initial, updated) and ``--test`` picks the test (its
    grid: 101 lines in 3-8 Hz are test 1's 1/20 Hz; its 7 modes: the slow test below, a
    results.uff's modes by default: test_hopper_results_uff_read_back_mapped_and_paired)."""
    from hopperid.errors import LogFormatError

    path = _two_tests_uff(tmp_path)
    labels = {" ".join(fn.description.split()[:-1]) for fn in read_uff(path).functions}
    assert labels == {"measured test 0", "initial model test 0", "updated model test 0",
                      "measured test 1"}
    with pytest.raises(LogFormatError, match=r"holds the FRFs of 2 tests \(0, 1\); pick one"):
        identify_uff([path])
    assert main(["identify", str(path), "--test", "2"]) == 2
    assert "no test '2' (tests: 0, 1)" in capsys.readouterr().err
    # a band too narrow for the orders was a LinAlgError traceback from pLSCF's Cholesky
    assert main(["identify", str(path), "--test", "1", "--band", "3,8"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: pLSCF: the band 3-8 Hz (101 lines) cannot support model order" in err
    assert "Traceback" not in err and err.count("\n") == 1


@pytest.mark.slow
def test_the_test_picked_from_a_results_uff_of_two_is_identified(tmp_path, capsys):
    """``--test 1`` of the two-test results.uff: test 1's 7 modes."""
    path = _two_tests_uff(tmp_path)
    assert main(["identify", str(path), "--test", "1", "--band", "3,42", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["modes"]) == 7


@pytest.mark.slow
@pytest.mark.parametrize("frf_type, unit, power", [("accelerance", "m/s^2", 0),
                                                   ("mobility", "mm/s", -1),
                                                   ("receptance", "in", -2)])
def test_free_beam_roving_hammer_any_frf_type(tmp_path, frf_type, unit, power):
    """Another structure: a free-free beam (closed-form modes), eight hammer points, one
    accelerometer, suspension modes below the band, 0.1-0.6 % damping: every bending mode
    within 0.01 %, no other mode, no divergence, whatever the FRF type and unit."""
    import warnings

    import pyuff

    from tests.exchange.beam import make_beam

    b = make_beam(n_points=8, df_hz=1.0)
    s = 2j * np.pi * b.frequency_hz
    H = b.H * np.where(s == 0, 1, s) ** power
    scale = {"m/s^2": 1.0, "mm/s": 1e3, "in": 1 / 0.0254}[unit]
    sets = [pyuff.prepare_58(binary=1, func_type=4, rsp_node=100, rsp_dir=3, ref_node=k + 1,
                             ref_dir=-3, data=H[0, k] * scale, x=b.frequency_hz, id1="beam",
                             rsp_ent_name="b", ref_ent_name="b", abscissa_spacing=1,
                             abscissa_spec_data_type=18, abscissa_axis_units_lab="Hz",
                             ordinate_spec_data_type={0: 12, -1: 11, -2: 8}[power],
                             ordinate_axis_units_lab=unit, orddenom_spec_data_type=13,
                             orddenom_axis_units_lab="N") for k in range(H.shape[1])]
    path = tmp_path / "beam.uff"
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # no divergence warning
        found = identify_uff([path]).modes
    assert found.frf.frf_type == frf_type and found.reciprocal
    f = np.array([m.frequency_hz for m in found.modal.modes])
    assert f.size == b.natural_hz.size, f
    np.testing.assert_allclose(f, b.natural_hz, rtol=1e-4)
    np.testing.assert_allclose([m.damping_ratio for m in found.modal.modes], b.damping_ratio,
                               rtol=0.05)


def test_cli_errors_name_the_missing_option(binary_file, tmp_path, capsys):
    log = tmp_path / "a.mcap"
    log.write_bytes(b"")
    assert main(["identify", str(log)]) == 2
    assert "--setup is required for test logs" in capsys.readouterr().err
    assert main(["identify", str(binary_file), "--model", "m.toml"]) == 2
    assert "--model needs --setup" in capsys.readouterr().err
    assert main(["identify", str(binary_file), str(log)]) == 2
    assert "cannot mix test logs with universal files" in capsys.readouterr().err


def test_a_model_in_the_wrong_units_is_questioned_for_universal_files(tmp_path):
    """The hopper's FRFs identified against its model with every stiffness in kN/m (the
    modes 31.6 x too low, paired by shape all the same): a warning says so."""
    from hopperid.exchange.results import write_results_uff
    from hopperid.model import get_parameter, parameter_names, set_parameters

    f = np.arange(2.0, 45.0, 1 / 16)
    setup, model, _, H, noisy = _hopper_frfs(f)
    doc = {"pipeline": {"name": "units"}, "modes": [], "frfs": [_frf_entry("0", setup)]}
    path = write_results_uff(doc, {"frf.0.frequency_hz": f, "frf.0.H": noisy}, setup.path,
                             None, tmp_path)
    stiff = [n for n in parameter_names(model) if n.split(".")[-1].startswith("c")]
    kn = set_parameters(model, {n: get_parameter(model, n) / 1000 for n in stiff})
    with pytest.warns(UserWarning, match=r"the identified modes are 3\d(\.\d)? x the "
                                         r"frequencies of the model modes") as caught:
        found = identify_uff([path], band_hz=(3.0, 42.0), setup=setup, model=kn)
    # the model's level is off with its modes (5.6 x the files', "lbf labelled N?"): the
    # files' units are not questioned by it
    assert not findings_of(caught, FORCE_SCALE)
    assert found.level_check.reason.startswith("the model's modes are far from the identified")
