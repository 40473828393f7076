"""The numpy running filters against a direct window-by-window computation (the oracle)
and against ``scipy.ndimage``'s filters with ``mode="nearest"`` (what they replace)."""

import numpy as np
import pytest
from scipy.ndimage import maximum_filter1d, median_filter, uniform_filter1d

from hopperid.errors import SignalError
from hopperid.frf.filters import running_max, running_mean, running_median

SIZES = (1, 2, 3, 4, 9, 10, 15, 60)


def direct(x: np.ndarray, size: int, reduce) -> np.ndarray:
    """Window by window: edges extended, window ``i - size // 2 .. i - size // 2 + size - 1``."""
    before = size // 2
    ext = np.concatenate([np.repeat(x[..., :1], before, -1), x,
                          np.repeat(x[..., -1:], size - 1 - before, -1)], axis=-1)
    return np.stack([reduce(ext[..., i:i + size]) for i in range(x.shape[-1])], axis=-1)


@pytest.fixture(scope="module", params=[(7,), (3, 2, 40)])
def values(request):
    rng = np.random.default_rng(27)
    return rng.standard_normal(request.param) * 10 ** rng.uniform(-6, 3, request.param)


@pytest.mark.parametrize("size", SIZES)
def test_max_and_median_equal_scipy_bit_for_bit(values, size):
    assert np.array_equal(running_max(values, size), direct(values, size, lambda w: w.max(-1)))
    assert np.array_equal(running_max(values, size),
                          maximum_filter1d(values, size, axis=-1, mode="nearest"))
    upper_median = direct(values, size, lambda w: np.sort(w, -1)[..., size // 2])
    assert np.array_equal(running_median(values, size), upper_median)
    assert np.array_equal(running_median(values, size),
                          median_filter(values, size=(1,) * (values.ndim - 1) + (size,),
                                        mode="nearest"))


@pytest.mark.parametrize("size", SIZES)
def test_mean_equals_the_window_means(values, size):
    exact = direct(values, size, lambda w: w.mean(-1))
    assert np.allclose(running_mean(values, size), exact, rtol=1e-13,
                       atol=1e-13 * np.abs(values).max())
    power = values ** 2   # a spectrum over decades: scipy's running sum loses ~1e-6 of small lines
    assert np.allclose(running_mean(power, size), uniform_filter1d(power, size, axis=-1,
                                                                   mode="nearest"), rtol=1e-5)


def test_constant_and_step_closed_form():
    assert np.array_equal(running_mean(np.full(6, 2.5), 4), np.full(6, 2.5))
    step = np.r_[np.zeros(5), np.ones(5)]
    # a 3-line mean of a step: 1/3 and 2/3 on the lines beside it
    assert np.allclose(running_mean(step, 3), np.r_[0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1])


@pytest.mark.parametrize("size", [0, -2, 2.5])
def test_bad_window_named(size):
    with pytest.raises(SignalError, match=r"running_median: window size must be a positive"):
        running_median(np.ones(5), size)
