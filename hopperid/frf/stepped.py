"""FRF of stepped-sine excitation by harmonic correlation at each step.

At each step the record is a sine at the step frequency once the transient of the step
change has died out. After ``max(settle_cycles / f, settle_s)`` of settling, an integer
number of cycles is fitted by least squares with ``a cos(w t) + b sin(w t) + c`` on every
channel; the complex amplitude is ``A = a - i b`` (so the signal is ``Re(A exp(i w t))``)
and ``H = A_y / A_x``. The fit residual gives the noise variance and from it the variance
of ``H``. The step schedule is given, or detected from the input (:func:`detect_steps`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hopperid.errors import IdentificationError, SignalError
from hopperid.frf._checks import as_input_output, as_signals, band_mask, warn_low_coherence
from hopperid.frf.result import FrfEstimate


@dataclass(frozen=True)
class StepSchedule:
    """Steps of a stepped-sine test, ordered by time.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_steps,)
        Excitation frequency of each step [Hz].
    start_samples, stop_samples : ndarray of int, shape (n_steps,)
        First sample and one past the last sample of each step.
    """

    frequency_hz: np.ndarray
    start_samples: np.ndarray
    stop_samples: np.ndarray


@dataclass(frozen=True)
class HarmonicFit:
    """Least-squares sine fit at one frequency, per channel.

    Attributes
    ----------
    amplitude : ndarray, complex, shape (n_channels,)
        ``A = a - i b`` for ``a cos(w t) + b sin(w t)``, ``t = 0`` at the fit's first sample.
    amplitude_variance : ndarray, shape (n_channels,)
        ``E|dA|^2`` from the residual variance [unit^2].
    residual_variance : ndarray, shape (n_channels,)
        Residual variance per sample [unit^2].
    """

    amplitude: np.ndarray
    amplitude_variance: np.ndarray
    residual_variance: np.ndarray


def harmonic_fit(signals: np.ndarray, sample_rate_hz: float, frequency_hz: float) -> HarmonicFit:
    """Fit ``a cos(2 pi f t) + b sin(2 pi f t) + c`` to each channel of ``signals``.

    Parameters
    ----------
    signals : array_like, shape (n_channels, n_samples)
        Records [any unit], more than 3 samples.
    sample_rate_hz : float
        Sampling rate [Hz].
    frequency_hz : float
        Fitted frequency [Hz].
    """
    y = as_signals(signals, "signals")
    if y.shape[1] <= 3:
        raise SignalError(f"a harmonic fit needs more than 3 samples; got {y.shape[1]}")
    phase = 2 * np.pi * frequency_hz * np.arange(y.shape[1]) / sample_rate_hz
    design = np.stack([np.cos(phase), np.sin(phase), np.ones_like(phase)], axis=1)
    coefficients, _, _, _ = np.linalg.lstsq(design, y.T, rcond=None)
    residual = y.T - design @ coefficients
    sigma2 = np.sum(residual**2, axis=0) / (y.shape[1] - 3)
    covariance = np.linalg.inv(design.T @ design)
    amplitude = coefficients[0] - 1j * coefficients[1]
    return HarmonicFit(amplitude, sigma2 * (covariance[0, 0] + covariance[1, 1]), sigma2)


def block_peak_frequencies(blocks: np.ndarray, sample_rate_hz: float, zero_padding: int = 1
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Dominant frequency of each block and its share of the block's power.

    Each block loses its mean, is Hann-windowed and transformed (``zero_padding`` times its
    length); the largest line between DC and Nyquist is refined by a parabola through the
    log power of it and its neighbours.

    Parameters
    ----------
    blocks : ndarray, shape (n_blocks, n_block)
        Equal blocks of one signal.
    sample_rate_hz : float
        Sampling rate [Hz].
    zero_padding : int
        Transform length over block length (finer lines for the parabola to refine).

    Returns
    -------
    frequency_hz : ndarray, shape (n_blocks,)
        Dominant frequency [Hz].
    share : ndarray, shape (n_blocks,)
        That line's power over the block's total power [-] (1 for a pure tone without
        leakage; meaningful with ``zero_padding=1``).
    """
    n_block = blocks.shape[1]
    n_fft = zero_padding * n_block
    centred = blocks - blocks.mean(axis=1, keepdims=True)
    power = np.abs(np.fft.rfft(centred * np.hanning(n_block), n_fft, axis=1)) ** 2
    k = np.clip(np.argmax(power[:, 1:-1], axis=1) + 1, 1, power.shape[1] - 2)
    a, b, c = (np.log(power[np.arange(k.size), k + d] + 1e-300) for d in (-1, 0, 1))
    offset = 0.5 * (a - c) / np.where(a - 2 * b + c == 0, -1.0, a - 2 * b + c)
    share = power.max(axis=1) / np.maximum(power.sum(axis=1), 1e-300)
    return (k + offset) * sample_rate_hz / n_fft, share


