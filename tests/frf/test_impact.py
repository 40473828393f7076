"""Hammer tests: impact and double-hit detection, the exponential window's pole shift and
its correction against a known SDOF (6 Hz, 1 %)."""

import numpy as np
import pytest

from hopperid.errors import IdentificationError
from hopperid.frf import correct_exponential_window_poles, detect_impacts, estimate_frf_impact
from tests.frf.simulate import sdof, sdof_pole_fit, three_dof

FS = 1000.0
WINDOW_S = 4.0
PULSE = 100.0 * np.sin(np.pi * np.arange(1, 6) / 6)  # 5 ms half-sine, 100 N


def hammer_record(rng, n_impacts=10, spacing_s=5.0, double_at=()):
    """Impacts every ``spacing_s`` (jittered by up to 0.1 s, amplitude 80-120 %), with
    extra half-strength hits ``double_at`` seconds after the impacts listed."""
    x = np.zeros(int((n_impacts * spacing_s + 1.0) * FS))
    triggers = []
    for k in range(n_impacts):
        start = int((1.0 + spacing_s * k) * FS) + int(rng.integers(0, 100))
        x[start : start + PULSE.size] += PULSE * (0.8 + 0.4 * rng.random())
        triggers.append(start)
    for k, delay_s in double_at:
        start = triggers[k] + int(delay_s * FS)
        x[start : start + PULSE.size] += 0.5 * PULSE
    return x[np.newaxis], np.array(triggers)


@pytest.fixture(scope="module")
def sdof_hammer():
    rng = np.random.default_rng(17)
    system = sdof(6.0, 0.01)
    x, triggers = hammer_record(rng, double_at=[(4, 0.3)])
    y = system.simulate(x, FS)
    y = y + 0.01 * np.std(y) * rng.standard_normal(y.shape)
    return system, x + 0.05 * rng.standard_normal(x.shape), y, triggers


def test_detects_impacts_and_double_hits(sdof_hammer):
    _, x, _, triggers = sdof_hammer
    detection = detect_impacts(x[0], FS, window_s=WINDOW_S, pre_trigger_s=0.01)
    np.testing.assert_array_equal(detection.trigger_samples, triggers)  # the pulse starts at 50 %
    np.testing.assert_array_equal(np.flatnonzero(detection.double_hit), [4])
    np.testing.assert_array_equal(detection.segment_starts, triggers - 10)
    assert detection.n_truncated == 0


def test_exponential_window_shifts_the_pole_and_correction_restores_damping(sdof_hammer):
    system, x, y, _ = sdof_hammer
    with pytest.warns(UserWarning, match=r"1 double hit\(s\) at trigger samples \d+; dropped"), \
            pytest.warns(UserWarning, match="no excitation energy"):     # the pulse's spectral nulls
        estimate = estimate_frf_impact(x, y, FS, window_s=WINDOW_S, min_coherence=0.0)
    tau = estimate.exponential_window_tau_s
    assert tau == pytest.approx((WINDOW_S - 0.01) / np.log(100.0))
    assert estimate.n_averages == 9 and estimate.settings["n_double_hits"] == 1
    near = (estimate.frequency_hz > 4.0) & (estimate.frequency_hz < 8.0)
    observed = sdof_pole_fit(estimate.frequency_hz[near], estimate.H[0, 0, near])
    true_pole = system.poles()[0]
    assert -observed.real == pytest.approx(-true_pole.real + 1 / tau, rel=0.02)
    corrected = correct_exponential_window_poles(np.array([observed]), tau)[0]
    assert -corrected.real / abs(corrected) == pytest.approx(0.01, rel=0.03)
    assert abs(corrected) == pytest.approx(abs(true_pole), rel=1e-3)


def test_impact_h1_matches_the_shifted_frf_within_variance():
    """With both windows the estimate is the system's FRF with poles moved by -1/tau:
    for a receptance 1 / (m ((s + 1/tau)^2 + 2 zeta w (s + 1/tau) + w^2))."""
    rng = np.random.default_rng(3)
    system = three_dof(alpha_1_s=2.0, beta_s=2e-3)
    x, _ = hammer_record(rng, n_impacts=12, spacing_s=3.0)
    y = system.simulate(x, FS)
    y = y + 0.002 * np.std(y, axis=1, keepdims=True) * rng.standard_normal(y.shape)
    estimate = estimate_frf_impact(
        x, y, FS, window_s=2.5, frequency_range_hz=(2.0, 40.0), min_coherence=0.0
    )
    s = 2j * np.pi * estimate.frequency_hz + 1 / estimate.exponential_window_tau_s
    shifted = np.stack(
        [
            np.linalg.solve(
                system.stiffness_n_m + sk * system.damping_n_s_m + sk**2 * system.mass_kg,
                system.load,
            )
            for sk in s
        ],
        axis=-1,
    )
    # the discrete hold and the 5 ms pulse make this a few-per-mille comparison
    np.testing.assert_allclose(estimate.H, shifted, rtol=0.01, atol=0.01 * np.abs(shifted).max())


