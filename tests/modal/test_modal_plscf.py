"""pLSCF + refinement + LSFD on a known 7-DOF system (truth: its quadratic eigenproblem)."""

import numpy as np
import pytest

from hopperid.errors import IdentificationError
from hopperid.modal import Bootstrap, identify_plscf, lsfd, mac, plscf_diagram, select_poles
from modal_synthetic import (XZ_MODES, Y_MODES, make_frf, true_damping_ratio,
                             true_frequency_hz)

BAND = (3.0, 42.0)


def _match(result, data, modes):
    """Identified (f, zeta) per true mode index, asserting one match each."""
    f_true, z_true = true_frequency_hz(data), true_damping_ratio(data)
    out = {}
    for k in modes:
        near = [m for m in result.modes if abs(m.frequency_hz / f_true[k] - 1) < 0.02]
        assert len(near) == 1, f"mode {k} at {f_true[k]:.3f} Hz: {len(near)} matches"
        out[k] = (near[0], f_true[k], z_true[k])
    return out


@pytest.fixture(scope="module")
def result_two(two_refs):
    return identify_plscf(two_refs.frequency_hz, two_refs.H, band_hz=BAND,
                          variance=two_refs.variance)


def test_all_seven_modes_within_strong_mode_tolerance(result_two, two_refs):
    matched = _match(result_two, two_refs, range(7))
    assert len(result_two.modes) == 7
    for mode, f0, z0 in matched.values():
        assert abs(mode.frequency_hz / f0 - 1) < 5e-4
        assert abs(mode.damping_ratio / z0 - 1) < 0.02
        assert mode.method == "plscf+ml"


def test_shapes_mac_with_true_complex_shapes(result_two, two_refs):
    matched = _match(result_two, two_refs, range(7))
    for k, (mode, _, _) in matched.items():
        assert mac(mode.shape, two_refs.shapes[:, k])[0, 0] > 0.99


def test_single_weak_reference_finds_only_its_modes(electromagnet):
    """Modes 3, 4 are weak (heavily damped 3): 0.5 % / 10 %; the y modes are not excited."""
    d = electromagnet
    res = identify_plscf(d.frequency_hz, d.H, band_hz=BAND, variance=d.variance)
    matched = _match(res, d, XZ_MODES)
    assert len(res.modes) == len(XZ_MODES)  # no spurious mode, no y mode
    for k, (mode, f0, z0) in matched.items():
        tol = (5e-3, 0.10) if k in (3, 4) else (5e-4, 0.02)
        assert abs(mode.frequency_hz / f0 - 1) < tol[0], k
        assert abs(mode.damping_ratio / z0 - 1) < tol[1], k
    f_true = true_frequency_hz(d)
    for k in Y_MODES:
        assert all(abs(m.frequency_hz / f_true[k] - 1) > 0.02 for m in res.modes)
    assert res.rejected and all(c.reason for c in res.rejected)


def test_unexcited_mode_not_reported():
    """A mode with zero participation from both references (proportional damping)."""
    p = np.array([[1.0, 0.6], [0.5, 0.8], [0.0, 0.0], [0.5, 0.5], [0.6, 0.6],
                  [0.9, 0.9], [0.8, 1.0]])
    d = make_frf(participation=p, proportional=True, seed=3)
    res = identify_plscf(d.frequency_hz, d.H, band_hz=BAND, variance=d.variance)
    f_true = true_frequency_hz(d)
    assert all(abs(m.frequency_hz / f_true[2] - 1) > 0.01 for m in res.modes)
    assert len(res.modes) == 6


def test_plain_plscf_is_biased_on_the_weak_damped_mode_and_refinement_fixes_it(electromagnet):
    """Documents why the refinement exists: unrefined pLSCF misses or biases mode 3."""
    d = electromagnet
    plain = identify_plscf(d.frequency_hz, d.H, band_hz=BAND, variance=d.variance,
                           refine=False)
    z0 = true_damping_ratio(d)[3]
    f0 = true_frequency_hz(d)[3]
    near = [m for m in plain.modes if abs(m.frequency_hz / f0 - 1) < 0.02]
    assert not near or abs(near[0].damping_ratio / z0 - 1) > 0.02


def test_manual_override_returns_nearest_mode(two_refs):
    dg = plscf_diagram(two_refs.frequency_hz, two_refs.H, band_hz=BAND,
                       variance=two_refs.variance)
    sel = select_poles(dg, near_hz=[6.0, 34.5])
    f_true = true_frequency_hz(two_refs)
    assert sel.frequency_hz.size == 2
    assert abs(sel.frequency_hz[0] / f_true[0] - 1) < 0.005
    assert abs(sel.frequency_hz[1] / f_true[6] - 1) < 0.01
    with pytest.raises(IdentificationError, match="near_hz=60"):
        select_poles(dg, near_hz=[60.0])


def test_diagram_flags_and_cluster_spread(two_refs, result_two):
    dg = result_two.diagram
    assert dg.method == "plscf"
    assert not dg.orders[0].stable.any()
    assert any(o.stable.any() for o in dg.orders)
    for m in result_two.modes:
        assert m.n_stable >= 3 and np.isfinite(m.frequency_std_hz)


def test_bootstrap_std_is_seeded_and_plausible(electromagnet):
    d = electromagnet
    kw = dict(band_hz=BAND, variance=d.variance, bootstrap=Bootstrap(replicates=4, seed=11))
    a = identify_plscf(d.frequency_hz, d.H, **kw)
    b = identify_plscf(d.frequency_hz, d.H, **kw)
    fa = [m.bootstrap_frequency_std_hz for m in a.modes]
    assert fa == [m.bootstrap_frequency_std_hz for m in b.modes]
    for m in a.modes:  # noise-driven spread: positive and well below 1 % of f
        assert 0 < m.bootstrap_frequency_std_hz < 0.01 * m.frequency_hz


def test_lsfd_reconstructs_exact_frf(two_refs):
    res = lsfd(two_refs.frequency_hz, two_refs.H_exact, two_refs.poles_rad_s, band_hz=BAND)
    mask = (two_refs.frequency_hz >= BAND[0]) & (two_refs.frequency_hz <= BAND[1])
    H = two_refs.H_exact[:, :, mask]
    err = np.linalg.norm(res.reconstructed - H) / np.linalg.norm(H)
    assert err < 1e-3


def test_bad_input_is_named():
    with pytest.raises(IdentificationError, match="identify_plscf: H must be"):
        identify_plscf(np.arange(10.0), np.zeros((3, 10)), band_hz=(1, 5))
    with pytest.raises(IdentificationError, match="band_hz"):
        identify_plscf(np.arange(10.0), np.ones((2, 1, 10)), band_hz=(8, 2))
