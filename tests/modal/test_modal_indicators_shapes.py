"""MAC, MPC, MPD, pairing, and shape mapping: analytic invariants."""

import numpy as np
import pytest

from hopperid.errors import IdentificationError
from hopperid.modal import mac, mpc, mpd, pair_modes, shapes_to_coordinates
from hopperid.modal.shapes import normalise_shape, shape_from_residue


def test_mac_invariants():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((6, 3))
    M = mac(a, a * (2 - 3j))
    np.testing.assert_allclose(np.diag(M), 1.0)
    q, _ = np.linalg.qr(a)
    np.testing.assert_allclose(mac(q, q), np.eye(3), atol=1e-12)


def test_mpc_mpd_real_and_complex():
    real = np.array([1.0, -2.0, 0.5]) * np.exp(0.7j)
    assert mpc(real) == pytest.approx(1.0)
    assert mpd(real) == pytest.approx(0.0, abs=1e-6)
    quad = np.array([1.0, 1j])  # two components 90 deg apart, equal size
    assert mpc(quad) == pytest.approx(0.0, abs=1e-12)
    assert mpd(quad) == pytest.approx(45.0)


def test_pairing_reports_not_observed():
    ref = np.eye(4)
    ident = ref[:, [2, 0]] + 0.01
    p = pair_modes(ident, ref)
    assert dict(zip(p.identified, p.reference)) == {0: 2, 1: 0}
    assert list(p.not_observed) == [1, 3]


def test_normalise_and_rank_one_split():
    psi = np.array([0.2, -1.0, 0.5j])
    L = np.array([2.0 - 1j, 0.5])
    shape, part = shape_from_residue(np.outer(psi, L))
    np.testing.assert_allclose(np.outer(shape, part), np.outer(psi, L), atol=1e-12)
    assert np.linalg.norm(shape) == pytest.approx(1.0)
    top = shape[np.argmax(np.abs(shape))]
    assert top.imag == pytest.approx(0.0) and top.real > 0
    assert normalise_shape(np.zeros(3))[0].tolist() == [0, 0, 0]


def test_one_shape_normalisation_for_model_and_identified_shapes():
    """The identified shapes are normalised by the model's ``shape_scale`` (division by
    ``||s|| s_max / |s_max|``); before issue 26 they were multiplied by
    ``conj(s_max) / |s_max| / ||s||``, so the bundled run's identified shapes and MACs
    changed in their last digit (relative 1e-16, within round-off), nothing else."""
    from hopperid.model.modes import normalise_shapes

    rng = np.random.default_rng(3)
    shapes = rng.standard_normal((5, 3)) + 1j * rng.standard_normal((5, 3))
    columns = np.column_stack([normalise_shape(s)[0] for s in shapes.T])
    np.testing.assert_array_equal(columns, normalise_shapes(shapes))
    big = shapes[np.argmax(np.abs(shapes), axis=0), [0, 1, 2]]
    former = shapes * (np.conj(big) / np.abs(big) / np.linalg.norm(shapes, axis=0))
    np.testing.assert_allclose(columns, former, rtol=0, atol=1e-15)
    shape, factor = normalise_shape(shapes[:, 0])
    np.testing.assert_allclose(factor * shapes[:, 0], shape, rtol=0, atol=1e-15)


def test_shapes_to_coordinates_round_trip_and_rank_error():
    rng = np.random.default_rng(2)
    names = ["x1", "y1", "z1", "theta_x1", "theta_y1", "theta_z1", "x2"]
    T = rng.standard_normal((9, 7))
    q = rng.standard_normal((3, 2)) + 1j * rng.standard_normal((3, 2))
    asked = ["x1", "z1", "theta_y1"]
    cols = [names.index(c) for c in asked]
    np.testing.assert_allclose(shapes_to_coordinates(T[:, cols] @ q, T, asked, names), q)
    T_bad = T.copy()
    T_bad[:, 6] = T_bad[:, 0]  # the rod slide reads exactly like the hopper x
    with pytest.raises(IdentificationError, match=r"too few sensors.*\['x1', 'x2'\]"):
        shapes_to_coordinates(np.zeros((9, 1)), T_bad, ["x1", "z1", "x2"], names)
    with pytest.raises(IdentificationError, match="unknown coordinates"):
        shapes_to_coordinates(np.zeros((9, 1)), T, ["w9"], names)
