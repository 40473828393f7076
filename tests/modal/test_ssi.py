"""SSI-cov and the harmonic tests against a known, seeded output-only system.

The oracle: each mode is a discrete-time resonator with the pole pair ``exp(lambda dt)``
driven by its own white noise (an exact discrete-time modal system: its poles are the
true ones), mixed onto the channels by known real shapes. Lines are added sines.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from hopperid.errors import IdentificationError
from hopperid.modal.harmonics import bandpassed_kurtosis, remove_lines
from hopperid.modal.indicators import mac
from hopperid.modal.ssi import SsiSettings, identify_ssi_cov

RATE_HZ = 100.0
FREQUENCY_HZ = np.array([4.0, 9.0, 15.0])
DAMPING_RATIO = np.array([0.02, 0.05, 0.01])
SHAPES = np.array([[1.0, 0.6, 0.2], [0.8, -0.4, -0.9], [0.3, -1.0, 0.7], [-0.5, 0.7, 1.0]])


def responses(seed: int, duration_s: float = 200.0, lines_hz: tuple[float, ...] = (),
              line_amplitude: float = 0.0, noise: float = 0.01) -> np.ndarray:
    """``outputs[channel, sample]`` of the known system, lines and sensor noise added."""
    rng = np.random.default_rng(seed)
    n = int(duration_s * RATE_HZ)
    dt = 1.0 / RATE_HZ
    q = []
    for f, z in zip(FREQUENCY_HZ, DAMPING_RATIO):
        w = 2 * np.pi * f
        mu = np.exp((-z * w + 1j * w * np.sqrt(1 - z ** 2)) * dt)
        q.append(lfilter([1.0], [1.0, -2 * mu.real, abs(mu) ** 2], rng.standard_normal(n)))
    q = np.array(q)
    q /= q.std(axis=1, keepdims=True)
    y = SHAPES @ q
    t = np.arange(n) * dt
    for f in lines_hz:
        phases = rng.uniform(0, 2 * np.pi, size=(y.shape[0], 1))
        y = y + line_amplitude * np.sin(2 * np.pi * f * t + phases)
    return y + noise * rng.standard_normal(y.shape)


@pytest.fixture(scope="module")
def clean():
    return identify_ssi_cov(responses(1), RATE_HZ, band_hz=(1.0, 30.0))


@pytest.fixture(scope="module")
def with_line():
    """A line at 10.5 Hz, next to the 9 Hz mode, as loud as the modes."""
    return identify_ssi_cov(responses(2, lines_hz=(10.5,), line_amplitude=1.0), RATE_HZ,
                            band_hz=(1.0, 30.0))


def test_modes_of_the_known_system(clean):
    modes = clean.modal.modes
    assert len(modes) == 3, [m.frequency_hz for m in modes]
    f = np.array([m.frequency_hz for m in modes])
    z = np.array([m.damping_ratio for m in modes])
    np.testing.assert_allclose(f, FREQUENCY_HZ, rtol=0.005)
    np.testing.assert_allclose(z, DAMPING_RATIO, rtol=0.2)
    shapes = np.stack([m.shape for m in modes], axis=1)
    assert np.all(np.diag(mac(shapes, SHAPES)) > 0.99)
    assert clean.harmonics == ()
    assert clean.modal.settings["method"] == "ssi-cov"


def test_a_line_is_a_harmonic_not_a_mode_and_the_mode_beside_it_stays(with_line):
    f = np.array([m.frequency_hz for m in with_line.modal.modes])
    np.testing.assert_allclose(f, FREQUENCY_HZ, rtol=0.005)
    assert not np.any(np.abs(f / 10.5 - 1) < 0.01)
    assert [round(h.frequency_hz, 3) for h in with_line.harmonics] == [10.5]
    line = with_line.harmonics[0]
    assert abs(line.damping_ratio) < 1e-3
    assert line.kurtosis < 2.0 and "flat-topped" in line.evidence
    assert line.multiple is None            # no operating frequency was given


def test_a_known_operating_frequency_names_the_multiple():
    y = responses(3, lines_hz=(6.0, 12.0), line_amplitude=0.5)
    result = identify_ssi_cov(y, RATE_HZ, band_hz=(1.0, 30.0), operating_hz=(6.0,))
    assert [(round(h.frequency_hz, 2), h.multiple) for h in result.harmonics] == \
        [(6.0, 1), (12.0, 2)]
    np.testing.assert_allclose([m.frequency_hz for m in result.modal.modes], FREQUENCY_HZ,
                               rtol=0.005)


def _error_over_std(seeds) -> tuple[np.ndarray, np.ndarray]:
    """(frequency, damping) error / jackknife std of the 3 modes over ``seeds``, 120 s each."""
    ratios_f, ratios_z = [], []
    for seed in seeds:
        modes = identify_ssi_cov(responses(seed, duration_s=120.0), RATE_HZ,
                                 band_hz=(1.0, 30.0)).modal.modes
        assert len(modes) == 3
        for m, f, z in zip(modes, FREQUENCY_HZ, DAMPING_RATIO):
            ratios_f.append((m.frequency_hz - f) / m.fit_frequency_std_hz)
            ratios_z.append((m.damping_ratio - z) / m.fit_damping_ratio_std)
    return np.array(ratios_f), np.array(ratios_z)


def test_jackknife_std_is_the_size_of_the_error():
    """3 seeds x 3 modes (the first of the slow test's 12): every error within 3 std (the
    std not far too small) and their RMS above 0.2 std (not far too large)."""
    for ratios in _error_over_std(range(10, 13)):
        assert np.all(np.abs(ratios) < 3.0), np.round(ratios, 2)
        assert np.sqrt(np.mean(ratios ** 2)) > 0.2, np.round(ratios, 2)


@pytest.mark.slow
def test_jackknife_std_covers_the_error_across_seeds():
    """|error| / std over 12 seeds x 3 modes: about normal (95 % within 2 std when honest;
    neither far too small nor far too large)."""
    for ratios in _error_over_std(range(10, 22)):
        assert np.mean(np.abs(ratios) < 2.0) >= 0.8, np.round(ratios, 2)
        assert 0.5 < np.sqrt(np.mean(ratios ** 2)) < 1.6, np.round(ratios, 2)


def test_kurtosis_of_a_sine_and_of_gaussian_noise():
    rng = np.random.default_rng(4)
    t = np.arange(200_000) / RATE_HZ
    x = np.vstack([np.sin(2 * np.pi * 10 * t), rng.standard_normal(t.size)])
    k = bandpassed_kurtosis(x, RATE_HZ, 10.0, 1.0)
    assert k[0] == pytest.approx(1.5, abs=0.02)          # E sin^4 / (E sin^2)^2 = 3/8 / 1/4
    assert k[1] == pytest.approx(3.0, abs=0.15)           # Gaussian however narrow the band


def test_remove_lines_leaves_the_random_response():
    y = responses(5)
    t = np.arange(y.shape[1]) / RATE_HZ
    lined = y + 2.0 * np.sin(2 * np.pi * 10.5003 * t)
    cleaned, refined = remove_lines(lined, RATE_HZ, [10.5])
    assert refined[0] == pytest.approx(10.5003, abs=2e-5)
    assert np.std(cleaned - y) < 0.02 * np.std(y)


def test_bad_input_is_refused_with_the_reason():
    y = responses(6, duration_s=20.0)
    y[1, 50] = np.nan
    with pytest.raises(IdentificationError, match="non-finite"):
        identify_ssi_cov(y, RATE_HZ, band_hz=(1.0, 30.0))
    with pytest.raises(IdentificationError, match="band_hz"):
        identify_ssi_cov(responses(6, duration_s=20.0), RATE_HZ, band_hz=(1.0, 80.0))
    with pytest.raises(IdentificationError, match="outputs\\[channel, sample\\]"):
        identify_ssi_cov(np.zeros(100), RATE_HZ, band_hz=(1.0, 30.0))
    with pytest.raises(IdentificationError, match="too short"):
        identify_ssi_cov(responses(6, duration_s=2.0), RATE_HZ, band_hz=(1.0, 30.0),
                         settings=SsiSettings(blocks=10))


def test_fdd_second_opinion_of_the_known_system(clean):
    """FDD's peaks within a line of the truth, its shapes the same modes, EFDD's damping
    within 30 % (the bell's resolution limits it)."""
    from hopperid.modal.fdd import fdd_modes

    y = responses(1)
    modes = clean.modal.modes
    second = fdd_modes(y, RATE_HZ, [m.frequency_hz for m in modes], [m.shape for m in modes])
    line_hz = 12 / 200.0                               # a twelfth of the record per segment
    for mode, f, z in zip(second, FREQUENCY_HZ, DAMPING_RATIO):
        assert abs(mode.frequency_hz - f) <= line_hz
        assert mode.mac > 0.99
        assert mode.damping_ratio == pytest.approx(z, rel=0.3)


def test_a_pole_off_a_known_multiple_but_in_its_band_is_that_line_once(monkeypatch):
    """A strong line's low-damping poles can sit 0.5 % off it in a short record (seen at
    7.995 Hz beside the magnet's 7.958 Hz in a 120 s rig log): its kurtosis band holds the
    line, so it is the known multiple's line, listed once at the multiple (without one, at
    the spectral peak in its band)."""
    import types

    from hopperid.modal import harmonics

    y = responses(5, lines_hz=(6.0,), line_amplitude=1.0)
    monkeypatch.setattr(harmonics, "line_candidates", lambda diagram, tests: [(6.03, 0.0012, 30)])
    found = harmonics.find_harmonics(types.SimpleNamespace(band_hz=(1.0, 30.0)), y, RATE_HZ,
                                     operating_hz=(6.0,))
    assert [(h.frequency_hz, h.multiple) for h in found] == [(6.0, 1)]
    assert "pole damping 0.00120" in found[0].evidence
    alone = harmonics.find_harmonics(types.SimpleNamespace(band_hz=(1.0, 30.0)), y, RATE_HZ)
    assert [(round(h.frequency_hz, 2), h.multiple) for h in alone] == [(6.0, None)]   # the peak


@pytest.mark.parametrize("degenerate", [False, True])
def test_every_orders_state_matrix_is_its_own_least_squares(degenerate):
    """The orders' shared QR factorization gives each order's least-squares state matrix
    ``A_n = O_n[:-l]^+ O_n[l:]``, solved here order by order; with a column that the
    shifted rows do not hold (rank-deficient), the orders are solved one by one."""
    from hopperid.modal.ssi import _shift_operators

    rng = np.random.default_rng(8)
    n_out, rows, orders = 4, 48, [2, 6, 10, 16]
    U = np.linalg.qr(rng.standard_normal((rows, 16)))[0]
    if degenerate:
        U[:-n_out, 3] = 0.0                 # column 4 lives in the last block row only
    S = np.sort(rng.uniform(0.1, 10.0, 16))[::-1]
    got = _shift_operators(U, S, orders, n_out)
    for n in orders:
        O = U[:, :n] * np.sqrt(S[:n])
        want = np.linalg.lstsq(O[:-n_out], O[n_out:], rcond=None)[0]
        np.testing.assert_allclose(got[n], want, atol=1e-10 * np.abs(want).max())
