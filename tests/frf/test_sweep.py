"""Chirp records: the whole-record ratio recovers a lightly damped SDOF (6 Hz, 1 %), a
Hann-Welch estimate of the same record does not, and the noise-based variance is honest."""

import warnings

import numpy as np
import pytest
import scipy.signal

from hopperid.errors import IdentificationError
from hopperid.frf import estimate_frf_random, estimate_frf_sweep
from tests.frf.simulate import half_power_damping, sdof, three_dof

FS = 1000.0
ZETA, F_N = 0.01, 6.0
BAND = (3.0, 40.0)


def chirp_record(sweep_s=60.0, silence_s=20.0, repeats=1):
    """A 2-45 Hz linear sweep of unit amplitude, then silence; ``repeats`` copies."""
    t = np.arange(int((sweep_s + silence_s) * FS)) / FS
    one = np.where(t < sweep_s, scipy.signal.chirp(t, 2.0, sweep_s, 45.0), 0.0)
    return np.tile(one, repeats)[np.newaxis]


@pytest.fixture(scope="module")
def sdof_chirp():
    system = sdof(F_N, ZETA)
    x = chirp_record()
    return system, x, system.simulate(x, FS)


def test_noise_free_whole_record_is_the_exact_frf(sdof_chirp):
    system, x, y = sdof_chirp
    estimate = estimate_frf_sweep(x, y, FS, frequency_range_hz=BAND)
    truth = system.frf_discrete(estimate.frequency_hz, FS)
    # what is left is the response's residue exp(-zeta omega 20 s) at the record's end
    np.testing.assert_allclose(estimate.H, truth, rtol=1e-4)
    assert estimate.estimator == "whole-record" and estimate.window == "boxcar"
    assert estimate.n_averages == 1
    assert estimate.frequency_hz[1] - estimate.frequency_hz[0] == pytest.approx(1 / 80.0)


def test_whole_record_recovers_peak_and_damping_hann_welch_does_not(sdof_chirp):
    """The documented comparison: same record, same half-power measure."""
    _, x, y = sdof_chirp
    whole = estimate_frf_sweep(x, y, FS, frequency_range_hz=BAND)
    peak, zeta = half_power_damping(whole.frequency_hz, np.abs(whole.H[0, 0]))
    assert peak == pytest.approx(F_N * np.sqrt(1 - 2 * ZETA**2), rel=1e-3)  # receptance peak
    assert zeta == pytest.approx(ZETA, rel=0.02)
    welch = estimate_frf_random(x, y, FS, nperseg=8192, frequency_range_hz=BAND, min_coherence=0.0)
    _, zeta_welch = half_power_damping(welch.frequency_hz, np.abs(welch.H[0, 0]))
    assert abs(zeta_welch / ZETA - 1) > 0.3  # measured: about +100 % with 8 s segments


@pytest.fixture(scope="module")
def noisy_three_dof_chirp():
    rng = np.random.default_rng(42)
    system = three_dof()
    x = chirp_record()
    y = system.simulate(x, FS)
    sigma = 0.02 * np.std(y, axis=1, keepdims=True)
    return system, x + 0.01 * rng.standard_normal(x.shape), y + sigma * rng.standard_normal(y.shape)


def test_single_sweep_variance_is_honest(noisy_three_dof_chirp):
    system, x, y = noisy_three_dof_chirp
    estimate = estimate_frf_sweep(x, y, FS, frequency_range_hz=BAND, min_coherence=0.0)
    truth = system.frf_discrete(estimate.frequency_hz, FS)
    err = np.abs(estimate.H - truth) ** 2
    ratio = np.mean(err) / np.mean(2 * estimate.H_variance)
    assert 0.85 < ratio < 1.15
    # per line too: |dH|^2 / E|dH|^2 should be exponential with mean 1
    assert np.mean(err / (2 * estimate.H_variance)) == pytest.approx(1.0, abs=0.1)
    assert estimate.settings["noise_source"] == "second half of the silent tail"
    assert np.all((estimate.coherence > 0) & (estimate.coherence < 1))


def test_noise_from_a_separate_record_gives_the_same_variance(noisy_three_dof_chirp):
    _, x, y = noisy_three_dof_chirp
    tail = estimate_frf_sweep(x, y, FS, frequency_range_hz=BAND, min_coherence=0.0)
    start = tail.settings["noise_start_sample"]
    separate = estimate_frf_sweep(
        x,
        y,
        FS,
        frequency_range_hz=BAND,
        min_coherence=0.0,
        noise_inputs=x[:, start:],
        noise_outputs=y[:, start:],
    )
    np.testing.assert_allclose(separate.H_variance, tail.H_variance)
    assert separate.settings["noise_source"] == "separate record"


