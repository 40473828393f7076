"""Reading pyuff-written universal files: values, DOFs, SI units, spacing, clear errors."""

import numpy as np
import pyuff
import pytest

from hopperid.errors import LogFormatError
from hopperid.exchange.functions import frf_set, time_histories
from hopperid.exchange.read import Dof, read_uff
from hopperid.exchange.units import parse_unit

G = 9.80665


def _write(path, sets):
    path.unlink(missing_ok=True)
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def _function(**kw):
    base = dict(binary=0, func_type=4, rsp_node=1, rsp_dir=3, ref_node=9, ref_dir=3,
                data=np.arange(1, 21) * (1 + 0.5j), x=np.arange(20) * 0.5, id1="f",
                rsp_ent_name="s", ref_ent_name="s", abscissa_spacing=1,
                abscissa_spec_data_type=18, ordinate_spec_data_type=12,
                orddenom_spec_data_type=13)
    base.update(kw)
    return pyuff.prepare_58(**base)


def test_ascii_in_g_and_binary_in_si_read_the_same_si_values(ascii_file, binary_file, system):
    a, b = frf_set(read_uff(ascii_file).functions), frf_set(read_uff(binary_file).functions)
    assert a.unit == b.unit == "m/(N s^2)" and a.frf_type == "accelerance"
    assert a.responses == tuple(Dof(int(n), 3) for n in system.response_nodes)
    assert a.references == (Dof(101, 3),)
    np.testing.assert_array_equal(b.estimate.H, system.H)          # 58b: double, exact
    # ASCII 4E20.12 (12 digits) after g -> m/s^2
    np.testing.assert_allclose(a.estimate.H, system.H, rtol=1e-10, atol=1e-12 * abs(system.H).max())
    np.testing.assert_allclose(a.estimate.frequency_hz, system.frequency_hz)


@pytest.mark.parametrize("label, factor, si", [
    ("g", G, "m/s^2"), ("mm/s^2", 1e-3, "m/s^2"), ("in/s", 0.0254, "m/s"), ("mm", 1e-3, "m"),
    ("lbf", 4.4482216152605, "N"), ("g/N", G, "m/(N s^2)"), ("in/lbf", 0.0254 / 4.4482216152605, "m/N"),
    ("(1/N)*(m/s²)", 1.0, "m/(N s^2)"), ("m/s2/N", 1.0, "m/(N s^2)")])
def test_unit_labels_to_si(label, factor, si):
    unit = parse_unit(label)
    assert unit.factor == pytest.approx(factor, rel=1e-12) and unit.si_name == si


def test_unit_labels_and_dataset_164_convert_to_si(tmp_path):
    lbf, inch = 4.4482216152605, 0.0254
    labelled = _function(ordinate_axis_units_lab="g", orddenom_axis_units_lab="lbf")
    bare = _function(rsp_node=2, ordinate_axis_units_lab="NONE", orddenom_axis_units_lab="NONE")
    units = pyuff.prepare_164(units_code=8, units_description="IN", temp_mode=1,
                              length=1 / inch, force=1 / lbf, temp=1.0, temp_offset=459.67)
    fns = read_uff(_write(tmp_path / "u.uff", [units, labelled, bare])).functions
    raw = np.arange(1, 21) * (1 + 0.5j)
    np.testing.assert_allclose(fns[0].values, raw * G / lbf, rtol=1e-12)   # label wins
    np.testing.assert_allclose(fns[1].values, raw * inch / lbf, rtol=1e-12)  # 164: in/s^2 / lbf
    assert fns[1].unit == "m/(N s^2)" and "164" in fns[1].unit_source


def test_uneven_abscissa_coherence_and_time_histories(tmp_path):
    x = np.geomspace(1.0, 100.0, 20)
    frf = _function(x=x, abscissa_spacing=0, ordinate_axis_units_lab="m/s^2",
                    orddenom_axis_units_lab="N")
    coh = _function(func_type=6, x=x, abscissa_spacing=0, data=np.linspace(0.5, 1, 20),
                    ordinate_spec_data_type=0)
    t = np.arange(50) * 1e-3
    times = [_function(func_type=1, rsp_node=n, ref_node=0, ref_dir=0, data=np.sin(t * n), x=t,
                       abscissa_spec_data_type=17, ordinate_axis_units_lab="mm/s^2",
                       orddenom_spec_data_type=0) for n in (1, 2)]
    fns = read_uff(_write(tmp_path / "m.uff", [frf, coh, *times])).functions
    assert [f.kind for f in fns] == ["frf", "coherence", "time", "time"]
    s = frf_set(fns)
    np.testing.assert_allclose(s.estimate.frequency_hz, x, rtol=1e-5)   # E13.5 abscissa
    np.testing.assert_allclose(s.estimate.coherence[0], np.linspace(0.5, 1, 20), rtol=1e-5)
    th = time_histories(fns)
    assert th.values.shape == (2, 50) and th.units == ("m/s^2", "m/s^2")
    np.testing.assert_allclose(th.values[1], 1e-3 * np.sin(2 * t), rtol=1e-10, atol=1e-15)


