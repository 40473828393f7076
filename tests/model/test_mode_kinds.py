"""Overdamped and rigid-body modes are legal: reported as such, against closed form."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hopperid.model import assemble, modal_analysis, read_model, resonance_margins, set_parameters
from tests.model.helpers import sdof

M, K = 2.0, 8.0e3
OMEGA = np.sqrt(K / M)


@pytest.mark.parametrize("zeta", [0.2, 1.5, 4.0])
def test_sdof_under_and_over_damped(zeta):
    modes = modal_analysis(assemble(sdof(M, K, 2 * zeta * np.sqrt(K * M))))
    assert modes.kind == ("under-damped" if zeta < 1 else "overdamped",)
    np.testing.assert_allclose(modes.frequency_hz, OMEGA / (2 * np.pi), rtol=1e-9)
    np.testing.assert_allclose(modes.damping_ratio, zeta, rtol=1e-9)
    if zeta > 1:       # the slower real pole: -omega (zeta - sqrt(zeta^2 - 1))
        slow = -OMEGA * (zeta - np.sqrt(zeta**2 - 1))
        np.testing.assert_allclose(modes.poles, slow, rtol=1e-9)
        [margin] = resonance_margins(modes.frequency_hz, modes.damping_ratio)
        assert margin.clear and "overdamped" in margin.statement


def test_sdof_without_stiffness_is_a_rigid_body_mode():
    modes = modal_analysis(assemble(sdof(M, 0.0, 12.0)))
    assert modes.kind == ("rigid-body",) and modes.frequency_hz[0] == 0.0
    assert np.isnan(modes.damping_ratio[0])
    [margin] = resonance_margins(modes.frequency_hz, modes.damping_ratio)
    assert margin.clear and "rigid-body" in margin.statement


def test_hopper_with_free_supports_has_six_rigid_body_modes():
    """No support stiffness: the hopper floats (6 rigid-body modes); the rod mode remains."""
    model = read_model(Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml")
    free = set_parameters(model, {"support.c_x": 0.0, "support.c_y": 0.0, "support.c_z": 0.0})
    modes = modal_analysis(assemble(free))
    assert modes.kind == ("rigid-body",) * 6 + ("under-damped",)