def shifted_discrete_frf(system, frequency_hz, tau_s):
    """Exact FRF of the simulated samples times ``r^k``, ``r = exp(-1 / (tau fs))``: the
    windowed state obeys ``x[k+1] = r A x[k] + r B u[k]``, so ``C (zI - rA)^-1 rB + D``."""
    a, b, c, d = system.discrete(FS)
    r = np.exp(-1.0 / (tau_s * FS))
    z = np.exp(2j * np.pi * frequency_hz / FS)
    return np.stack([c @ np.linalg.solve(zk * np.eye(a.shape[0]) - r * a, r * b) + d for zk in z], -1)


def test_impact_variance_is_honest_against_the_exact_windowed_frf():
    rng = np.random.default_rng(5)
    system = three_dof(alpha_1_s=2.0, beta_s=2e-3)
    x, _ = hammer_record(rng, n_impacts=12, spacing_s=3.0)
    y = system.simulate(x, FS)
    options = dict(window_s=2.5, frequency_range_hz=(2.0, 40.0), min_coherence=0.0)
    clean = estimate_frf_impact(x, y, FS, **options)
    truth = shifted_discrete_frf(system, clean.frequency_hz, clean.exponential_window_tau_s)
    # left: the windowed response is cut at 1 % of its level at the segment end
    assert np.max(np.abs(clean.H - truth)) < 1e-3 * np.max(np.abs(truth))
    noisy = estimate_frf_impact(
        x, y + 0.01 * np.std(y, axis=1, keepdims=True) * rng.standard_normal(y.shape), FS, **options
    )
    ratio = np.mean(np.abs(noisy.H - truth) ** 2 / (2 * noisy.H_variance))
    # 11 degrees of freedom per variance, and errors correlated over neighbouring lines:
    # over seeds 0-5 this ratio ranged 0.9-1.15
    assert 0.7 < ratio < 1.5


def test_double_hit_policies(sdof_hammer):
    _, x, y, _ = sdof_hammer
    with pytest.raises(IdentificationError, match=r"1 double hit\(s\) at trigger samples"):
        estimate_frf_impact(x, y, FS, window_s=WINDOW_S, double_hits="error")
    with pytest.warns(UserWarning, match="kept"), pytest.warns(UserWarning, match="no excitation energy"):
        kept = estimate_frf_impact(
            x, y, FS, window_s=WINDOW_S, double_hits="keep", min_coherence=0.0
        )
    assert kept.n_averages == 10 and kept.settings["n_impacts_used"] == 10


def test_truncated_impacts_are_counted(sdof_hammer):
    _, x, y, _ = sdof_hammer
    cut = int(48.0 * FS)  # the last impact, at about 46 s, has no room for 4 s
    with pytest.warns(UserWarning, match="double hit"), pytest.warns(UserWarning, match="no excitation energy"):
        estimate = estimate_frf_impact(
            x[:, :cut], y[:, :cut], FS, window_s=WINDOW_S, min_coherence=0.0
        )
    assert estimate.settings["n_impacts_truncated"] == 1
    assert estimate.settings["n_impacts_detected"] == 10
    assert estimate.settings["n_impacts_used"] == 8


def test_correct_exponential_window_poles_closed_form():
    poles = np.array([-0.5 + 30j, -2.0 + 100j])
    np.testing.assert_allclose(correct_exponential_window_poles(poles - 1 / 0.25, 0.25), poles)
    with pytest.raises(IdentificationError, match="tau_s=0.0 must be a positive"):
        correct_exponential_window_poles(poles, 0.0)


def test_impact_validation(sdof_hammer):
    _, x, y, _ = sdof_hammer
    with pytest.raises(IdentificationError, match="one force input; got n_in=2"):
        estimate_frf_impact(np.vstack([x, x]), y, FS, window_s=WINDOW_S)
    with pytest.raises(IdentificationError, match="zero everywhere"):
        estimate_frf_impact(np.zeros_like(x), y, FS, window_s=WINDOW_S)
    with pytest.raises(IdentificationError, match="double_hits='maybe' must be one of"):
        estimate_frf_impact(x, y, FS, window_s=WINDOW_S, double_hits="maybe")
