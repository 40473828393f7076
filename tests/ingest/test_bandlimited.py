"""Band-limited gap filling and fractional delay against sinusoids known exactly."""

import numpy as np

from hopperid.ingest.bandlimited import fill_gaps, fractional_delay

FS = 200.0


def sines(t):
    return np.vstack([71 * np.sin(2 * np.pi * 34 * t + 0.3), 5 * np.sin(2 * np.pi * 6 * t),
                      2 * np.sin(2 * np.pi * 70 * t)])


def test_missing_samples_of_a_resonance_are_restored_far_better_than_linearly():
    rng = np.random.default_rng(0)
    t = np.arange(12000) / FS
    truth = sines(t)
    noisy = truth + 0.03 * rng.standard_normal(truth.shape)
    known = np.ones(t.size, bool)
    known[rng.choice(np.arange(50, t.size - 50), 120, replace=False)] = False
    known[5000:5003] = False                                    # a run of three
    filled = fill_gaps(np.where(known, noisy, 0.0), known)
    linear = np.vstack([np.interp(t, t[known], x[known]) for x in noisy])
    err = np.sqrt(np.mean((filled - truth)[:, ~known] ** 2, axis=1))
    err_linear = np.sqrt(np.mean((linear - truth)[:, ~known] ** 2, axis=1))
    assert err[0] < 0.01 * err_linear[0]       # 34 Hz at 200 Hz: linear errs by ~40 % of A
    assert np.all(err < 0.25)                  # against a noise of 0.03 and amplitudes to 71
    np.testing.assert_array_equal(filled[:, known], np.where(known, noisy, 0.0)[:, known])


def test_fractional_delay_is_exact_for_band_limited_content():
    t = np.arange(4000) / FS
    shift = 0.62                                                  # samples
    moved = fractional_delay(sines(t), shift)
    expected = sines(t + shift / FS)
    inner = slice(400, -400)                                      # away from the record ends
    np.testing.assert_allclose(moved[:, inner], expected[:, inner], atol=2e-3 * 71)


def test_sinc_interpolation_follows_a_drifting_clock():
    from hopperid.ingest.bandlimited import sinc_interpolate

    t = np.arange(4000) / FS
    positions = np.arange(3000) * (1 + 1e-4) + 300.37           # 100 ppm faster, offset
    got = sinc_interpolate(sines(t), positions)
    expected = sines(positions / FS)
    np.testing.assert_allclose(got, expected, atol=3e-3 * 71)
