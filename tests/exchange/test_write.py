"""What hopperid writes, pyuff and hopperid read back with the same values; results.uff."""

from pathlib import Path

import numpy as np
import pyuff
import pytest

from hopperid.exchange.functions import frf_set
from hopperid.exchange.read import Dof, read_uff
from hopperid.exchange.write import (frf_datasets, mode_datasets, nodes_dataset,
                                     trace_dataset, units_dataset, write_uff)
from hopperid.ingest import load_setup
from hopperid.model import assemble, build_basis, modal_analysis, read_model
from hopperid.pipeline.results import TestResult
from hopperid.exchange.results import (BOX_NODES, ROD_NODES, geometry, node_shapes,
                                           results_datasets, write_results_uff)

DATA = Path(__file__).resolve().parents[2] / "data"
RESPONSES = [Dof(1, 3), Dof(2, -1), Dof(5, 2)]
REFERENCES = [Dof(301, 1), Dof(302, 3)]


def _frfs(n_f=64, uneven=False):
    rng = np.random.default_rng(4)
    f = np.geomspace(1.0, 80.0, n_f) if uneven else np.arange(n_f) * 0.25
    H = rng.standard_normal((3, 2, n_f)) + 1j * rng.standard_normal((3, 2, n_f))
    return f, H * 10.0 ** rng.uniform(-6, 3, (3, 2, 1))


def _read_with_pyuff(path):
    sets = pyuff.UFF(str(path)).read_sets()
    return sets if isinstance(sets, list) else [sets]


@pytest.mark.parametrize("binary", [True, False])
def test_frfs_round_trip_through_pyuff_and_hopperid(tmp_path, binary):
    f, H = _frfs()
    path = write_uff(tmp_path / "frf.uff", [units_dataset(),
                                            *frf_datasets(f, H, RESPONSES, REFERENCES, binary=binary)])
    sets = [d for d in _read_with_pyuff(path) if d["type"] == 58]
    assert len(sets) == 6
    rtol = 0 if binary else 1e-11                   # 58b doubles; ASCII 4E20.12
    for d in sets:
        o = RESPONSES.index(Dof(d["rsp_node"], d["rsp_dir"]))
        i = REFERENCES.index(Dof(d["ref_node"], d["ref_dir"]))
        np.testing.assert_allclose(d["data"], H[o, i], rtol=rtol, atol=0)
        np.testing.assert_allclose(d["x"], f, rtol=1e-12)
        assert (d["ordinate_spec_data_type"], d["orddenom_spec_data_type"]) == (12, 13)
    back = frf_set(read_uff(path).functions)
    order = [RESPONSES.index(r) for r in back.responses]
    np.testing.assert_allclose(back.estimate.H, H[order][:, [REFERENCES.index(r) for r in back.references]],
                               rtol=rtol)
    assert back.unit == "m/(N s^2)"


def test_uneven_frequencies_round_trip_to_the_formats_precision(tmp_path):
    f, H = _frfs(uneven=True)
    path = write_uff(tmp_path / "u.uff", frf_datasets(f, H, RESPONSES, REFERENCES, binary=False))
    fn = read_uff(path).functions[0]
    np.testing.assert_allclose(fn.abscissa, f, rtol=5e-6)      # abscissa E13.5
    np.testing.assert_allclose(fn.values, H[0, 0], rtol=1e-11)


def test_modes_nodes_and_trace_lines_round_trip(tmp_path):
    rng = np.random.default_rng(2)
    shapes = rng.standard_normal((4, 3, 2))
    xyz = rng.uniform(-1, 1, (4, 3))
    sets = [units_dataset(), nodes_dataset([1, 2, 3, 7], xyz), trace_dataset(1, "frame", [1, 2, 0, 3, 7]),
            *mode_datasets([10.5, 31.25], [0.01, 0.2], [1, 2, 3, 7], shapes)]
    path = write_uff(tmp_path / "m.uff", sets)
    raw = _read_with_pyuff(path)
    assert [d["type"] for d in raw] == [164, 15, 82, 55, 55]
    np.testing.assert_allclose(raw[3]["r2"], shapes[:, 1, 0], rtol=1e-5)   # 55: E13.5
    back = read_uff(path)
    np.testing.assert_array_equal(back.node_nums, [1, 2, 3, 7])
    np.testing.assert_allclose(back.node_xyz_m, xyz, rtol=1e-5, atol=1e-9)
    assert back.trace_lines[0][0] == "frame" and list(back.trace_lines[0][1]) == [1, 2, 0, 3, 7]
    assert [(m.frequency_hz, m.damping_ratio) for m in back.modes] == [(10.5, 0.01), (31.25, 0.2)]
    np.testing.assert_allclose(back.modes[1].shape.real, shapes[:, :, 1], rtol=1e-5, atol=1e-9)


