"""Damped eigenvectors are paired with undamped modes by mass-weighted participation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hopperid.model import assemble, modal_analysis, read_model
from hopperid.model.modes import generalized_eigh, participation

MODEL = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"


@pytest.fixture(scope="module")
def hopper():
    return assemble(read_model(MODEL))


def test_undamped_modes_participate_only_in_themselves(hopper):
    """Mass-orthogonality: phi_r^T M phi_s = delta_rs, so the shares are the identity,
    although the shapes are not orthogonal in the plain dot product (M is not diagonal)."""
    _, phi = generalized_eigh(hopper.C, hopper.M)
    np.testing.assert_allclose(participation(phi, hopper.M, phi), np.eye(phi.shape[1]), atol=1e-9)
    plain = np.abs(phi.T @ phi) / np.outer(np.linalg.norm(phi, axis=0), np.linalg.norm(phi, axis=0))
    assert np.max(plain - np.diag(np.diag(plain))) > 0.05


def test_shares_of_any_vector_sum_to_one(hopper):
    _, phi = generalized_eigh(hopper.C, hopper.M)
    psi = np.random.default_rng(3).normal(size=(phi.shape[0], 5)) * (1 + 1j)
    np.testing.assert_allclose(participation(phi, hopper.M, psi).sum(axis=0), 1.0, rtol=1e-12)


@pytest.mark.parametrize("alpha, beta", [(0.5, 2e-4), (4.0, 2e-3)])
def test_proportional_damping_pairs_every_mode_with_its_closed_form(hopper, alpha, beta):
    """B = alpha M + beta C: each mode keeps its undamped shape, with
    zeta_r = alpha / (2 w_r) + beta w_r / 2 and |lambda_r| = w_r (closed form)."""
    lm = dataclasses.replace(hopper, B=alpha * hopper.M + beta * hopper.C)
    modes = modal_analysis(lm)
    w = 2 * np.pi * modes.undamped_frequency_hz
    np.testing.assert_allclose(modes.frequency_hz, modes.undamped_frequency_hz, rtol=1e-9)
    np.testing.assert_allclose(modes.damping_ratio, alpha / (2 * w) + beta * w / 2, rtol=1e-9)
    shapes = modes.complex_shapes
    np.testing.assert_allclose(np.abs(np.sum(shapes.conj() * modes.shapes, axis=0)), 1.0, rtol=1e-9)
