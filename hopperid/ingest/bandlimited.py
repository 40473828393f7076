"""Band-limited reconstruction of a uniformly sampled stream: its missing samples filled
by Wiener (Kriging) interpolation from the stream's own spectrum, and fractional-sample
shifts by an exact FFT delay.

Linear interpolation of a 34 Hz resonance sampled at 200 Hz errs by half its amplitude
between samples; these methods keep the band-limited content a DAQ delivers.
"""

from __future__ import annotations

import numpy as np


#: Welch segment of the local spectrum behind a fill [samples] (at least twice the lags).
NPERSEG = 256


def autocorrelation(x: np.ndarray, known: np.ndarray, max_lag: int, nperseg: int = 512
                    ) -> np.ndarray:
    """Autocorrelation at lags ``0..max_lag`` [samples] from a Welch PSD of ``x``.

    Missing samples (``known`` False) are bridged linearly for the spectrum only.
    """
    from scipy.signal import welch  # 0.3 s to import: only when used

    idx = np.flatnonzero(known)
    bridged = np.interp(np.arange(x.size), idx, x[idx])
    n = min(max(nperseg, 2 * max_lag + 2), x.size)
    _, psd = welch(bridged, nperseg=n, return_onesided=False, detrend="constant",
                   scaling="density")
    return np.real(np.fft.ifft(psd))[: max_lag + 1]


def _gap_runs(known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    miss = np.flatnonzero(~known)
    if miss.size == 0:
        return miss, miss
    breaks = np.diff(miss) > 1
    return miss[np.r_[True, breaks]], miss[np.r_[breaks, True]] + 1


def fill_gaps(values: np.ndarray, known: np.ndarray, half_window: int = 32,
              context: int = 1024) -> np.ndarray:
    """Fill missing samples (``known`` False) of ``values[channel, sample]``.

    Each run of missing samples is the Wiener estimate from the known samples within
    ``half_window`` on either side, under the autocorrelation of the ``context`` samples
    around it (the local spectrum: a sweep's content moves): the linear estimate of least
    mean-square error for a signal with that spectrum.

    The defaults matter: with 16 neighbours and 256 samples of context, the fill of a
    clean force (a sweep's) erred by about 3 % of its RMS, far above its noise, and 0.2 %
    of dropped samples moved an update's damping parameters by 2-3 of their standard
    deviations; with 32 and 1024 by at most 0.6 (tests/acceptance/test_drops_acceptance.py).
    """
    known = np.asarray(known, bool)
    # the covariance model is that of a zero-mean signal (the PSD is detrended): an
    # offset (gravity on an accelerometer axis) must come off before the fill, or each
    # filled sample is pulled towards zero, an impulse of up to the offset
    mean = np.mean(values[:, known], axis=1, keepdims=True) if known.any() else 0.0
    out = np.array(values, dtype=float, copy=True) - mean
    starts, ends = _gap_runs(known)
    n = out.shape[1]
    for a, b in zip(starts, ends):
        lo, hi = max(0, a - half_window), min(n, b + half_window)
        j = np.arange(lo, hi)[known[lo:hi]]
        if j.size == 0:
            continue
        m = np.arange(a, b)
        c_lo, c_hi = max(0, a - context), min(n, b + context)
        lags = 2 * half_window + (b - a)
        for c in range(out.shape[0]):
            r = autocorrelation(out[c, c_lo:c_hi], known[c_lo:c_hi], lags, nperseg=NPERSEG)
            gram = r[np.abs(j[:, None] - j[None, :])]
            cross = r[np.abs(j[:, None] - m[None, :])]
            out[c, a:b] = out[c, j] @ np.linalg.lstsq(gram, cross, rcond=None)[0]
    filled = np.array(values, dtype=float, copy=True)
    filled[:, ~known] = (out + mean)[:, ~known]
    return filled


def fractional_delay(values: np.ndarray, shift: float) -> np.ndarray:
    """``values[channel, sample]`` evaluated ``shift`` samples later (band-limited, exact
    for content below Nyquist; the record is zero-padded to twice its length)."""
    n = values.shape[1]
    spectrum = np.fft.rfft(values, n=2 * n, axis=1)
    f = np.fft.rfftfreq(2 * n)
    return np.fft.irfft(spectrum * np.exp(2j * np.pi * f * shift), n=2 * n, axis=1)[:, :n]


def sinc_interpolate(values: np.ndarray, positions: np.ndarray, half_width: int = 16,
                     beta: float = 8.0) -> np.ndarray:
    """``values[channel, sample]`` at fractional sample ``positions`` (Kaiser-windowed sinc,
    ``2 * half_width`` taps; for slightly different rates, e.g. clock drift). Positions
    outside the record give NaN."""
    n = values.shape[1]
    base = np.floor(positions).astype(np.int64)
    taps = np.arange(-half_width + 1, half_width + 1)
    idx = base[:, None] + taps[None, :]                       # (n_out, taps)
    d = positions[:, None] - idx
    window = np.i0(beta * np.sqrt(np.clip(1 - (d / half_width) ** 2, 0, None))) / np.i0(beta)
    kernel = np.sinc(d) * window
    kernel /= kernel.sum(axis=1, keepdims=True)
    inside = (positions >= 0) & (positions <= n - 1)
    out = np.einsum("cok,ok->co", values[:, np.clip(idx, 0, n - 1)], kernel)
    out[:, ~inside] = np.nan
    return out
