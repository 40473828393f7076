"""H1, H2, Hv, coherence and variance against a simulated three-DOF system with a known
FRF, fixed seeds, and closed-form noise theory."""

import numpy as np
import pytest
import scipy.signal

from hopperid.errors import IdentificationError
from hopperid.findings import FindingWarning
from hopperid.frf import coherence_variance, estimate_frf_random, h1, h2, hv, multiple_coherence
from hopperid.frf.spectra import cross_spectral_matrices
from tests.frf.simulate import three_dof

FS = 500.0
N = int(400 * FS)
# 0.06 Hz lines: the Hann leakage bias at the 7.4 Hz mode (1 Hz half-power band) is ~2 %
NPERSEG = 8192
PERIOD = 2048


def band_limited_noise(rng, n_inputs, cutoff_hz=60.0):
    b, a = scipy.signal.butter(6, cutoff_hz, fs=FS)
    return scipy.signal.lfilter(b, a, rng.standard_normal((n_inputs, N)), axis=1)


@pytest.fixture(scope="module")
def random_test():
    """Random force into the damped three-DOF chain, 10 % output noise (RMS)."""
    rng = np.random.default_rng(2024)
    system = three_dof(alpha_1_s=2.0, beta_s=2e-3)
    x = rng.standard_normal((1, N))
    y = system.simulate(x, FS)
    noise_std = 0.1 * np.std(y, axis=1, keepdims=True)
    return system, x, y, y + noise_std * rng.standard_normal(y.shape), noise_std