def test_repeated_sweeps_average_synchronously():
    rng = np.random.default_rng(5)
    system = three_dof()
    x = chirp_record(sweep_s=30.0, silence_s=15.0, repeats=6)
    y = system.simulate(x, FS)
    y = y + 0.02 * np.std(y, axis=1, keepdims=True) * rng.standard_normal(y.shape)
    estimate = estimate_frf_sweep(x, y, FS, n_sweeps=6, frequency_range_hz=BAND, min_coherence=0.0)
    truth = system.frf_discrete(estimate.frequency_hz, FS)
    assert estimate.n_averages == 6 and estimate.settings["variance_from"] == "coherence"
    ratio = np.mean(np.abs(estimate.H - truth) ** 2 / (2 * estimate.H_variance))
    # 5 degrees of freedom in each variance: E[1 / chi2_10 * 10] = 10 / 8
    assert 0.95 < ratio < 1.5


def test_record_ending_before_decay_warns():
    system = sdof(40.0, 0.01)  # rings for 1 / (zeta omega) = 0.4 s after the sweep stops at 45 Hz
    x = chirp_record(silence_s=0.3)
    with pytest.warns(
        UserWarning, match=r"outputs\[0\]: RMS over the last 0.1 s is .* must end in silence"
    ), pytest.warns(UserWarning, match="no excitation energy"):     # above the sweep's 45 Hz
        estimate_frf_sweep(x, system.simulate(x, FS), FS, noise_outputs=np.zeros((1, 2000)))


def test_input_still_exciting_at_the_end_warns(sdof_chirp):
    system, x, y = sdof_chirp
    cut = int(50 * FS)  # inside the sweep
    with pytest.warns(UserWarning, match=r"inputs\[0\]: RMS over the last 0.1 s is .* must end in silence"), \
            pytest.warns(UserWarning, match="no excitation energy"):     # the sweep cut before it reached its top
        estimate_frf_sweep(x[:, :cut], y[:, :cut], FS, noise_outputs=np.zeros((1, 2000)))


def test_stationary_noise_floor_is_not_taken_for_ringing(noisy_three_dof_chirp):
    _, x, y = noisy_three_dof_chirp
    loud_noise = y + 0.05 * np.std(y, axis=1, keepdims=True) * np.random.default_rng(1).standard_normal(y.shape)
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*must end in silence")
        estimate_frf_sweep(x, loud_noise, FS, frequency_range_hz=BAND, min_coherence=0.0)


def test_sweep_validation(sdof_chirp):
    _, x, y = sdof_chirp
    with pytest.raises(IdentificationError, match="cannot separate 2 simultaneous inputs"):
        estimate_frf_sweep(np.vstack([x, x]), y, FS)
    no_silence = chirp_record(silence_s=0.0)
    with pytest.raises(IdentificationError, match="the noise stretch .* has 0 samples"), \
            pytest.warns(UserWarning, match=r"inputs\[0\]: RMS over the last 0.1 s .* must end in silence"):
        estimate_frf_sweep(no_silence, no_silence, FS, decay_tolerance=1.0)
    with pytest.raises(IdentificationError, match="n_sweeps=0 must be a positive integer"):
        estimate_frf_sweep(x, y, FS, n_sweeps=0)
    # the abrupt start and stop of the sweep splatter to -40 dB up to Nyquist
    with pytest.raises(
        IdentificationError,
        match=r"below -30.0 dB .* in 4[5-9].*inside frequency_range_hz=\(3.0, 60.0\)",
    ):
        estimate_frf_sweep(x, y, FS, frequency_range_hz=(3.0, 60.0), excitation_floor_db=-30.0)


def test_a_channel_holding_only_noise_is_not_taken_for_leakage(sdof_chirp):
    # an unexcited channel (e.g. y under an x excitation) is noise from start to end: its
    # tail is as loud as its "peak", but it has nothing to leak
    system, x, y = sdof_chirp
    noise = 1e-3 * np.std(y) * np.random.default_rng(5).standard_normal(y.shape)
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*must end in silence")
        warnings.filterwarnings("ignore", message="no excitation energy")  # above the sweep
        estimate_frf_sweep(x, np.vstack([y, noise]), FS, min_coherence=0.0)
    # ... while a truncated record on the responding channel still warns, naming it alone
    cut = int(50 * FS)
    with pytest.warns(UserWarning) as caught:
        estimate_frf_sweep(x[:, :cut], np.vstack([y, noise])[:, :cut], FS,
                           noise_outputs=np.zeros((2, 2000)), min_coherence=0.0)
    texts = [str(w.message) for w in caught if "must end in silence" in str(w.message)]
    assert any(t.startswith("inputs[0]") for t in texts)
    assert not any(t.startswith("outputs[1]") for t in texts)