@pytest.fixture(scope="module")
def hopper():
    setup = load_setup(DATA / "setup.toml")
    model = read_model(setup.model)
    return setup, model, build_basis(model)


def test_results_uff_has_the_box_the_rod_frfs_and_modes(hopper, tmp_path):
    setup, model, basis = hopper
    modes = modal_analysis(assemble(model, basis))
    coords = basis.chain.coordinates
    doc_modes = [{"frequency_hz": float(modes.frequency_hz[k]), "damping_ratio": 0.02,
                  "shape": dict(zip(coords, map(float, modes.shapes[:, k])))} for k in range(2)]
    channels = ["s1.x", "s1.y", "s5.x", "s5.z"]
    f = np.linspace(2, 45, 50)
    H = np.ones((4, 1, 50), complex)
    result = TestResult(document={"pipeline": {"name": "t"}, "modes": doc_modes,
                                  "model_modes": {"before": doc_modes, "after": None},
                                  "frfs": [{"key": "0", "channels": channels, "inputs": ["magnet"]}]},
                        arrays={"frf.0.frequency_hz": f, "frf.0.H": H, "frf.0.model_initial": 2 * H})
    path = write_results_uff(result.document, result.arrays, setup.path, None, tmp_path)
    back = read_uff(path)
    assert set(BOX_NODES) | set(ROD_NODES) <= set(back.node_nums)
    assert [name for name, _ in back.trace_lines] == ["hopper box", "rod"]
    assert len(back.functions) == 8 and len(back.modes) == 4
    # s5's x axis points along the hopper's z, its z axis along -x (data/setup.toml)
    assert {fn.response for fn in back.functions} == {Dof(1, 1), Dof(1, 2), Dof(5, 3), Dof(5, -1)}
    assert {fn.reference for fn in back.functions} == {Dof(301, 1)}
    # mode shapes at the nodes are the rigid-body motion of the model coordinates
    nums, xyz, on = geometry(setup, model)
    expect = node_shapes(modes.shapes[:, :2], basis.chain, xyz, on)
    np.testing.assert_allclose(back.modes[0].shape.real, expect[:, :, 0], rtol=1e-4, atol=1e-6)
    assert back.modes[0].frequency_hz == pytest.approx(modes.frequency_hz[0], rel=1e-5)
    # the box corners of the hopper follow its sensors: s1 sits on a top corner
    assert np.any(np.all(np.isclose(back.node_xyz_m, setup.sensors[0].position_m), axis=1))
    # 151, 164, 15, two 82; 4 measured + 4 model FRFs; 2 identified + 2 model modes
    assert len(results_datasets(result.document, result.arrays, setup, model)) == 5 + 8 + 4


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
@pytest.mark.parametrize("binary", [True, False])
def test_write_uff_leaves_no_file_open_without_a_garbage_collection(tmp_path, binary):
    """pyuff leaves the handle it reopens after a 58b dataset's doubles open: it is closed
    by reference count when pyuff returns (write_uff calls no gc.collect), so with the
    collector off no descriptor is left and the renamed file is complete."""
    import gc
    import os

    f, H = _frfs()
    sets = [units_dataset(), *frf_datasets(f, H, RESPONSES, REFERENCES, binary=binary)]
    enabled = gc.isenabled()
    gc.disable()
    try:
        before = set(os.listdir("/proc/self/fd"))
        path = write_uff(tmp_path / "frf.uff", sets)
        left = set(os.listdir("/proc/self/fd")) - before
    finally:
        if enabled:
            gc.enable()
    assert not left, [os.path.realpath(f"/proc/self/fd/{fd}") for fd in left if
                      os.path.exists(f"/proc/self/fd/{fd}")]
    assert len([d for d in _read_with_pyuff(path) if d["type"] == 58]) == 6