def _block_frequencies(x: np.ndarray, sample_rate_hz: float, n_block: int) -> np.ndarray:
    """Dominant frequency of each block [Hz] (8x zero padding); NaN for blocks under 1 % of
    the loudest block's RMS."""
    blocks = x[: x.size // n_block * n_block].reshape(-1, n_block)
    rms = np.sqrt(np.mean(blocks**2, axis=1))
    frequency, _ = block_peak_frequencies(blocks, sample_rate_hz, zero_padding=8)
    return np.where(rms > 0.01 * rms.max(), frequency, np.nan)


def _refine_frequency(
    x: np.ndarray, sample_rate_hz: float, guess_hz: float, half_width_hz: float
) -> float:
    """The frequency [Hz] within ``guess +- half_width`` whose sine fit leaves the least residual."""
    import scipy.optimize  # only stepped-sine records need it (~0.35 s to import)

    result = scipy.optimize.minimize_scalar(
        lambda f: float(harmonic_fit(x[np.newaxis], sample_rate_hz, f).residual_variance[0]),
        bounds=(guess_hz - half_width_hz, guess_hz + half_width_hz),
        method="bounded",
        options=dict(xatol=1e-7 * guess_hz),
    )
    return float(result.x)


def detect_steps(
    force: np.ndarray,
    sample_rate_hz: float,
    *,
    block_s: float = 0.5,
    relative_tolerance: float = 0.02,
    min_blocks: int = 3,
) -> StepSchedule:
    """Detect the steps of a stepped-sine input from its block-wise dominant frequency.

    Consecutive blocks whose frequencies agree within ``relative_tolerance`` form a step;
    steps of fewer than ``min_blocks`` blocks (transitions, silence) are left out. Each
    step's frequency is refined by a least-squares sine fit over the step after its first
    block.

    Parameters
    ----------
    force : array_like, shape (n_samples,)
        Excitation record [N].
    sample_rate_hz : float
        Sampling rate [Hz].
    block_s : float
        Block length [s]; the steps' boundaries are known to a block.
    relative_tolerance : float
        Largest relative frequency change inside a step [-].
    min_blocks : int
        Fewest blocks in a step.
    """
    x = np.ravel(force)
    n_block = int(round(block_s * sample_rate_hz))
    if not 8 <= n_block <= x.size:
        raise SignalError(f"{block_s=} gives {n_block} samples a block; need 8 to {x.size}")
    frequency = _block_frequencies(x, sample_rate_hz, n_block)
    groups: list[list[int]] = []
    for k, f in enumerate(frequency):
        if (
            np.isfinite(f)
            and groups
            and abs(f - np.mean(frequency[groups[-1]])) <= relative_tolerance * f
        ):
            groups[-1].append(k)
        elif np.isfinite(f):
            groups.append([k])
    steps = [g for g in groups if len(g) >= min_blocks]
    if not steps:
        raise IdentificationError(
            f"no step of {min_blocks} or more {block_s} s blocks found in the input"
        )
    starts = np.array([g[0] * n_block for g in steps])
    stops = np.array([(g[-1] + 1) * n_block for g in steps])
    refined = [
        _refine_frequency(
            x[s + n_block : e],
            sample_rate_hz,
            float(np.mean(frequency[g])),
            sample_rate_hz / n_block,
        )
        for g, s, e in zip(steps, starts, stops)
    ]
    return StepSchedule(np.asarray(refined), starts, stops)


def _fit_step(
    x: np.ndarray,
    y: np.ndarray,
    sample_rate_hz: float,
    step: tuple[float, int, int],
    settle: tuple[float, float],
) -> tuple[HarmonicFit, HarmonicFit, dict[str, Any]]:
    """Fit input and outputs over the integer cycles of one step after settling."""
    frequency, start, stop = step
    settle_cycles, settle_s = settle
    n_settle = int(np.ceil(max(settle_cycles / frequency, settle_s) * sample_rate_hz))
    period = sample_rate_hz / frequency
    cycles = int(np.floor((stop - start - n_settle) / period))
    if cycles < 1:
        raise IdentificationError(
            f"the step at {frequency:.4g} Hz (samples {start}-{stop}) is too short for "
            f"{n_settle} settling samples and one cycle"
        )
    first, n_fit = start + n_settle, int(np.floor(cycles * period + 1e-6))
    part = slice(first, first + n_fit)
    record = dict(
        settling_samples=n_settle,
        settling_cycles=n_settle / period,
        fitted_cycles=cycles,
        fitted_samples=n_fit,
        unused_samples=stop - start - n_settle - n_fit,
    )
    return (
        harmonic_fit(x[:, part], sample_rate_hz, frequency),
        harmonic_fit(y[:, part], sample_rate_hz, frequency),
        record,
    )


def _check_schedule(schedule: StepSchedule, n_samples: int) -> None:
    f = np.asarray(schedule.frequency_hz)
    if np.unique(f).size != f.size:
        raise IdentificationError(f"the step schedule repeats a frequency: {np.sort(f)} Hz")
    start, stop = np.asarray(schedule.start_samples), np.asarray(schedule.stop_samples)
    if np.any(start < 0) or np.any(stop > n_samples) or np.any(stop <= start):
        raise SignalError(f"step samples must satisfy 0 <= start < stop <= {n_samples=}")


def _steps_in_band(
    steps: list[tuple[float, int, int]], frequency_range_hz: tuple[float, float] | None
) -> tuple[list[tuple[float, int, int]], int]:
    """The steps whose frequency lies in the band, and how many were left out."""
    keep = band_mask(np.array([s[0] for s in steps]), frequency_range_hz)
    if not keep.any():
        raise IdentificationError(
            f"no step of the stepped sine lies in the band {frequency_range_hz} Hz "
            f"(steps at {min(s[0] for s in steps):.4g}-{max(s[0] for s in steps):.4g} Hz)"
        )
    return [s for s, k in zip(steps, keep) if k], int(np.sum(~keep))


def estimate_frf_stepped_sine(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    *,
    schedule: StepSchedule | None = None,
    settle_cycles: float = 10.0,
    settle_s: float = 0.0,
    min_coherence: float = 0.5,
    frequency_range_hz: tuple[float, float] | None = None,
    **detection: Any,
) -> FrfEstimate:
    """FRF at the steps of a stepped-sine test by harmonic correlation.

    Parameters
    ----------
    inputs : array_like, shape (1, n_samples)
        Excitation [input unit], e.g. force [N].
    outputs : array_like, shape (n_out, n_samples)
        Responses [output unit].
    sample_rate_hz : float
        Sampling rate [Hz].
    schedule : StepSchedule, optional
        The steps; default :func:`detect_steps` on the input with ``**detection``.
    settle_cycles, settle_s : float
        Settling left out at the start of each step: the longer of ``settle_cycles``
        cycles and ``settle_s`` seconds. A lightly damped mode rings for ``1 /
        (zeta omega)`` seconds whatever the step frequency, so give ``settle_s``.
    min_coherence : float
        Coherence ``|A_y|^2 / (|A_y|^2 + noise)`` below which a warning names the steps.
    frequency_range_hz : (float, float), optional
        Band [Hz]: steps outside it are not fitted (their count is recorded in
        ``settings["steps_outside_band"]``); no step inside it raises.

    Returns
    -------
    FrfEstimate
        One line per step, ascending in frequency; ``n_averages`` is the fewest cycles
        fitted at any step; ``settings["steps"]`` records each step's settling and fit.
    """
    x, y = as_input_output(inputs, outputs, sample_rate_hz)
    if x.shape[0] != 1:
        raise IdentificationError(f"stepped sine takes one input; got n_in={x.shape[0]}")
    given = schedule is not None
    schedule = schedule if given else detect_steps(x[0], sample_rate_hz, **detection)
    _check_schedule(schedule, x.shape[1])
    order = np.argsort(schedule.frequency_hz)
    steps = [
        (
            float(schedule.frequency_hz[k]),
            int(schedule.start_samples[k]),
            int(schedule.stop_samples[k]),
        )
        for k in order
    ]
    steps, outside = _steps_in_band(steps, frequency_range_hz)
    fits = [_fit_step(x, y, sample_rate_hz, step, (settle_cycles, settle_s)) for step in steps]
    a_x = np.array([fx.amplitude[0] for fx, _, _ in fits])
    var_x = np.array([fx.amplitude_variance[0] for fx, _, _ in fits])
    a_y = np.stack([fy.amplitude for _, fy, _ in fits], axis=-1)  # [out, step]
    var_y = np.stack([fy.amplitude_variance for _, fy, _ in fits], axis=-1)
    silent = np.abs(a_x) ** 2 <= var_x
    frequency_hz = np.array([s[0] for s in steps])
    if silent.any():
        raise IdentificationError(
            f"no excitation above the noise at the steps {frequency_hz[silent]} Hz"
        )
    h = a_y / a_x
    noise = var_y + np.abs(h) ** 2 * var_x
    coherence = np.abs(a_y) ** 2 / (np.abs(a_y) ** 2 + noise)
    warn_low_coherence(frequency_hz, coherence, np.ones(frequency_hz.size, bool), min_coherence)
    records = tuple(
        dict(frequency_hz=s[0], start_sample=s[1], stop_sample=s[2]) | r
        for s, (_, _, r) in zip(steps, fits)
    )
    settings = dict(
        excitation="stepped-sine",
        settle_cycles=settle_cycles,
        settle_s=settle_s,
        schedule="given" if given else "detected",
        detection=detection,
        min_coherence=min_coherence,
        frequency_range_hz=frequency_range_hz,
        steps_outside_band=outside,
        steps=records,
    )
    return FrfEstimate(
        frequency_hz,
        h[:, np.newaxis, :],
        coherence,
        min(r["fitted_cycles"] for r in records),
        (noise / (2.0 * np.abs(a_x) ** 2))[:, np.newaxis, :],
        "stepped-sine",
        "boxcar",
        settings,
    )
