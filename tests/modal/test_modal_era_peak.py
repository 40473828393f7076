"""ERA and quick-look peak picking: synthetic truth and closed-form SDOF checks."""

import numpy as np
import pytest

from hopperid.errors import IdentificationError
from hopperid.modal import circle_fit, frf_to_irf, half_power, identify_era, identify_peaks, mac
from modal_synthetic import make_frf, true_damping_ratio, true_frequency_hz

BAND = (3.0, 42.0)


def test_era_finds_all_modes(two_refs):
    res = identify_era(two_refs.frequency_hz, two_refs.H, band_hz=BAND)
    f0, z0 = true_frequency_hz(two_refs), true_damping_ratio(two_refs)
    assert len(res.modes) == 7
    for k in range(7):
        m = min(res.modes, key=lambda m: abs(m.frequency_hz - f0[k]))
        assert abs(m.frequency_hz / f0[k] - 1) < 2e-3
        assert abs(m.damping_ratio / z0[k] - 1) < 0.03
        assert mac(m.shape, two_refs.shapes[:, k])[0, 0] > 0.98
        assert m.method == "era"


def test_era_on_given_irf_of_sampled_sdof():
    """Markov parameters of x[k+1] = a x[k]: one pole at ln(a) / dt."""
    dt = 0.01
    lam = -0.5 + 2j * np.pi * 5.0
    t = np.arange(400) * dt
    h = np.exp(lam * t).real[None, None, :] * np.array([1.0, 0.5])[:, None, None]
    res = identify_era(irf=h, dt_s=dt, band_hz=(1, 20), orders=range(2, 9, 2))
    assert len(res.modes) == 1
    m = res.modes[0]
    assert m.frequency_hz == pytest.approx(abs(lam) / (2 * np.pi), rel=1e-8)
    assert m.damping_ratio == pytest.approx(-lam.real / abs(lam), rel=1e-6)


def test_frf_to_irf_inverts_the_dft():
    rng = np.random.default_rng(0)
    h = rng.standard_normal((2, 1, 64))
    f = np.fft.rfftfreq(64, d=0.01)
    H = np.fft.rfft(h, axis=2) * 0.01
    t, back = frf_to_irf(f, H)
    # the Nyquist line alone is not round-trip exact; compare after removing it
    H[:, :, -1] = 0
    _, back = frf_to_irf(f, H)
    ref = np.fft.irfft(H, n=64, axis=2) / 0.01
    np.testing.assert_allclose(back, ref, atol=1e-12)
    assert t[1] == pytest.approx(0.01)
    with pytest.raises(IdentificationError, match="uniform"):
        frf_to_irf(np.array([1.0, 1.5, 2.2]), np.ones((1, 1, 3)))


def _sdof_receptance(f, fn, zeta, m=2.0):
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    return 1.0 / (m * (wn**2 - w**2) + 2j * zeta * wn * m * w)


@pytest.mark.parametrize("zeta", [0.005, 0.02, 0.1])
def test_half_power_on_analytic_sdof(zeta):
    f = np.arange(1.0, 30.0, 0.005)
    H = _sdof_receptance(f, 10.0, zeta)
    fn, z = half_power(f, H, int(np.argmax(np.abs(H))))
    assert fn == pytest.approx(10.0, rel=1e-4)
    assert z == pytest.approx(zeta, rel=1e-2)


def test_circle_fit_recovers_the_mobility_circle():
    """SDOF viscous mobility is a circle of diameter 1/c through the origin."""
    m, fn, zeta = 2.0, 10.0, 0.03
    c = 2 * zeta * 2 * np.pi * fn * m
    f = np.linspace(9.5, 10.5, 21)
    Y = 2j * np.pi * f * _sdof_receptance(f, fn, zeta, m)
    f_est, z_est, centre, radius = circle_fit(f, Y)
    assert radius == pytest.approx(1 / (2 * c), rel=1e-9)
    assert centre == pytest.approx(1 / (2 * c), rel=1e-9)
    assert f_est == pytest.approx(fn, rel=1e-7)
    assert z_est == pytest.approx(zeta, rel=1e-6)


@pytest.mark.parametrize("method, tol", [("half_power", (2e-3, 0.05)), ("circle", (2e-3, 0.05))])
def test_peaks_on_well_separated_modes(method, tol):
    d = make_frf(frf_type="receptance")
    res = identify_peaks(d.frequency_hz, d.H, band_hz=BAND, method=method)
    f0, z0 = true_frequency_hz(d), true_damping_ratio(d)
    for k in (0, 1):  # 5.95 Hz and 10.4 Hz: lightly damped and isolated
        m = min(res.modes, key=lambda m: abs(m.frequency_hz - f0[k]))
        assert abs(m.frequency_hz / f0[k] - 1) < tol[0]
        assert abs(m.damping_ratio / z0[k] - 1) < tol[1]


def test_peaks_reject_unknown_method():
    with pytest.raises(IdentificationError, match="method='lsce'"):
        identify_peaks(np.arange(20.0), np.ones((1, 1, 20)), band_hz=(0, 19), method="lsce")
