"""Merging separate tests as references, the estimate_frf entry point, and FrfEstimate."""

import dataclasses

import numpy as np
import pytest

from hopperid.errors import IdentificationError, SignalError
from hopperid.frf import FrfEstimate, estimate_frf, estimate_frf_random, merge_references
from tests.frf.simulate import three_dof

FS = 500.0
N = int(200 * FS)


@pytest.fixture(scope="module")
def two_tests():
    """The two-input chain excited at one input per test (separate random runs)."""
    system = three_dof(n_inputs=2, alpha_1_s=2.0, beta_s=2e-3)
    estimates = []
    for reference, seed in ((0, 1), (1, 2)):
        rng = np.random.default_rng(seed)
        force = np.zeros((2, N))
        force[reference] = rng.standard_normal(N)
        y = system.simulate(force, FS)
        y = y + 0.02 * np.std(y, axis=1, keepdims=True) * rng.standard_normal(y.shape)
        estimates.append(
            estimate_frf_random(
                force[reference : reference + 1], y, FS, nperseg=8192, min_coherence=0.0
            )
        )
    return system, estimates


def test_merged_references_match_the_two_input_frf(two_tests):
    system, estimates = two_tests
    merged = merge_references(estimates)
    assert merged.H.shape == (3, 2, estimates[0].frequency_hz.size)
    band = (merged.frequency_hz > 2) & (merged.frequency_hz < 40)
    truth = system.frf_discrete(merged.frequency_hz, FS)
    ratio = np.mean(np.abs(merged.H - truth)[..., band] ** 2 / (2 * merged.H_variance[..., band]))
    assert 0.85 < ratio < 1.2
    np.testing.assert_array_equal(
        merged.coherence, np.minimum(estimates[0].coherence, estimates[1].coherence)
    )
    assert merged.settings["interpolated"] is False and len(merged.settings["references"]) == 2
    assert merged.estimator == "H1+H1"


def test_merge_refuses_different_grids_unless_told_to_interpolate(two_tests):
    system, estimates = two_tests
    rng = np.random.default_rng(3)
    force = rng.standard_normal((1, N))
    y = system.simulate(np.vstack([force, np.zeros_like(force)]), FS)
    coarse = estimate_frf_random(force, y, FS, nperseg=4096, min_coherence=0.0)
    with pytest.raises(
        IdentificationError, match="reference 1 has a different frequency grid .* pass frequency_hz"
    ):
        merge_references([estimates[1], coarse])
    grid = np.linspace(2.0, 40.0, 200)
    merged = merge_references([estimates[1], coarse], frequency_hz=grid)
    assert merged.settings["interpolated"] is True
    np.testing.assert_allclose(merged.frequency_hz, grid)
    with pytest.raises(IdentificationError, match="would extrapolate"):
        merge_references([coarse], frequency_hz=np.array([1.0, 300.0]))


def test_merge_refuses_different_exponential_windows(two_tests):
    _, estimates = two_tests
    windowed = dataclasses.replace(estimates[1], exponential_window_tau_s=0.5)
    with pytest.raises(IdentificationError, match="different exponential windows"):
        merge_references([estimates[0], windowed])


def test_estimate_frf_dispatches(two_tests):
    system, _ = two_tests
    rng = np.random.default_rng(4)
    x = rng.standard_normal((1, N))
    y = system.simulate(np.vstack([x, 0 * x]), FS)
    direct = estimate_frf_random(x, y, FS, nperseg=4096, min_coherence=0.0)
    dispatched = estimate_frf(x, y, FS, excitation="random", nperseg=4096, min_coherence=0.0)
    np.testing.assert_array_equal(dispatched.H, direct.H)
    assert dispatched.settings["excitation"] == "random"
    with pytest.raises(IdentificationError, match="excitation='sine' must be one of"):
        estimate_frf(x, y, FS, excitation="sine")
    with pytest.raises(TypeError, match="nperseg"):
        estimate_frf(x, y, FS, excitation="chirp", nperseg=10)


def test_frf_estimate_is_frozen_and_checks_shapes(two_tests):
    _, estimates = two_tests
    estimate = estimates[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        estimate.estimator = "H2"
    with pytest.raises(ValueError, match="read-only"):
        estimate.H[0, 0, 0] = 1.0
    with pytest.raises(TypeError):
        estimate.settings["nperseg"] = 1
    with pytest.raises(SignalError, match=r"H must be \[output, input, frequency\] with 3 lines"):
        FrfEstimate(
            np.arange(3.0),
            np.zeros((2, 1, 4)),
            np.zeros((2, 3)),
            1,
            np.zeros((2, 1, 4)),
            "H1",
            "hann",
        )
    assert estimate.exponential_window_tau_s is None
