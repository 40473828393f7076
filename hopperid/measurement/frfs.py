"""Test FRFs: the excitation classified from the force, the FRF estimator that suits it,
and the variance that weights later fits.

A sweep gets a whole-record estimate, a hammer test per-impact windows (no exponential
window when the responses decay within them), random excitation Welch averages and a
stepped sine harmonic fits (:mod:`hopperid.frf`).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.findings import Finding, as_finding, warn_finding
from hopperid.frf import FrfEstimate, estimate_frf
from hopperid.frf.filters import running_median
from hopperid.frf.gaps import GapCost, gap_variance_ratio, refill_impact_force, refill_impact_gaps
from hopperid.frf.impact import PULSE_GUARD_S, detect_impacts
from hopperid.frf.stepped import block_peak_frequencies
from hopperid.measurement.measurement import Measurement

EXCITATIONS = ("chirp", "random", "hammer", "stepped-sine")


def classify_excitation(force: np.ndarray, sample_rate_hz: float) -> str:
    """Guess the test type from the reference force: hammer, stepped-sine, chirp or random.

    Impacts are short: under 2 % of the samples exceed a tenth of the peak. A sine-based
    test has one dominant line per 2 s block; that line is piecewise constant for a
    stepped sine (most block-to-block changes are tiny next to the jumps between steps)
    and moves steadily for a chirp. Anything else is random.

    Parameters
    ----------
    force : ndarray, shape (n_samples,)
        Reference force record [N].
    sample_rate_hz : float
        Sampling rate [Hz].

    Returns
    -------
    str
        ``"hammer"``, ``"stepped-sine"``, ``"chirp"`` or ``"random"``.
    """
    x = np.asarray(force, dtype=float) - np.mean(force)
    peak = np.max(np.abs(x))
    if peak == 0:
        raise IdentificationError("the excitation force is zero everywhere")
    if np.mean(np.abs(x) > 0.1 * peak) < 0.02:
        return "hammer"
    n = max(int(2.0 * sample_rate_hz), 64)
    blocks = x[: len(x) // n * n].reshape(-1, n)
    power = np.sum(blocks ** 2, axis=1)
    active = blocks[power > 0.1 * power.max()]
    lines, share = block_peak_frequencies(active, sample_rate_hz)
    if len(active) < 3 or np.median(share) < 0.2:
        return "random"
    steps = np.abs(np.diff(lines))
    flat = np.mean(steps < 0.1 * steps.max()) if steps.max() > 0 else 1.0
    return "stepped-sine" if flat > 0.5 else "chirp"


def _impact_window_s(force: np.ndarray, sample_rate_hz: float, longest_s: float = 20.0) -> float:
    hits = detect_impacts(force, sample_rate_hz, window_s=0.2, pre_trigger_s=0.01).trigger_samples
    if len(hits) < 2:
        return min(longest_s, (len(force) - (hits[0] if len(hits) else 0)) / sample_rate_hz - 0.02)
    return float(min(longest_s, 0.95 * np.min(np.diff(hits)) / sample_rate_hz))


def decayed_within(m: Measurement, window_s: float, level: float = 0.05) -> bool:
    """Whether the responses to every impact decay within ``window_s`` to ``level``.

    Compares, per channel, the RMS over the last 0.5 s of each impact's window with the
    RMS over the first 0.5 s after the trigger; channels that barely respond (below a
    tenth of the strongest) are left out.
    """
    fs = m.sample_rate_hz
    hits = detect_impacts(m.inputs[0], fs, window_s=window_s, pre_trigger_s=0.01).trigger_samples
    n_half, n_win = int(0.5 * fs), int(window_s * fs)
    ratios = []
    for hit in hits:
        early = np.sqrt(np.mean(m.outputs[:, hit:hit + n_half] ** 2, axis=1))
        late = np.sqrt(np.mean(m.outputs[:, hit + n_win - n_half:hit + n_win] ** 2, axis=1))
        strong = early > 0.1 * early.max()
        ratios.append(np.max(late[strong] / early[strong]))
    return bool(ratios) and float(np.median(ratios)) < level


def estimate_test_frf(m: Measurement, excitation: str, band_hz: tuple[float, float]) -> FrfEstimate:
    """The FRF estimate that suits the test: whole-record for sweeps, impacts for hammers.

    Hammer tests get no exponential window when the responses decay within the impact
    window (then the FRF is that of the structure itself, comparable with a sweep's);
    otherwise the estimator's exponential window, whose damping the modal step removes.
    """
    options: dict = {"frequency_range_hz": band_hz}
    if excitation == "hammer":
        options["window_s"] = _impact_window_s(m.inputs[0], m.sample_rate_hz)
        if decayed_within(m, options["window_s"]):
            options["tau_s"] = np.inf
        if m.inputs_known is not None:
            m = _refilled_impacts(m, options["window_s"])
            options["force_known"] = m.inputs_known[0]
    inputs, outputs = m.inputs, m.outputs
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        estimate = estimate_frf(inputs, outputs, m.sample_rate_hz, excitation, **options)
    source = ", ".join(m.sources)
    for found in summarize_findings([as_finding(w.message) for w in caught], m.channel_names):
        warn_finding(dataclasses.replace(found, source=source))
    if m.inputs_known is None:
        return estimate
    estimate, cost = with_gap_cost(estimate, m, inputs, outputs)
    warnings.warn(f"{', '.join(m.sources)}: {cost.describe(m.channel_names)}", stacklevel=2)
    return estimate


def _refilled_impacts(m: Measurement, window_s: float) -> Measurement:
    """``m`` with responses lost in bursts within impact segments re-estimated from the
    other impacts and force samples lost in short runs solved from the responses
    (:func:`hopperid.frf.gaps.refill_impact_gaps`, :func:`~hopperid.frf.gaps.refill_impact_force`);
    the solved force samples count as known."""
    fs = m.sample_rate_hz
    starts = detect_impacts(m.inputs[0], fs, window_s=window_s, pre_trigger_s=0.01).segment_starts
    n = int(round(window_s * fs))
    outputs = refill_impact_gaps(m.inputs, m.outputs, m.outputs_known, starts, n)
    inputs, known = refill_impact_force(m.inputs, outputs, m.inputs_known, m.outputs_known,
                                        starts, n, int(round((0.01 + PULSE_GUARD_S) * fs)))
    return dataclasses.replace(m, inputs=inputs, outputs=outputs, inputs_known=known)


def with_gap_cost(estimate: FrfEstimate, m: Measurement, inputs: np.ndarray,
                  outputs: np.ndarray) -> tuple[FrfEstimate, GapCost]:
    """The estimate with its variance raised by what the gaps took, and that cost."""
    ratio = gap_variance_ratio(inputs, outputs, m.inputs_known, m.outputs_known,
                               m.sample_rate_hz, estimate.frequency_hz,
                               impacts=estimate.settings.get("excitation") == "hammer")
    cost = GapCost(dict(m.missing_samples), ratio, estimate.frequency_hz)
    rise, at_hz, channel = cost.worst()
    settings = dict(estimate.settings) | dict(
        missing_samples=dict(m.missing_samples), gaps_reestimated=(
            "refill_impact_gaps" if estimate.settings.get("excitation") == "hammer" else "none"),
        gap_variance_rise_mean=cost.mean_rise, gap_variance_rise_max=rise,
        gap_variance_rise_max_at_hz=at_hz, gap_variance_rise_max_channel=m.channel_names[channel],
        gap_lines_lost_fraction=float(cost.lost.mean()), gap_lost_bands_hz=cost.lost_bands_hz())
    variance = np.asarray(estimate.H_variance) * ratio[:, None, :]
    return dataclasses.replace(estimate, H_variance=variance, settings=settings), cost


def summarize_findings(found: Sequence[Finding], channels: Sequence[str]) -> list[Finding]:
    """Name the channels of ``found`` (the estimator's ``outputs[k]``) and fold the findings of
    one kind repeated over more than two channels into one (the first one's text shown);
    findings without a channel are kept once each, in order of first appearance."""
    groups: dict[tuple[str, str | None], list[Finding]] = {}
    for f in found:
        whole = f.text if f.channel is None else None     # a finding of the whole estimate
        groups.setdefault((f.kind, whole), []).append(f.named(channels))
    out = []
    for (_, whole), items in groups.items():
        if whole is not None:
            out.append(items[0])
        elif len(items) <= 2:
            out += items
        else:
            names = ", ".join(f.channel_name or "" for f in items)
            out.append(Finding(items[0].kind, f"{len(items)} channels ({names}): "
                               f"{items[0].text} (first shown)", band_hz=items[0].band_hz,
                               values={**items[0].values, "channels": len(items)}))
    return out


def stabilized_variance(estimate: FrfEstimate, lines: int = 9) -> np.ndarray:
    """``H_variance`` with a running median over ``lines`` frequency lines.

    An averaged estimate's variance comes from the residual noise spectrum, which is
    smooth in truth but, from a few averages, as noisy as the FRF itself; weighting a fit
    by that raw estimate biases it (lines whose noise came out low count too much). Whole
    record (sweep) variances come from a smooth noise spectrum already and are kept.

    Parameters
    ----------
    estimate : FrfEstimate
        The FRF whose ``H_variance`` is smoothed.
    lines : int
        Width of the running median [frequency lines].

    Returns
    -------
    ndarray, shape of ``estimate.H``
        Smoothed variance of H [(output unit / input unit)^2].
    """
    if estimate.n_averages <= 1:
        return np.asarray(estimate.H_variance)
    return running_median(estimate.H_variance, lines)


def test_frf(m: Measurement, band_hz: tuple[float, float], excitation: str = "auto"
             ) -> tuple[str, FrfEstimate]:
    """The test's excitation type (classified from the force when "auto") and its FRF.

    Parameters
    ----------
    m : Measurement
        The test's aligned channels and inputs.
    band_hz : (float, float)
        Band of interest [Hz].
    excitation : str
        ``"auto"`` or one of ``EXCITATIONS``.

    Returns
    -------
    (str, FrfEstimate)
        The excitation type and the FRF estimate.
    """
    kind = classify_excitation(m.inputs[0], m.sample_rate_hz) if excitation == "auto" else excitation
    if kind not in EXCITATIONS:
        raise IdentificationError(f"{excitation=} must be 'auto' or one of {EXCITATIONS}")
    return kind, estimate_test_frf(m, kind, band_hz)
