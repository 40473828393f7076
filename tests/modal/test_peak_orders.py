"""The summed-power peaks (numpy, against scipy.signal.find_peaks) and the model orders
sized to them (``hopperid.experiment.checks.sized_orders``) on closed-form FRFs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks as scipy_find_peaks

from hopperid.experiment.checks import sized_orders, supported_orders
from hopperid.modal import identify_plscf
from hopperid.modal.peak import find_peaks, suggested_max_order

BAND_HZ = (2.0, 45.0)


def pole_residue_frf(frequency_hz: np.ndarray, natural_hz: np.ndarray, damping: float,
                     n_out: int, seed: int, noise: float = 1e-3) -> np.ndarray:
    """``H[output, 0, f] = sum_r R_r / (i omega - lambda_r) + R_r / (i omega - conj
    lambda_r)``, random real residues scaled to equal peaks, complex Gaussian noise of
    ``noise`` x the largest |H| (seeded)."""
    rng = np.random.default_rng(seed)
    s = 2j * np.pi * frequency_hz
    wn = 2 * np.pi * natural_hz
    poles = -damping * wn + 1j * wn * np.sqrt(1 - damping ** 2)
    residues = rng.standard_normal((n_out, natural_hz.size)) * wn   # equal peaks (out, mode)
    H = sum(residues[:, [r]] / (s - poles[r]) + residues[:, [r]] / (s - np.conj(poles[r]))
            for r in range(natural_hz.size))
    scale = noise * np.abs(H).max()
    H = H + scale * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
    return H[:, None, :]


@pytest.mark.parametrize("seed", range(40))
def test_find_peaks_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(rng.integers(3, 400)).cumsum()
    if seed % 2:
        x = np.round(2 * x) / 2          # flat runs: their middle sample is the peak
    prominence, height = rng.uniform(0, 3), float(np.quantile(x, 0.3))
    for h in (None, height):
        expected = scipy_find_peaks(x, prominence=prominence, height=h)[0]
        np.testing.assert_array_equal(find_peaks(x, prominence, h), expected)


def test_find_peaks_of_a_plateau_and_the_ends():
    x = np.array([5.0, 1.0, 3.0, 3.0, 3.0, 0.0, 2.0, 2.0])
    np.testing.assert_array_equal(find_peaks(x, 0.5), [3])   # not the ends, nor a flat end


FREQUENCIES = {3: np.array([6.0, 15.0, 34.0]),
               8: np.array([4.0, 7.0, 10.5, 14.0, 18.5, 24.0, 30.0, 38.0])}


@pytest.fixture(scope="module", params=sorted(FREQUENCIES))
def known_frf(request):
    f = np.linspace(0.0, 50.0, 1001)
    natural = FREQUENCIES[request.param]
    return f, pole_residue_frf(f, natural, 0.02, 4, seed=request.param), natural


def test_sized_orders_count_the_peaks(known_frf):
    f, H, natural = known_frf
    expected = max(60, 12 * natural.size)   # 12 per peak and reference, 60 at least
    assert sized_orders(f, H, BAND_HZ) == range(2, expected + 1)
    lines = (f >= BAND_HZ[0]) & (f <= BAND_HZ[1])
    assert suggested_max_order(H[:, :, lines]) == expected


def test_sized_orders_find_every_mode(known_frf):
    f, H, natural = known_frf
    orders = supported_orders(f, BAND_HZ, sized_orders(f, H, BAND_HZ))
    found = identify_plscf(f, H, band_hz=BAND_HZ, orders=orders).modes
    got = np.array(sorted(m.frequency_hz for m in found))
    assert got.size == natural.size
    np.testing.assert_allclose(got, natural, rtol=2e-3)
    assert all(abs(m.damping_ratio - 0.02) < 2e-3 for m in found)


def test_the_band_lines_cap_the_sized_orders():
    f = np.linspace(2.0, 45.0, 40)        # a stepped sine: 40 lines
    H = pole_residue_frf(f, FREQUENCIES[3], 0.02, 4, seed=1)
    assert max(supported_orders(f, BAND_HZ, sized_orders(f, H, BAND_HZ))) == 39
