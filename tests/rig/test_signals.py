"""Excitation signals and the DAQ filter against closed forms."""

import numpy as np
import pytest
import scipy.signal

from hopperid.rig import signals
from hopperid.rig.sensors import anti_alias_filter, decimate, drop_indices, fast_sample_count, quantize


@pytest.mark.parametrize("method", ["linear", "log"])
def test_chirp_instantaneous_frequency_goes_from_f0_to_f1(method):
    t = np.linspace(0, 10, 100001)
    phase = signals.chirp_phase(t, 2.0, 40.0, 10.0, method)
    f = np.gradient(phase, t) / (2 * np.pi)
    assert f[1] == pytest.approx(2.0, rel=1e-3) and f[-2] == pytest.approx(40.0, rel=1e-3)
    mid = 21.0 if method == "linear" else np.sqrt(2.0 * 40.0)
    assert f[50000] == pytest.approx(mid, rel=1e-3)


def test_chirp_is_silent_after_the_sweep():
    t = np.arange(0, 12, 1e-3)
    x = signals.chirp_force(t, 2, 40, 10.0, 3.0)
    assert np.all(x[t > 10.0] == 0) and np.max(np.abs(x)) == pytest.approx(3.0, rel=1e-3)


def test_random_force_is_band_limited_with_the_rms_asked_for():
    rng = np.random.default_rng(4)
    x = signals.random_force(20000, 1000.0, (5.0, 40.0), 0.7, rng)
    spectrum = np.abs(np.fft.rfft(x))
    f = np.fft.rfftfreq(x.size, 1e-3)
    assert np.sqrt(np.mean(x ** 2)) == pytest.approx(0.7, rel=1e-12)
    assert np.max(spectrum[(f < 5) | (f > 40)]) < 1e-9 * np.max(spectrum)


@pytest.mark.parametrize("shape,area", [("half-sine", 2 / np.pi), ("haversine", 0.5)])
def test_pulse_area_is_the_closed_form(shape, area):
    t = np.arange(0, 0.01, 1e-7)
    p = signals.pulse(t, 0.002, 0.003, 150.0, shape)
    assert np.trapezoid(p, t) == pytest.approx(150.0 * 0.003 * area, rel=1e-5)


def test_stepped_sine_steps_hold_whole_measure_cycles_and_fill_the_duration():
    s = signals.stepped_sine_schedule((2.0, 40.0), 60.0, n_steps=8, measure_cycles=10)
    assert s.stop_s[-1] == pytest.approx(60.0)
    cycles = (s.stop_s - s.start_s - s.settle_s) * s.frequency_hz
    np.testing.assert_allclose(cycles, 10.0)
    with pytest.raises(ValueError, match="measuring alone"):
        signals.stepped_sine_schedule((2.0, 40.0), 10.0, n_steps=20, measure_cycles=20)


def test_anti_alias_filter_passband_flat_and_stopband_down_100_db():
    aa = anti_alias_filter(4, 100.0)
    w, h = scipy.signal.freqz(aa.taps, worN=8192, fs=4.0)     # frequencies in output rates
    assert np.max(np.abs(np.abs(h[w <= 0.4]) - 1)) < 1e-4
    assert 20 * np.log10(np.max(np.abs(h[w >= 0.5]))) < -99.0
    assert aa.delay % aa.oversample == 0 and aa.taps.size == 2 * aa.delay + 1


def test_decimation_compensates_the_filter_delay():
    aa = anti_alias_filter(8)
    n_out, fs = 400, 100.0
    t_fast = (np.arange(fast_sample_count(n_out, aa)) - aa.delay) / (8 * fs)
    y = decimate(np.sin(2 * np.pi * 7.0 * t_fast)[None], aa, n_out)[0]
    np.testing.assert_allclose(y, np.sin(2 * np.pi * 7.0 * np.arange(n_out) / fs), atol=1e-5)


@pytest.mark.parametrize("oversample", [1, 2, 3, 4, 8])
def test_decimation_is_the_direct_sum_of_the_taps_at_every_output_sample(oversample):
    # y[k] = sum_i taps[i] x[2 delay + k D - i], summed term by term (the FFT's reference)
    aa, n_out = anti_alias_filter(oversample), 301
    x = np.random.default_rng(7).standard_normal((2, fast_sample_count(n_out, aa))) + 9.8
    windows = np.lib.stride_tricks.sliding_window_view(x, aa.taps.size, axis=1)[:, ::oversample]
    direct = windows @ aa.taps[::-1]
    y = decimate(x, aa, n_out)
    assert y.shape == (2, n_out)
    np.testing.assert_allclose(y, direct, rtol=0, atol=1e-13)


def test_quantize_rounds_to_the_lsb_and_clips_at_full_scale():
    x = np.array([[0.3, -5.0, 5.0, 1.2345]])
    q = quantize(x, np.array([2.0]), np.array([8]))
    lsb = 4.0 / 256
    np.testing.assert_array_equal(q[0, 1:3], [-2.0, 2.0])
    np.testing.assert_allclose(q / lsb, np.rint(q / lsb), atol=0)
    assert abs(q[0, 3] - 1.2345) <= lsb / 2


def test_drops_are_interior_and_seeded():
    a = drop_indices(1000, 0.05, np.random.default_rng(1))
    b = drop_indices(1000, 0.05, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    assert a.size == 50 and a.min() >= 1 and a.max() <= 998 and np.unique(a).size == 50
