"""Excitation signals of the virtual rig: chirp, stepped sine, band-limited random, impacts.

Every function is pure: sample times [s] (or a sample count) and settings in, force
samples [N] out, shape ``(samples,)``. Forces are zero before ``t = 0``; the rig evaluates
them on its oversampled grid, and the model's exact first-order-hold simulation sees them
as linear between those samples.

- Chirp (:func:`chirp_force`): ``A sin(phi(t))`` with the instantaneous frequency going
  from ``f0`` to ``f1`` over ``sweep_s``, linearly or logarithmically, with half-cosine
  tapers of ``taper_s`` at both ends, then silence (the quiet tail in which the response
  decays; its length is chosen by :func:`hopperid.rig.simulate.decay_time_s`).
- Stepped sine (:func:`stepped_sine_schedule`, :func:`stepped_sine_force`): one sine per
  step, phase-continuous across steps, a settle part then an integer number of measure
  cycles.
- Random (:func:`random_force`): Gaussian noise with a flat spectrum inside a band and
  none outside (brick-wall in the DFT of the whole record), scaled to an RMS.
- Impacts (:func:`impact_force`): half-sine or haversine pulses of ``pulse_s``.
- Operating (:func:`harmonic_force`): a running machine's lines, a sum of sines at the
  integer multiples of an operating frequency (the electromagnet pulls with the square of
  its current, so a pulsed drive gives its frequency and the multiples).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.fft

CHIRP_METHODS = ("linear", "log")
PULSE_SHAPES = ("half-sine", "haversine")


def _check_band(f0_hz: float, f1_hz: float, name: str = "band") -> None:
    if not (0.0 < f0_hz and 0.0 < f1_hz and f0_hz != f1_hz):
        raise ValueError(f"{name} ({f0_hz:g}, {f1_hz:g}) Hz must be two different positive frequencies")


def chirp_phase(time_s: np.ndarray, f0_hz: float, f1_hz: float, sweep_s: float,
                method: str = "linear") -> np.ndarray:
    """Phase [rad] of a chirp whose frequency goes from ``f0_hz`` to ``f1_hz`` in ``sweep_s``.

    Linear: ``f(t) = f0 + (f1 - f0) t / T``; log: ``f(t) = f0 (f1 / f0)^(t / T)``. The
    phase is 0 at ``t = 0``.
    """
    _check_band(f0_hz, f1_hz)
    if method not in CHIRP_METHODS:
        raise ValueError(f"{method=} must be one of {', '.join(CHIRP_METHODS)}")
    t = np.asarray(time_s, dtype=float)
    if method == "linear":
        return 2 * np.pi * (f0_hz * t + 0.5 * (f1_hz - f0_hz) / sweep_s * t ** 2)
    k = np.log(f1_hz / f0_hz) / sweep_s
    return 2 * np.pi * f0_hz * np.expm1(k * t) / k


def _taper(time_s: np.ndarray, start_s: float, stop_s: float, taper_s: float) -> np.ndarray:
    """1 inside ``[start_s + taper_s, stop_s - taper_s]``, half-cosine ramps, 0 outside."""
    t = np.asarray(time_s, dtype=float)
    if taper_s <= 0:
        return ((t >= start_s) & (t <= stop_s)).astype(float)
    rise = np.clip((t - start_s) / taper_s, 0.0, 1.0)
    fall = np.clip((stop_s - t) / taper_s, 0.0, 1.0)
    return 0.5 * (1 - np.cos(np.pi * rise)) * 0.5 * (1 - np.cos(np.pi * fall))


def chirp_force(time_s: np.ndarray, f0_hz: float, f1_hz: float, sweep_s: float,
                amplitude_n: float, method: str = "linear", taper_s: float = 0.1) -> np.ndarray:
    """A tapered chirp of amplitude ``amplitude_n`` [N] over ``[0, sweep_s]``, zero after.

    Parameters
    ----------
    time_s : ndarray, shape (samples,)
        Sample times [s].
    f0_hz, f1_hz : float
        Start and end frequency [Hz].
    sweep_s : float
        Sweep duration [s]; the force is zero outside ``[0, sweep_s]``.
    amplitude_n : float
        Amplitude [N].
    method : {"linear", "log"}
    taper_s : float
        Length of the half-cosine ramps at both ends [s].
    """
    if sweep_s <= 2 * taper_s:
        raise ValueError(f"{sweep_s=} must exceed twice {taper_s=}")
    t = np.asarray(time_s, dtype=float)
    inside = np.clip(t, 0.0, sweep_s)
    return amplitude_n * _taper(t, 0.0, sweep_s, taper_s) * np.sin(
        chirp_phase(inside, f0_hz, f1_hz, sweep_s, method))


@dataclass(frozen=True)
class SteppedSine:
    """A stepped-sine schedule.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_steps,)
        Frequency of each step [Hz].
    start_s, stop_s : ndarray, shape (n_steps,)
        Start and end of each step [s].
    settle_s : ndarray, shape (n_steps,)
        Settling time at the start of each step [s]; the rest is ``measure_cycles`` whole
        cycles.
    measure_cycles : int
    """

    frequency_hz: np.ndarray
    start_s: np.ndarray
    stop_s: np.ndarray
    settle_s: np.ndarray
    measure_cycles: int


def stepped_sine_schedule(band_hz: tuple[float, float], duration_s: float, n_steps: int = 20,
                          measure_cycles: int = 20, spacing: str = "log") -> SteppedSine:
    """Steps log- (or linearly) spaced over ``band_hz`` filling ``duration_s``.

    Each step lasts ``settle + measure_cycles / f``; the settle time is the same for every
    step, the remainder of ``duration_s`` shared out equally.

    Raises
    ------
    ValueError
        The measure cycles alone do not fit in ``duration_s``.
    """
    _check_band(*band_hz)
    if n_steps < 1 or measure_cycles < 1:
        raise ValueError(f"{n_steps=} and {measure_cycles=} must be >= 1")
    lo, hi = band_hz
    f = np.geomspace(lo, hi, n_steps) if spacing == "log" else np.linspace(lo, hi, n_steps)
    measure = measure_cycles / f
    settle = (duration_s - measure.sum()) / n_steps
    if settle <= 0:
        raise ValueError(f"{n_steps} steps of {measure_cycles} cycles over {lo:g}-{hi:g} Hz need "
                         f"{measure.sum():.1f} s of measuring alone; duration_s={duration_s:g}")
    length = settle + measure
    stop = np.cumsum(length)
    return SteppedSine(f, stop - length, stop, np.full(n_steps, settle), measure_cycles)


def stepped_sine_force(time_s: np.ndarray, schedule: SteppedSine, amplitude_n: float) -> np.ndarray:
    """Phase-continuous sine steps of ``schedule`` at amplitude ``amplitude_n`` [N].

    Zero before the first and after the last step.
    """
    t = np.asarray(time_s, dtype=float)
    step = np.searchsorted(schedule.stop_s, t, side="right")
    inside = (t >= 0) & (step < len(schedule.frequency_hz))
    k = np.minimum(step, len(schedule.frequency_hz) - 1)
    lengths = schedule.stop_s - schedule.start_s
    phase0 = np.concatenate([[0.0], np.cumsum(2 * np.pi * schedule.frequency_hz * lengths)[:-1]])
    phase = phase0[k] + 2 * np.pi * schedule.frequency_hz[k] * (t - schedule.start_s[k])
    return np.where(inside, amplitude_n * np.sin(phase), 0.0)


def random_force(samples: int, sample_rate_hz: float, band_hz: tuple[float, float],
                 rms_n: float, rng: np.random.Generator) -> np.ndarray:
    """Band-limited Gaussian noise of RMS ``rms_n`` [N], flat inside ``band_hz`` [Hz].

    White noise from ``rng`` is transformed, every DFT line outside the band zeroed,
    and transformed back; the result is scaled to the RMS asked for. (scipy's FFTs: the
    same values as numpy's, twice as fast at lengths of large prime factors, such as the
    rig's ``duration x fast rate + 1``.)
    """
    _check_band(*band_hz)
    spectrum = scipy.fft.rfft(rng.standard_normal(samples))
    f = np.fft.rfftfreq(samples, 1.0 / sample_rate_hz)
    spectrum[(f < min(band_hz)) | (f > max(band_hz))] = 0.0
    x = scipy.fft.irfft(spectrum, samples)
    return rms_n * x / np.sqrt(np.mean(x ** 2))


def pulse(time_s: np.ndarray, onset_s: float, pulse_s: float, peak_n: float,
          shape: str = "half-sine") -> np.ndarray:
    """One impact pulse of length ``pulse_s`` [s] and peak ``peak_n`` [N] from ``onset_s``.

    ``"half-sine"``: ``sin(pi tau)``; ``"haversine"``: ``sin^2(pi tau)`` (smooth start and
    end), ``tau = (t - onset) / pulse_s`` in [0, 1].
    """
    if shape not in PULSE_SHAPES:
        raise ValueError(f"{shape=} must be one of {', '.join(PULSE_SHAPES)}")
    tau = (np.asarray(time_s, dtype=float) - onset_s) / pulse_s
    inside = (tau > 0) & (tau < 1)
    s = np.sin(np.pi * np.where(inside, tau, 0.0))
    return peak_n * np.where(inside, s if shape == "half-sine" else s ** 2, 0.0)


def impact_force(time_s: np.ndarray, onsets_s: Sequence[float], peaks_n: Sequence[float],
                 pulse_s: float = 0.003, shape: str = "half-sine") -> np.ndarray:
    """A train of impact pulses, one per onset [s] with its peak force [N]."""
    if len(onsets_s) != len(peaks_n):
        raise ValueError(f"{len(onsets_s)} onsets but {len(peaks_n)} peaks")
    out = np.zeros(np.shape(time_s))
    for onset, peak in zip(onsets_s, peaks_n):
        out += pulse(time_s, onset, pulse_s, peak, shape)
    return out


def harmonic_force(time_s: np.ndarray, operating_hz: float, amplitudes_n: Sequence[float],
                   rng: np.random.Generator) -> np.ndarray:
    """Sines at ``k * operating_hz`` [Hz], ``k = 1, 2, ...``, of ``amplitudes_n[k - 1]`` [N].

    Each line has a random phase (from ``rng``); the force is zero before ``t = 0``.
    """
    if not operating_hz > 0:
        raise ValueError(f"{operating_hz=} must be > 0")
    t = np.asarray(time_s, dtype=float)
    phases = rng.uniform(0.0, 2 * np.pi, size=len(amplitudes_n))
    out = sum(a * np.sin(2 * np.pi * (k + 1) * operating_hz * t + p)
              for k, (a, p) in enumerate(zip(amplitudes_n, phases)))
    return np.where(t >= 0, out, 0.0)
