"""Single-DOF oscillator: closed-form frequency, damping ratio, FRF peak and bandwidth."""

import numpy as np
import pytest

from hopperid.model import assemble, build_chain, excitation_vector, frf, modal_analysis

from tests.model.helpers import sdof

M, K, B = 2.0, 8.0e3, 12.0
OMEGA_N = np.sqrt(K / M)
ZETA = B / (2 * np.sqrt(K * M))


@pytest.fixture(scope="module")
def system():
    model = sdof(M, K, B)
    return model, assemble(model)


def test_matrices_are_the_textbook_ones(system):
    _, lm = system
    assert lm.coordinates == ("x1",)
    np.testing.assert_allclose([lm.M[0, 0], lm.C[0, 0], lm.B[0, 0]], [M, K, B])


def test_frequency_and_damping_ratio(system):
    _, lm = system
    modes = modal_analysis(lm)
    np.testing.assert_allclose(modes.frequency_hz, OMEGA_N / (2 * np.pi), rtol=1e-12)
    np.testing.assert_allclose(modes.undamped_frequency_hz, OMEGA_N / (2 * np.pi), rtol=1e-12)
    np.testing.assert_allclose(modes.damping_ratio, ZETA, rtol=1e-10)
    np.testing.assert_allclose(modes.damped_frequency_hz,
                               OMEGA_N * np.sqrt(1 - ZETA ** 2) / (2 * np.pi), rtol=1e-10)


def test_receptance_peak_and_half_power_bandwidth(system):
    model, lm = system
    q = excitation_vector(model, build_chain(model), "push")
    f = np.linspace(0.5, 40.0, 400_001)
    h = np.abs(frf(lm, f, q)[0, 0])
    # peak of |H| at omega_n sqrt(1 - 2 zeta^2), height 1 / (2 zeta sqrt(1 - zeta^2) k)
    k = np.argmax(h)
    np.testing.assert_allclose(f[k], OMEGA_N * np.sqrt(1 - 2 * ZETA ** 2) / (2 * np.pi),
                               atol=2e-4)
    np.testing.assert_allclose(h[k], 1 / (2 * ZETA * np.sqrt(1 - ZETA ** 2) * K), rtol=1e-6)
    # half-power points: bandwidth / f_n = 2 zeta to first order in zeta
    above = f[h >= h[k] / np.sqrt(2)]
    bandwidth = above[-1] - above[0]
    np.testing.assert_allclose(bandwidth / (OMEGA_N / (2 * np.pi)), 2 * ZETA, rtol=5e-3)


def test_static_receptance_is_compliance(system):
    model, lm = system
    q = excitation_vector(model, build_chain(model), "push")
    np.testing.assert_allclose(frf(lm, [0.0], q, method="direct")[0, 0, 0], 1 / K)
    np.testing.assert_allclose(frf(lm, [1e-6], q)[0, 0, 0].real, 1 / K, rtol=1e-9)


@pytest.mark.parametrize("kind, factor", [("mobility", 1j), ("accelerance", -1)])
def test_mobility_and_accelerance(system, kind, factor):
    _, lm = system
    f = np.array([3.0, 10.0])
    w = 2 * np.pi * f
    rec = frf(lm, f, [1.0])[0, 0]
    power = 1 if kind == "mobility" else 2
    expected = rec * (factor * w ** power if kind == "mobility" else factor * w ** power)
    np.testing.assert_allclose(frf(lm, f, [1.0], kind=kind)[0, 0], expected)
