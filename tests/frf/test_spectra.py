"""The cross-spectral core: scaling (Parseval, sine power), agreement with scipy.signal,
Welch's equivalent number of averages, and validation messages."""

import numpy as np
import pytest
import scipy.signal

from hopperid.errors import SignalError
from hopperid.frf.spectra import (
    cross_spectral_density,
    cross_spectral_matrices,
    effective_averages,
    power_spectral_density,
    whole_record_spectra,
)

FS = 1000.0


@pytest.fixture(scope="module")
def records():
    rng = np.random.default_rng(11)
    x = rng.standard_normal((2, 20000))
    y = np.vstack(
        [x[0] + 0.5 * rng.standard_normal(20000), np.roll(x[1], 3), rng.standard_normal(20000)]
    )
    return x, y


def test_whole_record_parseval_is_exact(records):
    x, y = records
    spectra = whole_record_spectra(x, y, FS)
    df = spectra.frequency_hz[1] - spectra.frequency_hz[0]
    np.testing.assert_allclose(np.sum(spectra.Gyy, axis=1) * df, np.mean(y**2, axis=1), rtol=1e-12)
    gxx_diag = np.real(np.diagonal(spectra.Gxx)).T
    np.testing.assert_allclose(np.sum(gxx_diag, axis=1) * df, np.mean(x**2, axis=1), rtol=1e-12)


@pytest.mark.parametrize("window", ["boxcar", "hann"])
def test_sine_of_amplitude_a_has_power_a2_over_2(window):
    amplitude, f0, nperseg = 3.0, 125.0, 1000  # f0 on a line: 1 Hz spacing
    t = np.arange(40000) / FS
    f, psd = power_spectral_density(
        amplitude * np.sin(2 * np.pi * f0 * t), FS, nperseg=nperseg, window=window
    )
    df = f[1] - f[0]
    k = int(np.argmin(np.abs(f - f0)))
    power = np.sum(psd[0, k - 3 : k + 4]) * df
    # Hann spreads the line over 3 bins with equivalent noise bandwidth 1.5 bins
    assert power == pytest.approx(amplitude**2 / 2, rel=1e-9)
    assert np.sum(psd) * df == pytest.approx(amplitude**2 / 2, rel=1e-9)


def test_agrees_with_scipy_csd_and_welch(records):
    x, y = records
    spectra = cross_spectral_matrices(
        x, y, FS, nperseg=1024, noverlap=256, window="hamming", detrend="linear"
    )
    for o in range(3):
        for i in range(2):
            _, reference = scipy.signal.csd(
                x[i], y[o], FS, window="hamming", nperseg=1024, noverlap=256, detrend="linear"
            )
            np.testing.assert_allclose(spectra.Gyx[o, i], reference, rtol=1e-10, atol=1e-14)
    _, welch = scipy.signal.welch(
        y, FS, nperseg=1024, noverlap=256, window="hamming", detrend="linear"
    )
    np.testing.assert_allclose(spectra.Gyy, welch, rtol=1e-10)
    _, gxx01 = scipy.signal.csd(
        x[1], x[0], FS, window="hamming", nperseg=1024, noverlap=256, detrend="linear"
    )
    np.testing.assert_allclose(spectra.Gxx[0, 1], gxx01, rtol=1e-10, atol=1e-14)


def test_csd_and_psd_views_compose_the_core(records):
    x, y = records
    f, gyx = cross_spectral_density(x[0], y[0], FS, nperseg=512)
    _, reference = scipy.signal.csd(x[0], y[0], FS, nperseg=512)
    np.testing.assert_allclose(gyx, reference, rtol=1e-10)
    _, psd = power_spectral_density(y, FS, nperseg=512)
    np.testing.assert_allclose(psd, scipy.signal.welch(y, FS, nperseg=512)[1], rtol=1e-10)
    assert f.size == 257


def test_linear_relation_gives_gyx_equal_h_gxx():
    rng = np.random.default_rng(5)
    x = rng.standard_normal((1, 8192))
    b, a = scipy.signal.butter(2, 0.2)
    y = scipy.signal.lfilter(b, a, x)
    welch = cross_spectral_matrices(x, y, FS, nperseg=8192 // 8)
    _, h = scipy.signal.freqz(b, a, worN=welch.frequency_hz, fs=FS)
    ratio = welch.Gyx[0, 0] / welch.Gxx[0, 0]
    np.testing.assert_allclose(ratio[5:-5], h[5:-5], atol=0.02)


def test_effective_averages():
    assert effective_averages(np.ones(100), 0, 7) == pytest.approx(7.0)
    hann = scipy.signal.get_window("hann", 1000)
    k = 50
    # Welch (1967): for Hann at 50 % overlap rho(1) = 1/6 and rho(j > 1) = 0
    expected = k / (1 + 2 * (1 - 1 / k) * (1 / 6) ** 2)
    assert effective_averages(hann, 500, k) == pytest.approx(expected, rel=1e-3)


def test_unused_samples_are_counted(records):
    x, y = records
    spectra = cross_spectral_matrices(x, y, FS, nperseg=3000, noverlap=0)
    assert spectra.settings["n_samples_unused"] == 20000 - 6 * 3000
    assert spectra.n_averages == 6


def test_validation_messages(records):
    x, y = records
    with pytest.raises(SignalError, match=r"nperseg=30000 must be > 0 and <= n=20000"):
        cross_spectral_matrices(x, y, FS, nperseg=30000)
    with pytest.raises(SignalError, match=r"noverlap=512 must be >= 0 and < nperseg=512"):
        cross_spectral_matrices(x, y, FS, nperseg=512, noverlap=512)
    with pytest.raises(SignalError, match="inputs has 20000 samples, outputs has 19999"):
        cross_spectral_matrices(x, y[:, 1:], FS)
    bad = y.copy()
    bad[2, 77] = np.nan
    with pytest.raises(SignalError, match=r"outputs\[2\] contains NaN at sample 77"):
        cross_spectral_matrices(x, bad, FS)
    with pytest.raises(SignalError, match="sample_rate_hz=-1.0 must be a positive"):
        cross_spectral_matrices(x, y, -1.0)
    with pytest.raises(SignalError, match=r"window has shape \(10,\)"):
        cross_spectral_matrices(x, y, FS, nperseg=512, window=np.ones(10))
