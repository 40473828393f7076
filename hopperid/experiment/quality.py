"""Data-quality checks that need the model: warn only where there is something to do.

The FRF estimators know the data, not the structure: they flag every line of low coherence,
including channels and bands where the structure does not respond at all (a y channel
under an x excitation, the lines below the first mode), whose coherence is low by nature.
Here a low coherence counts only where the model expects a response: well above the
channel's own noise floor (the FRF variance of the line), or within :data:`NEAR_PEAK_DB`
of the channel's own modelled peak. There a low coherence means a loose sensor, a broken
cable, a rattle, or a response buried in sensor noise, and the warning says so once per test.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.findings import COHERENCE_WHERE_EXPECTED, FORCE_SCALE, LOW_COHERENCE, Finding, \
    as_finding, warn_finding
from hopperid.frf import FrfEstimate
from hopperid.frf._checks import contiguous_bands, describe_bands
from hopperid.model.lagrange import LinearModel
from hopperid.model.sensors import specific_force_frf
from hopperid.measurement.measurement import Measurement

#: Coherence below this on a line where a response is expected is a problem.
MIN_COHERENCE = 0.5
#: A response is expected where ``|H_model|^2 / H_variance`` exceeds this (the model's
#: response 3x the noise floor, an expected coherence of about 0.9).
EXPECTED_SNR = 10.0
#: Lines within this many dB of a channel's modelled peak carry its response [dB].
NEAR_PEAK_DB = 20.0
#: A channel whose modelled peak is this far below the largest channel's has no modelled
#: response (exact zeros up to round-off, e.g. y channels under an x excitation).
NO_RESPONSE = 1e-6
#: A channel is flagged when at least this many expected lines (and this fraction of
#: them) have a low coherence: a few isolated lines are the scatter of the estimate.
MIN_LINES, MIN_FRACTION = 5, 0.02

def expected_response(m: Measurement, estimate: FrfEstimate, lm: LinearModel) -> np.ndarray:
    """Lines where the model expects a response, ``[channel, f]`` (bool):
    :func:`expected_lines` of the test's modelled FRF and its FRF variance."""
    h_model = specific_force_frf(lm, estimate.frequency_hz, m.input_vectors, m.sensors)
    return expected_lines(h_model, estimate.H_variance)


def expected_lines(h_model: np.ndarray, variance: np.ndarray | None = None) -> np.ndarray:
    """Lines where the model expects a response, ``[channel, f]`` (bool).

    Parameters
    ----------
    h_model : ndarray, shape (n_channels, n_in, n_f)
        The model's FRFs of the channels [(m/s^2)/N].
    variance : ndarray, shape of ``h_model``, optional
        The measured FRF's variance [((m/s^2)/N)^2] (NaN or 0 where the force had no
        energy). A line is expected above the noise floor by :data:`EXPECTED_SNR`, or
        within :data:`NEAR_PEAK_DB` of the channel's peak on a channel the model moves at
        all and on a line with a usable variance. None (a universal file carries no
        variance): the lines near the peak alone.
    """
    h_model = np.abs(h_model)
    level = h_model.max(axis=1)                                       # [channel, f]
    peak = level.max(axis=1, keepdims=True)
    moves = peak > NO_RESPONSE * max(float(peak.max()), np.finfo(float).tiny)
    near_peak = moves & (level >= peak * 10 ** (-NEAR_PEAK_DB / 20))
    if variance is None:
        return near_peak
    variance = np.asarray(variance, dtype=float)
    usable = np.isfinite(variance) & (variance > 0)
    snr = np.max(h_model ** 2 / np.where(usable, variance, np.inf), axis=1)
    excited = np.any(usable, axis=1)
    return (snr > EXPECTED_SNR) | (near_peak & excited)


def coherence_warnings(m: Measurement, estimate: FrfEstimate, lm: LinearModel,
                       min_coherence: float = MIN_COHERENCE) -> list[str]:
    """One warning naming every channel whose coherence is low where a response is expected.

    Parameters
    ----------
    m : Measurement
        The test (sensors, references, channel names, sources).
    estimate : FrfEstimate
        Its FRF, with ``coherence`` ``[channel, f]`` and ``H_variance``.
    lm : LinearModel
        The model whose response says where a response is expected.
    min_coherence : float

    Returns
    -------
    list of str
        Empty, or one sentence: what is wrong (channels, lines, bands) and what to do.
    """
    expected = expected_response(m, estimate, lm)
    low = expected & (np.asarray(estimate.coherence) < min_coherence)
    f = np.asarray(estimate.frequency_hz)
    bad = [c for c in range(low.shape[0])
           if low[c].sum() >= max(MIN_LINES, MIN_FRACTION * expected[c].sum())]
    if not bad:
        return []
    parts = [f"{m.channel_names[c]} ({int(low[c].sum())} of {int(expected[c].sum())} lines, "
             f"{describe_bands(contiguous_bands(f, low[c]))})" for c in bad]
    return [f"{', '.join(m.sources)}: coherence below {min_coherence:g} where the model "
            f"expects a clear response, on {'; '.join(parts)}: the response is lost in noise "
            "or not linear there; check the sensor's mounting and cable, listen for "
            "rattles, and raise the excitation or the averages; the FRF there is "
            "unreliable"]


