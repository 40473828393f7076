"""Updating from identified modes alone (issue 25): the true rig's modes are recovered.

Oracle: the modes of the model with known "true" parameters (exact, with assumed standard
deviations); the fit starts from the model file and must land on the true parameters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hopperid.errors import UpdateError
from hopperid.model import assemble, modal_analysis, read_model, set_parameters
from hopperid.updating.free import free_parameters
from hopperid.updating.modal_fit import MASS_SCALE, ModalTargets, fit_modes

MODEL = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"
TRUE = {"support.c_x": 33000.0, "support.c_z": 84000.0, "rod.c": 4800.0, "support.b_z": 50.0}


def _targets(model, rows=slice(None)) -> ModalTargets:
    modes = modal_analysis(assemble(set_parameters(model, TRUE)))
    shapes = modes.shapes.copy()
    shapes[rows] = np.nan if rows != slice(None) else shapes[rows]
    return ModalTargets(modes.frequency_hz, 1e-3 * modes.frequency_hz, modes.damping_ratio,
                        0.1 * modes.damping_ratio, shapes)


def test_true_parameters_recovered_from_exact_modes():
    model = read_model(MODEL)
    fit = fit_modes(model, free_parameters(model, list(TRUE)), _targets(model))
    assert fit.converged and fit.determined.all()
    np.testing.assert_allclose(fit.values, list(TRUE.values()), rtol=1e-4)
    assert fit.mac_after.min() > 0.9999
    assert fit.undetermined == (MASS_SCALE,)
    assert np.all(fit.std > 0) and np.all(np.isfinite(fit.std))


def test_a_parameter_the_modes_do_not_see_is_undetermined():
    """The hopper's stiffnesses alone never see the rod's damping coefficient when every
    damping ratio is left out of the fit (NaN std)."""
    model = read_model(MODEL)
    t = _targets(model)
    t = ModalTargets(t.frequency_hz, t.frequency_std_hz, t.damping_ratio,
                     np.full_like(t.damping_ratio, np.nan), t.shapes)
    fit = fit_modes(model, free_parameters(model, ["support.c_z", "rod.b"]), t)
    assert list(fit.determined) == [True, False]
    assert any(u.startswith("rod.b: not determined") for u in fit.undetermined)


def test_bad_targets_are_refused():
    model = read_model(MODEL)
    t = _targets(model)
    with pytest.raises(UpdateError, match="std > 0"):
        fit_modes(model, free_parameters(model, ["rod.c"]),
                  ModalTargets(t.frequency_hz, 0 * t.frequency_hz, t.damping_ratio,
                               t.damping_ratio_std, t.shapes))
