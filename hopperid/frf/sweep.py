"""FRF of swept-sine (chirp) excitation: whole-record and synchronous estimates.

What the record must be
-----------------------
A sweep record is a *transient*: it starts at rest, the electromagnet sweeps, then stops,
and the record goes on in silence until the response has decayed into the noise. Then the
DFTs of input and output are samples of their Fourier transforms and ``H = Y / X`` holds
at every line with no window and no leakage (the linear convolution fits in the record).
A Hann-windowed Welch average of the same record smears each line over a band as wide
as the window's resolution and widens lightly damped peaks (see the tests).

- ``n_sweeps == 1``: one sweep. ``H = Y / X`` from
  :func:`~hopperid.frf.spectra.whole_record_spectra`. One record gives coherence 1 by
  construction, so the variance comes from a noise estimate: the output and input noise
  spectra ``Snn`` measured on a noise-only stretch (``noise_inputs`` / ``noise_outputs``
  recorded with the exciter off, or the last ``noise_tail_s`` seconds of the record, by
  default the second half of the silent tail after the excitation stops), so that
  ``E|dH|^2 = (Snn_y + |H|^2 Snn_x) / Gxx`` with ``Gxx`` the record's input periodogram.
  The noise is assumed stationary over the record.
- ``n_sweeps > 1``: the record is ``n_sweeps`` equal sub-records, each one complete sweep
  with its decay (the rig repeats the sweep). Their spectra are averaged synchronously
  (boxcar, no overlap) and the variance follows from the coherence (Bendat & Piersol)
  with ``n_sweeps`` averages; several inputs are then allowed (multi-input H1).

A warning says when a response has not decayed by the end of a (sub-)record or the input
is still exciting there: the estimate then carries leakage.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.frf._checks import (
    as_input_output,
    as_signals,
    band_mask,
    check_excitation,
    warn,
    warn_low_coherence,
)
from hopperid.frf.estimators import frf_from_spectra, h1, input_unexcited_lines
from hopperid.frf.result import FrfEstimate
from hopperid.frf.spectra import (
    SpectralMatrices,
    cross_spectral_matrices,
    power_spectral_density,
    whole_record_spectra,
)

#: Length of the moving RMS used to judge silence and decay [s].
ENVELOPE_S = 0.1
#: An input is silent where its moving RMS is below this fraction of its peak [-].
SILENCE_FRACTION = 0.05

#: A record's tail counts as ringing only when its 0.1 s RMS exceeds this many times the
#: channel's own noise floor (the 5th percentile of its 0.1 s RMS over the record): a tail
#: at the noise floor carries no leakage above the noise, and a channel that holds only
#: noise has nothing to leak.
NOISE_FLOOR_FACTOR = 2.0


def _moving_rms(signals: np.ndarray, n: int) -> np.ndarray:
    """RMS over consecutive blocks of ``n`` samples, ``[channel, block]``."""
    blocks = signals.shape[1] // n
    return np.sqrt(
        np.mean(signals[:, : blocks * n].reshape(signals.shape[0], blocks, n) ** 2, axis=2)
    )


def check_decay(
    signals: np.ndarray, sample_rate_hz: float, name: str, decay_tolerance: float,
    noise_floor: bool = True,
) -> list[int]:
    """Warn for each channel still ringing or loud at the end of the record; return them.

    A channel is flagged when the RMS of its last 0.1 s exceeds ``decay_tolerance`` of its
    largest 0.1 s RMS and, in addition, either is still decaying (the first half of the
    last second is more than 10 % louder than the second half) or exceeds
    :data:`SILENCE_FRACTION` of the peak, and the tail stands above the channel's own noise
    floor (:data:`NOISE_FLOOR_FACTOR`; with ``noise_floor``, for responses: an input's
    constant-amplitude sweep has no floor below its level). A stationary noise floor above
    the tolerance, or a channel that holds only noise, is thus not taken for ringing.
    """
    n = max(int(round(ENVELOPE_S * sample_rate_hz)), 1)
    envelope = _moving_rms(signals, n)
    if envelope.shape[1] < 4:
        return []
    ratio = envelope[:, -1] / np.maximum(envelope.max(axis=1), np.finfo(float).tiny)
    last = envelope[:, -max(int(round(1.0 / ENVELOPE_S)) // 2 * 2, 2) :]
    half = last.shape[1] // 2
    decaying = np.mean(last[:, :half], axis=1) > 1.1 * np.mean(last[:, half:], axis=1)
    floor = np.percentile(envelope, 5, axis=1)
    above_noise = envelope[:, -1] > NOISE_FLOOR_FACTOR * floor if noise_floor else True
    flagged = (ratio > decay_tolerance) & (decaying | (ratio > SILENCE_FRACTION)) & above_noise
    for channel in np.flatnonzero(flagged):
        warn(
            f"{name}[{channel}]: RMS over the last {ENVELOPE_S} s is {100 * ratio[channel]:.2g} % "
            f"of its peak (> {100 * decay_tolerance:.2g} %): a sweep record must end in "
            "silence, after the response has decayed; the estimate carries leakage"
        )
    return [int(c) for c in np.flatnonzero(flagged)]


def silent_tail_start(
    inputs: np.ndarray, sample_rate_hz: float, silence_fraction: float = SILENCE_FRACTION
) -> int:
    """First sample after which every input's 0.1 s RMS stays below ``silence_fraction``
    of its peak (the end of the excitation); the record length if the input never stops."""
    n = max(int(round(ENVELOPE_S * sample_rate_hz)), 1)
    envelope = _moving_rms(inputs, n)
    loud = np.any(envelope > silence_fraction * envelope.max(axis=1, keepdims=True), axis=0)
    last_loud = int(np.flatnonzero(loud)[-1]) if loud.any() else -1
    return min((last_loud + 1) * n, inputs.shape[1])


def _noise_record(
    x: np.ndarray,
    y: np.ndarray,
    sample_rate_hz: float,
    noise_tail_s: float | None,
    noise_inputs: np.ndarray | None,
    noise_outputs: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Return the noise-only input and output records and how they were chosen."""
    if noise_outputs is not None:
        ny = as_signals(noise_outputs, "noise_outputs")
        nx = (
            np.zeros((x.shape[0], ny.shape[1]))
            if noise_inputs is None
            else as_signals(noise_inputs, "noise_inputs")
        )
        return nx, ny, dict(noise_source="separate record", noise_samples=ny.shape[1])
    if noise_tail_s is None:
        start = silent_tail_start(x, sample_rate_hz)
        start += (x.shape[1] - start) // 2
        source = "second half of the silent tail"
    else:
        start = x.shape[1] - int(round(noise_tail_s * sample_rate_hz))
        source = f"last {noise_tail_s} s of the record"
    n_noise = x.shape[1] - start
    if n_noise < max(int(sample_rate_hz), 16):
        raise IdentificationError(
            f"the noise stretch ({source}) has {n_noise} samples, fewer than 1 s: record more "
            "silence after the sweep, or give noise_tail_s or noise_outputs"
        )
    return (
        x[:, start:],
        y[:, start:],
        dict(noise_source=source, noise_start_sample=start, noise_samples=n_noise),
    )


