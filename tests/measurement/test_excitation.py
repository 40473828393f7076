"""The test type is told from the reference force alone (hopperid.measurement.frfs)."""

import numpy as np
import pytest
import scipy.signal

from hopperid.frf.stepped import block_peak_frequencies
from hopperid.measurement import classify_excitation

FS = 500.0
T = np.arange(int(60 * FS)) / FS


def _stepped() -> np.ndarray:
    f = 3.0 + np.floor(T / 6.0) * 2.0  # 6 s steps, 3-21 Hz
    return np.sin(2 * np.pi * np.cumsum(f) / FS)


def _hammer() -> np.ndarray:
    x = np.zeros_like(T)
    for t0 in (5.0, 20.0, 35.0, 50.0):
        x += np.exp(-0.5 * ((T - t0) / 0.002) ** 2)
    return x


@pytest.mark.parametrize("force, kind", [
    (scipy.signal.chirp(T, 2.0, T[-1], 40.0), "chirp"),
    (_stepped(), "stepped-sine"),
    (np.random.default_rng(3).standard_normal(T.size), "random"),
    (_hammer(), "hammer"),
])
def test_each_test_type_is_recognised(force, kind):
    assert classify_excitation(force, FS) == kind


def test_block_peak_is_refined_between_lines():
    n = 1000  # 0.5 Hz lines at 500 Hz
    blocks = np.sin(2 * np.pi * 12.3 * np.arange(n) / FS)[np.newaxis]
    for padding in (1, 8):
        frequency, share = block_peak_frequencies(blocks, FS, zero_padding=padding)
        assert abs(frequency[0] - 12.3) < 0.02
    frequency, share = block_peak_frequencies(blocks, FS)
    assert share[0] > 0.3
