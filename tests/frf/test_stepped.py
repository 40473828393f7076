"""Stepped sine: |H| and phase at the steps of a known three-DOF system, step detection,
and what is recorded of settling and fitting."""

import numpy as np
import pytest

from hopperid.errors import IdentificationError
from hopperid.frf import StepSchedule, detect_steps, estimate_frf_stepped_sine
from hopperid.frf.stepped import harmonic_fit
from tests.frf.simulate import three_dof

FS = 1000.0
STEPS_HZ = np.array([5.0, 7.4, 10.0, 12.5, 15.0, 18.0, 21.3, 30.0])
DWELL_S = 6.0


@pytest.fixture(scope="module")
def stepped_test():
    rng = np.random.default_rng(21)
    system = three_dof(alpha_1_s=2.0, beta_s=2e-3)  # damping ratios 7-14 %
    n = int(DWELL_S * FS)
    t = np.arange(n) / FS
    x = np.concatenate([2.0 * np.sin(2 * np.pi * f * t + 0.3) for f in STEPS_HZ])[np.newaxis]
    y = system.simulate(x, FS)
    sigma = 0.01 * np.std(y, axis=1, keepdims=True)
    schedule = StepSchedule(
        STEPS_HZ, np.arange(STEPS_HZ.size) * n, np.arange(1, STEPS_HZ.size + 1) * n
    )
    return system, x, y + sigma * rng.standard_normal(y.shape), schedule, y


def test_harmonic_fit_recovers_amplitude_and_phase():
    t = np.arange(5000) / FS
    signal = 3.0 * np.cos(2 * np.pi * 12.0 * t - 0.7) + 0.4
    fit = harmonic_fit(signal[np.newaxis], FS, 12.0)
    assert fit.amplitude[0] == pytest.approx(3.0 * np.exp(-0.7j), abs=1e-12)
    assert fit.residual_variance[0] == pytest.approx(0.0, abs=1e-20)


def test_stepped_sine_recovers_magnitude_and_phase(stepped_test):
    system, x, y, schedule, _ = stepped_test
    estimate = estimate_frf_stepped_sine(x, y, FS, schedule=schedule, settle_s=3.0)
    truth = system.frf_discrete(STEPS_HZ, FS)
    np.testing.assert_allclose(estimate.frequency_hz, STEPS_HZ)
    np.testing.assert_allclose(np.abs(estimate.H), np.abs(truth), rtol=1e-2)
    np.testing.assert_allclose(np.angle(estimate.H / truth), 0.0, atol=3e-2)
    # each value within 4 standard deviations of its own variance (P ~ exp(-16) each)
    assert np.all(np.abs(estimate.H - truth) < 4 * np.sqrt(2 * estimate.H_variance))
    ratio = np.mean(np.abs(estimate.H - truth) ** 2) / np.mean(2 * estimate.H_variance)
    assert 0.5 < ratio < 2.0  # 24 complex values: a loose check of the variance's scale
    first = estimate.settings["steps"][0]
    assert first["settling_samples"] == 3000 and first["fitted_cycles"] == 15
    assert estimate.n_averages == min(s["fitted_cycles"] for s in estimate.settings["steps"])
    assert estimate.settings["schedule"] == "given"


def test_noise_free_steps_are_exact(stepped_test):
    system, x, _, schedule, y_clean = stepped_test
    estimate = estimate_frf_stepped_sine(x, y_clean, FS, schedule=schedule, settle_s=3.0)
    truth = system.frf_discrete(STEPS_HZ, FS)
    # left: the step transients, exp(-zeta omega 3 s) < 1e-4 of the first mode's
    np.testing.assert_allclose(estimate.H, truth, rtol=2e-4)
    np.testing.assert_allclose(estimate.coherence, 1.0, atol=1e-6)


def test_too_short_settling_biases_the_estimate(stepped_test):
    system, x, y, schedule, _ = stepped_test
    short = estimate_frf_stepped_sine(x, y, FS, schedule=schedule, settle_cycles=1.0)
    truth = system.frf_discrete(STEPS_HZ, FS)
    assert np.max(np.abs(short.H / truth - 1)) > 5e-3  # the step transient leaks in


def test_detected_schedule_matches_the_given_one(stepped_test):
    system, x, y, _, _ = stepped_test
    detected = detect_steps(x[0], FS)
    np.testing.assert_allclose(detected.frequency_hz, STEPS_HZ, rtol=1e-6)
    np.testing.assert_array_equal(
        detected.start_samples, np.arange(STEPS_HZ.size) * int(DWELL_S * FS)
    )
    estimate = estimate_frf_stepped_sine(x, y, FS, settle_s=3.0)
    np.testing.assert_allclose(
        np.abs(estimate.H), np.abs(system.frf_discrete(STEPS_HZ, FS)), rtol=1e-2
    )
    assert estimate.settings["schedule"] == "detected"


def test_stepped_validation(stepped_test):
    _, x, y, schedule, _ = stepped_test
    with pytest.raises(
        IdentificationError, match=r"the step at 5 Hz \(samples 0-6000\) is too short"
    ):
        estimate_frf_stepped_sine(x, y, FS, schedule=schedule, settle_s=6.0)
    repeated = StepSchedule(np.array([5.0, 5.0]), np.array([0, 6000]), np.array([6000, 12000]))
    with pytest.raises(IdentificationError, match="repeats a frequency"):
        estimate_frf_stepped_sine(x, y, FS, schedule=repeated)
    with pytest.raises(IdentificationError, match="one input; got n_in=2"):
        estimate_frf_stepped_sine(np.vstack([x, x]), y, FS, schedule=schedule)