def _noise_spectra(
    noise: np.ndarray, sample_rate_hz: float, frequency_hz: np.ndarray
) -> np.ndarray:
    """Welch (Hann, 1 s segments) noise PSD, linearly interpolated onto ``frequency_hz``."""
    nperseg = min(noise.shape[1], int(sample_rate_hz))
    f, psd = power_spectral_density(noise, sample_rate_hz, nperseg=nperseg, detrend="constant")
    return np.stack([np.interp(frequency_hz, f, channel) for channel in psd])


def _lines(spectra: SpectralMatrices, keep: np.ndarray) -> SpectralMatrices:
    """The spectral matrices on the lines ``keep`` only."""
    return dataclasses.replace(spectra, frequency_hz=spectra.frequency_hz[keep],
                               Gxx=spectra.Gxx[..., keep], Gyx=spectra.Gyx[..., keep],
                               Gyy=spectra.Gyy[..., keep])


def _whole_record_variance(
    spectra: SpectralMatrices,
    h: np.ndarray,
    snn_x: np.ndarray,
    snn_y: np.ndarray,
    unexcited: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(H_variance, coherence)`` of a single-input ratio estimate from noise spectra."""
    gxx = np.real(spectra.Gxx[0, 0])
    noise = snn_y + np.abs(h[:, 0, :]) ** 2 * snn_x[0]  # [out, f]
    with np.errstate(divide="ignore", invalid="ignore"):
        variance = (noise / (2.0 * gxx))[:, np.newaxis, :]
        signal = np.abs(h[:, 0, :]) ** 2 * gxx
        coherence = np.nan_to_num(signal / (signal + noise), nan=0.0)
    variance[..., unexcited] = np.inf
    coherence[:, unexcited] = 0.0
    return variance, coherence


def _single_sweep(
    x: np.ndarray,
    y: np.ndarray,
    sample_rate_hz: float,
    noise: dict[str, Any],
    options: dict[str, Any],
) -> FrfEstimate:
    """Whole-record ``Y / X`` with a noise-based variance (one input)."""
    if x.shape[0] != 1:
        raise IdentificationError(
            f"a single sweep record cannot separate {x.shape[0]} simultaneous inputs: give "
            "n_sweeps > n_in repeated sweeps, or merge separate tests with merge_references"
        )
    nx, ny, chosen = _noise_record(x, y, sample_rate_hz, **noise)
    spectra = whole_record_spectra(x, y, sample_rate_hz)
    floor_db, band = options["excitation_floor_db"], options["frequency_range_hz"]
    unexcited = input_unexcited_lines(spectra, floor_db)
    check_excitation(spectra.frequency_hz, unexcited, band, floor_db)
    keep = band_mask(spectra.frequency_hz, band)
    n_outside = int((~keep).sum())
    # every later step is line by line: only the band's lines are formed (a long record's
    # whole-record spectra are most of identify's memory otherwise)
    spectra, unexcited = _lines(spectra, keep), unexcited[keep]
    h = h1(spectra, unexcited)
    snn_x = _noise_spectra(nx, sample_rate_hz, spectra.frequency_hz)
    snn_y = _noise_spectra(ny, sample_rate_hz, spectra.frequency_hz)
    variance, coherence = _whole_record_variance(spectra, h, snn_x, snn_y, unexcited)
    warn_low_coherence(spectra.frequency_hz, coherence, ~unexcited, options["min_coherence"])
    settings = (
        dict(spectra.settings)
        | chosen
        | options
        | dict(
            excitation="chirp",
            n_sweeps=1,
            n_lines_outside_range=n_outside,
            n_lines_unexcited=int(unexcited.sum()),
            variance_from="noise spectra",
        )
    )
    return FrfEstimate(
        spectra.frequency_hz,
        h,
        coherence,
        1,
        variance,
        "whole-record",
        "boxcar",
        settings,
    )


def estimate_frf_sweep(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    *,
    n_sweeps: int = 1,
    noise_tail_s: float | None = None,
    noise_inputs: np.ndarray | None = None,
    noise_outputs: np.ndarray | None = None,
    decay_tolerance: float = 0.01,
    frequency_range_hz: tuple[float, float] | None = None,
    excitation_floor_db: float = -60.0,
    min_coherence: float = 0.5,
) -> FrfEstimate:
    """FRF of a swept-sine record, with no window smearing (see the module notes).

    Parameters
    ----------
    inputs : array_like, shape (n_in, n_samples)
        Excitation [input unit], e.g. electromagnet force [N]; starts and ends at rest.
    outputs : array_like, shape (n_out, n_samples)
        Responses [output unit], e.g. acceleration [m/s^2].
    sample_rate_hz : float
        Sampling rate [Hz].
    n_sweeps : int
        Number of identical sweeps in the record, each in one of ``n_sweeps`` equal
        sub-records with its decay. 1: whole-record ratio with noise-based variance.
    noise_tail_s : float, optional
        Length [s] of the noise-only end of the record (single sweep); default the
        second half of the silent tail after the input stops.
    noise_inputs, noise_outputs : array_like, optional
        A separate noise-only record (exciter off), used instead of the tail.
    decay_tolerance : float
        Largest end-of-record output RMS, as a fraction of the peak RMS, before a leakage
        warning if the output is still decaying there (see :func:`check_decay`) [-]. The
        inputs must end below :data:`SILENCE_FRACTION` of their peak.
    frequency_range_hz, excitation_floor_db, min_coherence
        As :func:`~hopperid.frf.estimators.frf_from_spectra`.

    Returns
    -------
    FrfEstimate
        ``estimator`` is "whole-record" (one sweep) or "H1" (synchronous average).
    """
    x, y = as_input_output(inputs, outputs, sample_rate_hz)
    if not (isinstance(n_sweeps, (int, np.integer)) and n_sweeps >= 1):
        raise IdentificationError(f"{n_sweeps=} must be a positive integer")
    options = dict(
        frequency_range_hz=frequency_range_hz,
        excitation_floor_db=excitation_floor_db,
        min_coherence=min_coherence,
    )
    if n_sweeps == 1:
        check_decay(y, sample_rate_hz, "outputs", decay_tolerance)
        check_decay(x, sample_rate_hz, "inputs", SILENCE_FRACTION, noise_floor=False)
        noise = dict(
            noise_tail_s=noise_tail_s, noise_inputs=noise_inputs, noise_outputs=noise_outputs
        )
        return _single_sweep(
            x, y, sample_rate_hz, noise, options | dict(decay_tolerance=decay_tolerance)
        )
    return _synchronous_sweeps(x, y, sample_rate_hz, n_sweeps, decay_tolerance, options)


def _synchronous_sweeps(
    x: np.ndarray,
    y: np.ndarray,
    sample_rate_hz: float,
    n_sweeps: int,
    decay_tolerance: float,
    options: dict,
) -> FrfEstimate:
    """Average ``n_sweeps`` equal sub-records (boxcar, no overlap) into an H1 estimate."""
    nperseg = x.shape[1] // n_sweeps
    if nperseg <= x.shape[0]:
        raise IdentificationError(f"{n_sweeps=} leaves sub-records of {nperseg} samples")
    for k in range(n_sweeps):
        part = slice(k * nperseg, (k + 1) * nperseg)
        check_decay(y[:, part], sample_rate_hz, f"outputs (sweep {k})", decay_tolerance)
    spectra = cross_spectral_matrices(
        x, y, sample_rate_hz, nperseg=nperseg, noverlap=0, window="boxcar", detrend=False
    )
    extra = dict(
        excitation="chirp",
        n_sweeps=n_sweeps,
        decay_tolerance=decay_tolerance,
        variance_from="coherence",
    )
    return frf_from_spectra(spectra, "H1", settings=extra, **options)