def test_roving_sets_merge_over_files_and_holes_are_named(tmp_path):
    one = _write(tmp_path / "a.uff", [_function(rsp_node=1), _function(rsp_node=2)])
    two = _write(tmp_path / "b.uff", [_function(rsp_node=3)])
    merged = frf_set([*read_uff(one).functions, *read_uff(two).functions])
    assert merged.estimate.H.shape == (3, 1, 20)
    hole = _write(tmp_path / "c.uff", [_function(rsp_node=1, ref_node=8), _function(rsp_node=2)])
    with pytest.raises(LogFormatError, match="2 of 4 response/reference pairs .* missing"):
        frf_set(read_uff(hole).functions)


@pytest.mark.parametrize("change, message", [
    (dict(func_type=0), r"dataset 1 \(58\): function type 0 not taken"),
    (dict(ordinate_axis_units_lab="furlong"), r"dataset 1 \(58\): ordinate unit: unknown unit"),
    (dict(ordinate_axis_units_lab="N"), r"dataset 1 \(58\): ordinate unit 'N' is not a unit of acceleration"),
])
def test_functions_or_units_not_taken_name_the_dataset(tmp_path, change, message):
    path = _write(tmp_path / "bad.uff", [_function(), _function(rsp_node=2, **change)])
    with pytest.raises(LogFormatError, match=message):
        read_uff(path)


def test_truncated_dataset_is_an_error_and_unused_types_are_skipped(tmp_path):
    path = _write(tmp_path / "t.uff", [_function()])
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.split()[:2] == ["6", "20"])
    lines[k] = lines[k].replace("        20", "        40", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogFormatError, match="dataset 0 .*announces 40 points, the dataset holds 20"):
        read_uff(path)
    # issue 25: a dataset of a type hopperid does not use is skipped with a note, not refused
    text = tmp_path / "x.uff"
    text.write_text("    -1\n  2414\nsomething\n    -1\n")
    with pytest.warns(UserWarning, match=r"skipped 1 dataset\(s\) .*: 0 \(type 2414\)"):
        skipped = read_uff(text)
    assert skipped.functions == () and skipped.skipped == {2414: 1}
    assert "type 2414" in skipped.notes[0]


def test_auto_and_cross_spectra_assemble_by_dof(tmp_path):
    """Auto (2) and cross (3) spectra by response/reference DOF; a PSD (9) in g^2/Hz is
    converted by g^2 to (m/s^2)^2/Hz = m^2 s^-3."""
    x = np.arange(20) * 0.5
    auto = _function(func_type=2, rsp_node=1, ref_node=1, data=np.linspace(1, 2, 20) + 0j,
                     ordinate_axis_units_lab="m/s^2", orddenom_spec_data_type=0)
    cross = _function(func_type=3, rsp_node=2, ref_node=1, data=np.linspace(1, 2, 20) * 1j,
                      ordinate_axis_units_lab="m/s^2", orddenom_spec_data_type=0)
    psd = _function(func_type=9, rsp_node=3, ref_node=0, ref_dir=0, data=np.ones(20) + 0j,
                    ordinate_spec_data_type=0, ordinate_axis_units_lab="g^2/Hz",
                    orddenom_spec_data_type=0)
    fns = read_uff(_write(tmp_path / "s.uff", [auto, cross, psd])).functions
    assert [f.kind for f in fns] == ["auto_spectrum", "cross_spectrum", "psd"]
    np.testing.assert_allclose(fns[2].values, G**2, rtol=1e-12)
    assert fns[2].unit == "m^2 s^-3"
    from hopperid.exchange.functions import spectra_set

    s = spectra_set(fns[:2])
    assert s.S.shape == (2, 1, 20) and s.responses == (Dof(1, 3), Dof(2, 3))
    np.testing.assert_allclose(s.S[1, 0], np.linspace(1, 2, 20) * 1j, rtol=1e-10)
    np.testing.assert_allclose(s.frequency_hz, x)