def screened_frf(m: Measurement, lm: LinearModel, band_hz: tuple[float, float],
                 excitation: str = "auto") -> tuple[str, FrfEstimate]:
    """:func:`~hopperid.measurement.frfs.test_frf` whose warnings are screened against the
    model (re-issued): the estimator's model-blind coherence findings become the
    model-aware one."""
    import warnings

    from hopperid.measurement.frfs import test_frf

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kind, estimate = test_frf(m, band_hz, excitation)
    for found in screened_findings([as_finding(w.message) for w in caught], m, estimate, lm):
        warn_finding(found)
    return kind, estimate


def screened_findings(found: Sequence[Finding], m: Measurement, estimate: FrfEstimate,
                      lm: LinearModel) -> tuple[Finding, ...]:
    """``found`` without the estimator's model-blind coherence findings
    (:data:`~hopperid.findings.LOW_COHERENCE`), with the model-aware one
    (:func:`coherence_warnings`) and the force-scale one (:func:`force_scale_findings`)."""
    kept = [f for f in found if f.kind != LOW_COHERENCE]
    aware = [Finding(COHERENCE_WHERE_EXPECTED, t) for t in coherence_warnings(m, estimate, lm)]
    return tuple(kept + aware + force_scale_findings(m, estimate, lm))


#: Measured / model FRF level beyond this factor (either way) questions the force's unit.
FORCE_SCALE_FACTOR = 2.0
#: Unit mistakes a log's level ratio points to: (ratio, what).
_FORCE_GUESSES = ((1000.0, "kN logged as N"), (1e-3, "mN logged as N"),
                  (4.448, "lbf logged as N"), (9.80665, "kgf logged as N"))


def level_ratio(h: np.ndarray, h_model: np.ndarray, expected: np.ndarray) -> float:
    """Measured FRF level over the model's: per channel the RMS ratio over the lines
    where the model expects a response, the median over the channels (nan if none).

    Parameters
    ----------
    h, h_model : ndarray, shape (n_channels, n_in, n_f)
        Measured and modelled FRFs of one kind (NaN where not measured).
    expected : ndarray of bool, shape (n_channels, n_f)
        The lines to compare (:func:`expected_lines`).
    """
    h, h_model = np.abs(np.asarray(h)), np.abs(h_model)
    use = expected[:, None, :] & np.isfinite(h)
    num = np.sum(np.where(use, h, 0.0) ** 2, axis=(1, 2))
    den = np.sum(np.where(use, h_model ** 2, 0.0), axis=(1, 2))
    used = den > 0
    return float(np.median(np.sqrt(num[used] / den[used]))) if used.any() else float("nan")


def frf_level_ratio(m: Measurement, estimate: FrfEstimate, lm: LinearModel) -> float:
    """The test's FRF level over the model's (:func:`level_ratio` over
    :func:`expected_lines`).

    The model's masses set the level of its FRFs (the mass line), its stiffnesses mainly
    where the peaks are; a force in the wrong unit scales every measured FRF alike, which
    the accelerometers' gravity check cannot see."""
    h_model = specific_force_frf(lm, estimate.frequency_hz, m.input_vectors, m.sensors)
    return level_ratio(estimate.H, h_model, expected_lines(h_model, estimate.H_variance))


def scale_finding(ratio: float, source: str, guesses: Sequence[tuple[float, str]],
                  suspect: str, checked: str = "") -> Finding | None:
    """A :data:`~hopperid.findings.FORCE_SCALE` finding when the measured FRFs are
    ``FORCE_SCALE_FACTOR`` times the model's or more (either way), else None.

    Parameters
    ----------
    ratio : float
        Measured over model level (:func:`level_ratio`); nan: no finding.
    source : str
        The log(s) or file(s).
    guesses : sequence of (float, str)
        Unit mistakes and the ratio each gives; the nearest within 1.5x is named.
    suspect : str
        What is likely wrong (``"the force's declared unit"``).
    checked : str, optional
        What was ruled out, appended to the sentence.
    """
    if not np.isfinite(ratio) or 1 / FORCE_SCALE_FACTOR <= ratio <= FORCE_SCALE_FACTOR:
        return None
    guess = min(guesses, key=lambda g: abs(np.log(ratio / g[0])))
    hint = f" ({guess[1]}?)" if abs(np.log(ratio / guess[0])) < np.log(1.5) else ""
    return Finding(FORCE_SCALE, f"the measured FRFs are {ratio:.3g} x the model's over the "
                   f"band (median over the channels): {suspect} is likely wrong{hint}, or "
                   f"the model's masses are{'; ' + checked if checked else ''}",
                   source=source, values={"ratio": ratio})


def force_scale_findings(m: Measurement, estimate: FrfEstimate, lm: LinearModel
                         ) -> list[Finding]:
    """One finding when the test's FRFs are ``FORCE_SCALE_FACTOR`` times the model's or
    more (either way): the force's declared unit, or the model's masses, is wrong."""
    found = scale_finding(frf_level_ratio(m, estimate, lm), ", ".join(m.sources),
                          _FORCE_GUESSES, "the force's declared unit",
                          "the accelerometers' units were checked against gravity")
    return [] if found is None else [found]