@pytest.fixture(scope="module")
def periodic_test():
    """Periodic random force (flat amplitude, random phases, period PERIOD samples) in
    steady state: with a boxcar window of one period there is no leakage at all."""
    rng = np.random.default_rng(99)
    system = three_dof(alpha_1_s=2.0, beta_s=2e-3)
    spectrum = np.exp(2j * np.pi * rng.random(PERIOD // 2 + 1))
    spectrum[[0, -1]] = 0.0
    period = np.fft.irfft(spectrum, PERIOD)
    x = np.tile(period, 60)[np.newaxis]
    y = system.simulate(x, FS)[:, 20 * PERIOD :]  # 80 s of settling: exp(-3.1 * 80) left
    return system, x[:, 20 * PERIOD :], y


def periodic_spectra(x, y):
    return cross_spectral_matrices(
        x, y, FS, nperseg=PERIOD, noverlap=0, window="boxcar", detrend=False
    )


def error_ratio(estimate, truth, band):
    """Mean over lines of ``|dH|^2 / (2 H_variance)``: 1 if the variance is honest (a
    ratio of means would hang on the few lines of largest variance)."""
    err = np.abs(estimate.H[..., band] - truth[..., band]) ** 2
    return float(np.mean(err / (2 * estimate.H_variance[..., band])))


def test_h1_random_matches_truth_within_variance(random_test):
    system, x, _, y_noisy, _ = random_test
    with pytest.warns(FindingWarning, match="coherence below 0.5"):     # above the noise's band
        estimate = estimate_frf_random(x, y_noisy, FS, nperseg=NPERSEG)
    truth = system.frf_discrete(estimate.frequency_hz, FS)
    band = (estimate.frequency_hz > 2) & (estimate.frequency_hz < 40)
    assert 0.85 < error_ratio(estimate, truth, band) < 1.2
    z = np.abs(estimate.H - truth)[..., band] / np.sqrt(2 * estimate.H_variance[..., band])
    # |dH|^2 / E|dH|^2 is exponential: P(z > 3) = exp(-9) ~ 1e-4
    assert np.mean(z > 3) < 2e-3
    assert estimate.estimator == "H1" and estimate.window == "hann"
    assert estimate.settings["noverlap"] == NPERSEG // 2
    assert estimate.n_averages == (N - NPERSEG) // (NPERSEG // 2) + 1


def test_variance_is_bendat_piersol_for_one_input(random_test):
    _, x, _, y_noisy, _ = random_test
    with pytest.warns(FindingWarning, match="coherence below 0.5"):     # above the noise's band
        estimate = estimate_frf_random(x, y_noisy, FS, nperseg=NPERSEG)
    g2 = estimate.coherence[:, np.newaxis, :]
    n_eff = estimate.settings["effective_averages"]
    expected = np.abs(estimate.H) ** 2 * (1 - g2) / (2 * (n_eff - 1) * g2)
    band = estimate.frequency_hz < 60
    np.testing.assert_allclose(estimate.H_variance[..., band], expected[..., band], rtol=1e-8)
    # the one coherence formula (updating's and modal's weights) is the same variance
    from_coherence = coherence_variance(estimate.H, g2, n_eff)
    np.testing.assert_allclose(from_coherence[..., band], expected[..., band], rtol=1e-6)
    assert np.all(np.isinf(coherence_variance(estimate.H, g2, 1)))


def test_coherence_is_one_without_noise_and_follows_theory_with_noise(periodic_test):
    system, x, y = periodic_test
    lines = slice(1, PERIOD // 2)
    clean = periodic_spectra(x, y)
    truth = system.frf_discrete(clean.frequency_hz, FS)
    np.testing.assert_allclose(h1(clean)[..., lines], truth[..., lines], rtol=1e-8)
    assert np.min(multiple_coherence(clean)[:, lines]) > 1 - 1e-10
    rng = np.random.default_rng(8)
    sigma = 0.3 * np.std(y, axis=1, keepdims=True)
    noisy = periodic_spectra(x, y + sigma * rng.standard_normal(y.shape))
    gxx_h2 = np.real(clean.Gxx[0, 0]) * np.abs(truth[:, 0, :]) ** 2
    theory = gxx_h2 / (gxx_h2 + 2 * sigma**2 / FS)  # white noise: Snn = 2 sigma^2 / fs
    gamma2 = multiple_coherence(noisy)
    n = noisy.n_averages
    # Bendat & Piersol: bias ~ (1 - g2)^2 / n, standard deviation ~ sqrt(2 g2 / n) (1 - g2)
    bias = (1 - theory) ** 2 / n
    strong = (
        (theory > 0.3)
        & (np.arange(theory.shape[1]) > 0)
        & (np.arange(theory.shape[1]) < PERIOD // 2)
    )
    spread = np.sqrt(2 * theory / n) * (1 - theory)
    assert np.all(np.abs(gamma2 - theory - bias)[strong] < 5 * spread[strong] + 1e-9)
    assert np.mean(gamma2[:, lines]) < 0.99
    assert np.mean(gamma2[:, lines]) == pytest.approx(np.mean((theory + bias)[:, lines]), abs=0.005)


def test_multi_input_h1_separates_uncorrelated_inputs():
    rng = np.random.default_rng(7)
    system = three_dof(n_inputs=2, alpha_1_s=2.0, beta_s=2e-3)
    x = band_limited_noise(rng, 2)
    y = system.simulate(x, FS)
    y = y + 0.05 * np.std(y, axis=1, keepdims=True) * rng.standard_normal(y.shape)
    with pytest.warns(FindingWarning, match="coherence below 0.5"):     # output 1 near its antiresonances
        estimate = estimate_frf_random(x, y, FS, nperseg=NPERSEG, frequency_range_hz=(2.0, 40.0))
    truth = system.frf_discrete(estimate.frequency_hz, FS)
    assert estimate.H.shape == (3, 2, truth.shape[-1])
    assert 0.8 < error_ratio(estimate, truth, slice(None)) < 1.25


def test_h1_biased_low_by_input_noise_h2_not(random_test):
    system, x, y, _, _ = random_test
    rng = np.random.default_rng(3)
    x_noisy = x + 0.5 * rng.standard_normal(x.shape)  # input noise power 0.25 of the signal's
    spectra = cross_spectral_matrices(x_noisy, y, FS, nperseg=NPERSEG)
    truth = system.frf_discrete(spectra.frequency_hz, FS)
    band = (spectra.frequency_hz > 2) & (spectra.frequency_hz < 40)
    ratio_h1 = np.abs(h1(spectra) / truth)[..., band]
    ratio_h2 = np.abs(h2(spectra) / truth)[..., band]
    assert np.median(ratio_h1) == pytest.approx(1 / 1.25, rel=0.01)  # Gxx / (Gxx + Gnn)
    assert np.median(ratio_h2) == pytest.approx(1.0, rel=0.01)


def test_hv_lies_between_h1_and_h2_and_equals_them_without_noise(random_test, periodic_test):
    _, x, y, y_noisy, _ = random_test
    rng = np.random.default_rng(4)
    spectra = cross_spectral_matrices(
        x + 0.2 * rng.standard_normal(x.shape), y_noisy, FS, nperseg=NPERSEG
    )
    a, b, c = (np.abs(f(spectra))[..., 1:-1] for f in (h1, hv, h2))
    assert np.all(a <= b * (1 + 1e-9)) and np.all(b <= c * (1 + 1e-9))
    _, x, y = periodic_test
    clean = periodic_spectra(x, y)
    lines = slice(1, PERIOD // 2)
    np.testing.assert_allclose(hv(clean)[..., lines], h1(clean)[..., lines], rtol=1e-6)
    np.testing.assert_allclose(h2(clean)[..., lines], h1(clean)[..., lines], rtol=1e-6)


def test_multi_input_hv_is_unbiased_for_equal_noise():
    rng = np.random.default_rng(9)
    system = three_dof(n_inputs=2, alpha_1_s=2.0, beta_s=2e-3)
    x = band_limited_noise(rng, 2)
    y = system.simulate(x, FS) * 1e3  # outputs in mm so |H| ~ 1 near the modes
    sigma = 0.05
    with pytest.warns(FindingWarning, match="coherence below 0.5"):     # output 1 near an antiresonance
        estimate = estimate_frf_random(
            x + sigma * rng.standard_normal(x.shape),
            y + sigma * rng.standard_normal(y.shape),
            FS,
            nperseg=NPERSEG,
            estimator="Hv",
            frequency_range_hz=(5.0, 25.0),
        )
    truth = 1e3 * system.frf_discrete(estimate.frequency_hz, FS)
    assert np.median(np.abs(estimate.H / truth)) == pytest.approx(1.0, abs=0.01)
    assert estimate.estimator == "Hv"


def test_unexcited_band_warns_or_raises(random_test):
    system, _, _, _, _ = random_test
    rng = np.random.default_rng(1)
    x = band_limited_noise(rng, 1, cutoff_hz=30.0)
    y = system.simulate(x, FS)
    with pytest.warns(UserWarning, match=r"no excitation energy .* in 8.*, 8.*-250\.00 Hz"):
        estimate = estimate_frf_random(x, y, FS, nperseg=NPERSEG, min_coherence=0.0)
    unexcited = np.isinf(estimate.H_variance[0, 0])
    assert unexcited.any() and np.all(estimate.H[:, :, unexcited] == 0)
    assert np.all(estimate.frequency_hz[unexcited] > 30)
    with pytest.raises(
        IdentificationError,
        match=r"no excitation energy .* inside frequency_range_hz=\(2.0, 120.0\)",
    ):
        estimate_frf_random(x, y, FS, nperseg=NPERSEG, frequency_range_hz=(2.0, 120.0))


def test_low_coherence_warning_names_output_and_band(random_test):
    _, x, y, _, _ = random_test
    y_bad = y.copy()
    y_bad[1] += 100 * np.std(y[1]) * np.random.default_rng(0).standard_normal(N)
    with pytest.warns(UserWarning, match=r"outputs\[1\]: coherence below 0.5 on \d+ lines, at "):
        estimate_frf_random(x, y_bad, FS, nperseg=NPERSEG, frequency_range_hz=(2.0, 40.0))


def test_h2_rejects_several_inputs_and_unknown_estimator(random_test):
    _, x, y, _, _ = random_test
    with pytest.raises(IdentificationError, match="H2 needs a single input; got n_in=2"):
        estimate_frf_random(np.vstack([x, x[:, ::-1]]), y, FS, nperseg=NPERSEG, estimator="H2")
    with pytest.raises(
        IdentificationError, match=r"estimator='H3' must be one of \('H1', 'H2', 'Hv'\)"
    ):
        estimate_frf_random(x, y, FS, nperseg=NPERSEG, estimator="H3")
