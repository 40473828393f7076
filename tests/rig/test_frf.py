"""The rig's FRFs agree with the true model's analytic specific-force FRFs."""

import warnings

import numpy as np
import pytest

from hopperid.frf.estimators import estimate_frf_random
from hopperid.frf.sweep import estimate_frf_sweep
from hopperid.rig import RigOptions, simulate_test, with_ideal
from tests.rig.conftest import TRUE, accelerometers, true_accelerometer_frf

RATE = 250.0
MAGNET = np.eye(7)[:, [6]]  # the setup's magnet: a force on x2


def _compare(model, setup, rec, est, band=(3.0, 40.0)):
    """Relative errors and phase errors where the true FRF is not near zero."""
    f = est.frequency_hz
    true = true_accelerometer_frf(model, setup, TRUE, f, MAGNET)[:, 0]
    h = est.H[:, 0]
    in_band = (f >= band[0]) & (f <= band[1])
    peak = np.max(np.abs(true[:, in_band]), axis=1, keepdims=True)
    use = in_band[None] & (peak > 1e-6) & (np.abs(true) > 0.05 * peak)
    return h, true, use


@pytest.fixture(scope="module")
def ideal_chirp(model, setup):
    """One noiseless 60 s chirp (seed 2), shared by the tests that read it."""
    return simulate_test(model, setup, "chirp", duration_s=60, rate_hz=RATE, seed=2, true_parameters=TRUE,
                         options=with_ideal())


def test_noiseless_chirp_frf_equals_the_model_frf(model, setup, ideal_chirp):
    rec, _ = ideal_chirp
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = estimate_frf_sweep(rec.streams[-1].values, accelerometers(rec), RATE)
    h, true, use = _compare(model, setup, rec, est)
    assert use.sum() > 5000
    assert np.max(np.abs(h[use] / true[use] - 1)) < 1e-4
    assert np.max(np.abs(np.angle(h[use] / true[use]))) < np.deg2rad(0.01)


def test_noiseless_random_frf_equals_the_model_frf_where_coherent(model, setup):
    rec, _ = simulate_test(model, setup, "random", duration_s=160, rate_hz=RATE, seed=2, true_parameters=TRUE,
                           options=with_ideal())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = estimate_frf_random(rec.streams[-1].values, accelerometers(rec), RATE, nperseg=int(20 * RATE))
    h, true, use = _compare(model, setup, rec, est)
    use &= est.coherence > 0.99
    assert use.sum() > 3000
    # what is left is the Hann window's leakage bias at the lightly damped peaks
    assert np.max(np.abs(h[use] / true[use] - 1)) < 0.02
    assert np.max(np.abs(np.angle(h[use] / true[use]))) < np.deg2rad(1.0)


@pytest.mark.slow   # the estimator's variance against a known system: tests/frf/test_estimators.py
def test_noisy_random_frf_errors_match_the_estimated_variance(model, setup):
    rec, _ = simulate_test(model, setup, "random", duration_s=160, rate_hz=RATE, seed=5, true_parameters=TRUE,
                           options=RigOptions())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = estimate_frf_random(rec.streams[-1].values, accelerometers(rec), RATE, nperseg=int(10 * RATE))
    h, true, use = _compare(model, setup, rec, est)
    z = np.abs(h[use] - true[use]) ** 2 / est.H_variance[:, 0][use]
    # |dH|^2 / var is about chi^2 with 2 dof over 2: mean 1, P(z > 9) = exp(-9) for pure noise
    assert 0.5 < np.mean(z) < 3.0
    assert np.mean(z < 9.0) > 0.95
    assert np.median(np.abs(h[use] / true[use] - 1)) > 1e-4  # the noise is there


def test_chirp_tail_is_quiet_and_long_enough(ideal_chirp):
    rec, truth = ideal_chirp
    sweep_s = truth.excitation["sweep_s"]
    force = rec.streams[-1]
    filter_s = truth.settings["anti_alias"]["delay_fast_samples"] / (4 * RATE)   # half the FIR
    after = force.time_s - force.time_s[0] > sweep_s + filter_s
    assert np.max(np.abs(force.values[0, after])) < 1e-10 * np.max(np.abs(force.values))
    assert truth.excitation["tail_s"] == pytest.approx(60 - sweep_s)
    assert truth.excitation["tail_s"] * min(2 * np.pi * f * z for f, z in zip(truth.frequency_hz, truth.damping_ratio)) \
        == pytest.approx(np.log(1e3), rel=2e-3)  # modes: undamped frequency x damping ratio
