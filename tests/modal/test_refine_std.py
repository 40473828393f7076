"""The refined poles' std against the truth: FRFs of two known modes with noise correlated
over neighbouring lines (as windowed and smoothed estimates have it) while the variance
given per line is that of one line. The linearised std alone undercovers such data; the
reported one must cover the true frequency and damping across seeds."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.modal.refine import refine_poles
from hopperid.modal.results import modal_std, pole_damping_ratio, pole_frequency_hz

F_HZ = np.arange(5.0, 15.0, 0.05)
TRUE = np.array([-2 * np.pi * 8.0 * 0.02 + 2j * np.pi * 8.0, -2 * np.pi * 11.0 * 0.03 + 2j * np.pi * 11.0])
RESIDUES = np.array([[1.0 + 0.2j, 0.6 - 0.1j], [0.5 - 0.3j, -0.8 + 0.1j], [0.2 + 0.1j, 0.4 + 0.4j]])
CORRELATED_LINES = 6


def _frf() -> np.ndarray:
    s = 2j * np.pi * F_HZ
    h = sum(RESIDUES[:, k, None] / (s - TRUE[k]) + np.conj(RESIDUES[:, k, None]) / (s - np.conj(TRUE[k]))
            for k in range(2))
    return h[:, None, :]


def _noise(rng, shape, sigma):
    white = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    kernel = np.ones(CORRELATED_LINES) / np.sqrt(CORRELATED_LINES)
    return sigma * np.apply_along_axis(lambda x: np.convolve(x, kernel, mode="same"), -1, white)


@pytest.mark.slow
def test_refined_pole_std_covers_truth_with_correlated_lines():
    h = _frf()
    sigma = 0.02 * np.abs(h).max()
    z = []
    for seed in range(30):
        rng = np.random.default_rng(seed)
        measured = h + _noise(rng, h.shape, sigma)
        out = refine_poles(F_HZ, measured, TRUE * (1 + 0.01), variance=np.full(h.shape, sigma ** 2))
        poles = out.fit.poles_rad_s
        order = np.argsort(poles.imag)
        f_std, z_std = modal_std(poles[order], out.pole_std_rad_s[order])
        z += list((pole_frequency_hz(poles[order]) - pole_frequency_hz(TRUE)) / f_std)
        z += list((pole_damping_ratio(poles[order]) - pole_damping_ratio(TRUE)) / z_std)
    z = np.abs(z)
    assert np.mean(z <= 2) >= 0.88, np.round(np.sort(z), 2)
    assert np.median(z) >= 0.3, np.round(np.sort(z), 2)
