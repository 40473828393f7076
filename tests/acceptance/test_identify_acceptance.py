"""Issue 4 acceptance: modes identified from virtual-rig logs against the rig's truth.

Oracle: the :class:`~hopperid.rig.truth.Truth` of each simulated log (natural frequencies
``|lambda| / 2 pi`` and damping ratios of the true model) and the true model's shapes
(which modes move in the magnet's x-z plane). Logs and seeds: :mod:`tests.acceptance.rig_logs`.
Figures: ``python benchmarks/bench_identify.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.acceptance.rig_logs import modal_snr, nominal_mode_of, true_modes

#: The issue's strong (about 6 and 34 Hz) and weakly excited (14.6, 18.4 Hz) x-z modes.
STRONG_HZ = (6.0, 34.0)
WEAK_HZ = (14.6, 18.4)
#: Sweep alone: strong modes (frequency, damping) and weak modes, relative.
STRONG_TOL = (0.0005, 0.02)
WEAK_TOL = (0.005, 0.10)
#: Sweep + hammer: every mode.
ALL_TOL = (0.002, 0.03)
#: A reported mode pairs with a true one within this relative frequency distance.
PAIR_TOL = 0.01
SWEEPS = {"sweep": ("sweep_identification", "bundled noise, 0.5 N"),
          "quiet_sweep": ("quiet_sweep_identification", "low-noise setup, 2 N")}


@pytest.fixture(scope="module", params=list(SWEEPS))
def sweep_case(request, campaign):
    """(log name, identification, true modes) of one sweep-alone scenario."""
    name = request.param
    identification = request.getfixturevalue(SWEEPS[name][0])
    return name, identification, true_modes(campaign.model, campaign.truth(name))


def reported_near(identification, frequency_hz: float):
    """The reported mode within PAIR_TOL of ``frequency_hz`` (nearest), or None."""
    near = [m for m in identification.modes if abs(m.frequency_hz / frequency_hz - 1) <= PAIR_TOL]
    return min(near, key=lambda m: abs(m.frequency_hz - frequency_hz)) if near else None


def relative_errors(mode, truth_modes, k: int) -> tuple[float, float]:
    return (abs(mode.frequency_hz / truth_modes.frequency_hz[k] - 1),
            abs(mode.damping_ratio / truth_modes.damping_ratio[k] - 1))


def assert_no_spurious(identification, truth_modes, among) -> None:
    """Every reported mode pairs with a distinct true mode of ``among`` within PAIR_TOL."""
    paired = []
    for m in identification.modes:
        k = truth_modes.nearest(m.frequency_hz, among)
        f_k = truth_modes.frequency_hz[k]
        assert abs(m.frequency_hz / f_k - 1) <= PAIR_TOL, \
            f"spurious mode at {m.frequency_hz:.3f} Hz (nearest true mode {f_k:.3f} Hz)"
        paired.append(k)
    assert len(set(paired)) == len(paired), f"two reported modes pair with one true mode: {paired}"


# ------------------------------------------------------------------ the sweep alone

@pytest.mark.parametrize("approx_hz", STRONG_HZ)
def test_sweep_strong_modes_within_tolerance(sweep_case, approx_hz):
    _, identification, truth_modes = sweep_case
    k = truth_modes.nearest(approx_hz, truth_modes.in_plane)
    mode = reported_near(identification, truth_modes.frequency_hz[k])
    assert mode is not None, f"true mode {truth_modes.frequency_hz[k]:.3f} Hz not reported"
    df, dz = relative_errors(mode, truth_modes, k)
    assert df <= STRONG_TOL[0], f"frequency error {100 * df:.4f} %"
    assert dz <= STRONG_TOL[1], f"damping-ratio error {100 * dz:.2f} %"


@pytest.mark.parametrize("approx_hz", WEAK_HZ)
def test_sweep_weak_modes_within_tolerance_or_reported_missing(sweep_case, campaign, approx_hz):
    _, identification, truth_modes = sweep_case
    k = truth_modes.nearest(approx_hz, truth_modes.in_plane)
    f_k = truth_modes.frequency_hz[k]
    mode = reported_near(identification, f_k)
    if mode is not None:
        df, dz = relative_errors(mode, truth_modes, k)
        assert df <= WEAK_TOL[0] and dz <= WEAK_TOL[1], \
            f"{f_k:.3f} Hz: frequency error {100 * df:.3f} %, damping-ratio error {100 * dz:.2f} %"
        return
    nominal = nominal_mode_of(campaign.model, truth_modes.shapes, k)
    missing = [n for n in identification.not_observed if n["model_mode"] == nominal]
    unresolved = [n for n in identification.not_resolved
                  if abs(n["frequency_hz"] / f_k - 1) < 0.10]
    reasons = [n["reason"] for n in missing + unresolved]
    assert reasons and all(reasons), f"{f_k:.3f} Hz neither identified nor reported missing"


def test_sweep_reports_no_spurious_modes(sweep_case):
    _, identification, truth_modes = sweep_case
    assert_no_spurious(identification, truth_modes, truth_modes.in_plane)


def test_scenario_weak_mode_snr(sweep_case, campaign):
    """The two sweeps bracket the issue's regime: the weak modes' per-line SNR is about
    5-11 on the low-noise setup and near or below 1 with the bundled sensors."""
    name, identification, truth_modes = sweep_case
    test = identification.tests[0]
    snr = [modal_snr(campaign.model, campaign.truth(name), test.frf, test.measurement,
                     truth_modes.nearest(f, truth_modes.in_plane)) for f in WEAK_HZ]
    if name == "quiet_sweep":
        assert all(5.0 <= s <= 12.0 for s in snr), snr
    else:
        assert all(s < 2.0 for s in snr), snr


# ------------------------------------------------------------------ sweep + hammer

CASES = [pytest.param(k, q) for k in range(7) for q in ("frequency", "damping")]


@pytest.mark.parametrize("k, quantity", CASES)
def test_sweep_and_hammer_all_modes_within_tolerance(both_identification, campaign, k, quantity):
    truth_modes = true_modes(campaign.model, campaign.truth("hammer"))
    mode = reported_near(both_identification, truth_modes.frequency_hz[k])
    assert mode is not None, f"true mode {truth_modes.frequency_hz[k]:.3f} Hz not reported"
    df, dz = relative_errors(mode, truth_modes, k)
    if quantity == "frequency":
        assert df <= ALL_TOL[0], f"frequency error {100 * df:.4f} %"
    else:
        assert dz <= ALL_TOL[1], f"damping-ratio error {100 * dz:.2f} %"


def test_sweep_and_hammer_report_no_spurious_modes(both_identification, campaign):
    truth_modes = true_modes(campaign.model, campaign.truth("hammer"))
    assert_no_spurious(both_identification, truth_modes, None)
    assert len(both_identification.modes) == len(truth_modes.frequency_hz)
    assert np.array_equal(campaign.truth("sweep").frequency_hz, campaign.truth("hammer").frequency_hz)
