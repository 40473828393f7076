"""The one cross-spectral core of the FRF stage.

Every estimate in :mod:`hopperid.frf` is built from :func:`segment_spectra` (windowed FFTs
of segments) and :func:`average_spectral_matrices` (their averaged products), composed by
:func:`cross_spectral_matrices` (Welch) and :func:`whole_record_spectra` (one segment, no
window). :func:`power_spectral_density` and :func:`cross_spectral_density` are thin views of
the same core, as ``scipy.signal.welch`` is ``csd(x, x)``.

Conventions
-----------
One-sided spectral densities [unit^2/Hz]: the integral of ``Gxx[i, i, f]`` over
``frequency_hz`` is the variance of ``inputs[i]`` (Parseval). With ``X``, ``Y`` the segment
FFTs, ``Gxx[i, j] = E[X_i conj(X_j)]`` and ``Gyx[o, i] = E[Y_o conj(X_i)]``, so that
``Y = H X`` gives ``Gyx = H Gxx`` and ``scipy.signal.csd(x_i, y_o)`` equals ``Gyx[o, i]``.

References
----------
J. S. Bendat, A. G. Piersol, *Random Data*, 4th ed., Wiley, 2010, ch. 11.
P. D. Welch, "The use of the fast Fourier transform for the estimation of power spectra",
IEEE Trans. Audio Electroacoust. 15 (1967) 70-73.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from hopperid.errors import SignalError
from hopperid.frf._checks import as_input_output, as_signals


@dataclass(frozen=True)
class SegmentSpectra:
    """Windowed FFTs of the segments of a record.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        One-sided frequency lines [Hz].
    ffts : ndarray, shape (n_segments, n_channels, n_freq)
        FFTs of the detrended, windowed segments [unit * sample].
    density_scale : ndarray, shape (n_freq,)
        Factor turning ``|FFT|^2`` into a one-sided density [1/Hz]: ``2 / (fs sum(w^2))``,
        not doubled at 0 Hz and at the Nyquist line.
    window : ndarray, shape (nperseg,)
        The window applied to every segment.
    noverlap : int
        Samples shared by neighbouring segments.
    """

    frequency_hz: np.ndarray
    ffts: np.ndarray
    density_scale: np.ndarray
    window: np.ndarray
    noverlap: int


@dataclass(frozen=True)
class SpectralMatrices:
    """Averaged auto- and cross-spectral matrices of inputs and outputs.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Frequency lines [Hz].
    Gxx : ndarray, shape (n_in, n_in, n_freq)
        Input spectral matrix ``E[X_i conj(X_j)]`` [input unit^2/Hz].
    Gyx : ndarray, shape (n_out, n_in, n_freq)
        Output-input cross spectra ``E[Y_o conj(X_i)]`` [output unit * input unit/Hz].
    Gyy : ndarray, shape (n_out, n_freq)
        Output autospectra (the diagonal of the output matrix) [output unit^2/Hz], real.
    n_averages : int
        Number of segments averaged.
    effective_averages : float
        Number of statistically independent averages equivalent to the overlapped segments
        (Welch 1967, eq. 9 with the window's overlap correlation); the variance formulas
        use it.
    window : str
        Name of the window ("hann", "boxcar", "custom", ...).
    settings : Mapping
        What was used: ``nperseg``, ``noverlap``, ``detrend``, ``n_samples_unused``.
    """

    frequency_hz: np.ndarray
    Gxx: np.ndarray
    Gyx: np.ndarray
    Gyy: np.ndarray
    n_averages: int
    effective_averages: float
    window: str
    settings: Mapping[str, Any] = field(default_factory=dict)


def _window_array(window: str | tuple | np.ndarray, nperseg: int) -> tuple[np.ndarray, str]:
    """Return the window samples and its name (``"custom"`` for an array)."""
    if isinstance(window, np.ndarray) or isinstance(window, list):
        samples = np.asarray(window, dtype=float)
        if samples.shape != (nperseg,):
            raise SignalError(f"window has shape {samples.shape}; it must be ({nperseg=},)")
        return samples, "custom"
    name = window if isinstance(window, str) else str(window[0])
    if isinstance(window, str) and window in ("hann", "boxcar"):
        return _periodic_window(window, nperseg), name
    import scipy.signal  # other windows; 0.5 s to import, so not for the common ones

    return scipy.signal.get_window(window, nperseg, fftbins=True), name


def _periodic_window(name: str, nperseg: int) -> np.ndarray:
    """The periodic Hann or boxcar window, computed as ``scipy.signal.get_window`` does
    (the same samples, bit for bit), without importing scipy.signal."""
    if name == "boxcar" or nperseg == 1:
        return np.ones(nperseg)
    fac = np.linspace(-np.pi, np.pi, nperseg + 1)
    w = np.zeros(nperseg + 1)
    for k in range(2):
        w += 0.5 * np.cos(k * fac)
    return w[:-1]


def _detrend(segments: np.ndarray, kind: str | bool) -> np.ndarray:
    """``scipy.signal.detrend(segments, axis=-1, type=kind)``; "constant" with numpy."""
    if kind == "constant":
        return segments - np.mean(segments, axis=-1, keepdims=True)
    import scipy.signal

    return scipy.signal.detrend(segments, axis=-1, type=kind)


def _check_segmenting(n: int, nperseg: int, noverlap: int) -> None:
    if not 0 < nperseg <= n:
        raise SignalError(f"{nperseg=} must be > 0 and <= {n=} (the record length in samples)")
    if not 0 <= noverlap < nperseg:
        raise SignalError(f"{noverlap=} must be >= 0 and < {nperseg=}")


def segment_spectra(
    signals: np.ndarray,
    sample_rate_hz: float,
    *,
    nperseg: int,
    noverlap: int = 0,
    window: str | tuple | np.ndarray = "hann",
    detrend: str | bool = "constant",
) -> SegmentSpectra:
    """Cut ``signals[channel, sample]`` into segments, detrend, window and FFT them.

    Parameters
    ----------
    signals : array_like, shape (n_channels, n_samples)
        Records [any unit].
    sample_rate_hz : float
        Sampling rate [Hz].
    nperseg : int
        Segment length [samples].
    noverlap : int
        Overlap of neighbouring segments [samples].
    window : str, tuple or array_like
        A ``scipy.signal.get_window`` name (periodic) or the window samples.
    detrend : {"constant", "linear", False}
        Detrending of each segment before windowing.

    Returns
    -------
    SegmentSpectra
        The FFTs ``[segment, channel, frequency]``; the ``n - nperseg`` modulo ``step``
        trailing samples not covered by a segment are left out (counted by callers).
    """
    x = as_signals(signals, "signals")
    _check_segmenting(x.shape[1], nperseg, noverlap)
    taper, _ = _window_array(window, nperseg)
    step = nperseg - noverlap
    n_segments = (x.shape[1] - nperseg) // step + 1
    views = np.lib.stride_tricks.sliding_window_view(x, nperseg, axis=-1)[:, ::step]
    segments = np.swapaxes(views[:, :n_segments], 0, 1)
    if detrend:
        segments = _detrend(segments, detrend)
    ffts = np.fft.rfft(segments * taper, axis=-1)
    frequency_hz = np.fft.rfftfreq(nperseg, d=1.0 / sample_rate_hz)
    return SegmentSpectra(frequency_hz, ffts, density_scale(taper, sample_rate_hz), taper, noverlap)


def density_scale(window: np.ndarray, sample_rate_hz: float) -> np.ndarray:
    """One-sided density factor ``2 / (fs sum(w^2))`` per rfft line [1/Hz], not doubled at
    0 Hz and (even lengths) at the Nyquist line."""
    n = window.size
    scale = np.full(n // 2 + 1, 2.0 / (sample_rate_hz * float(np.sum(window**2))))
    scale[0] /= 2.0
    if n % 2 == 0:
        scale[-1] /= 2.0
    return scale


def effective_averages(window: np.ndarray, noverlap: int, n_segments: int) -> float:
    """Return the number of independent averages equivalent to overlapped segments.

    Welch (1967): ``var ratio = (1/K) [1 + 2 sum_j (1 - j/K) rho(j)^2]`` with
    ``rho(j) = sum w[n] w[n + j D] / sum w^2`` for segment step ``D``; the result is the
    inverse of that ratio (``K`` for non-overlapping segments).
    """
    step = window.size - noverlap
    energy = float(np.sum(window**2))
    total = 1.0
    for lag in range(1, n_segments):
        shift = lag * step
        if shift >= window.size:
            break
        rho = float(np.sum(window[: window.size - shift] * window[shift:])) / energy
        total += 2.0 * (1.0 - lag / n_segments) * rho**2
    return n_segments / total


def average_spectral_matrices(
    inputs: SegmentSpectra, outputs: SegmentSpectra, *, window_name: str, settings: Mapping
) -> SpectralMatrices:
    """Average the products of input and output segment FFTs into spectral matrices.

    ``inputs`` and ``outputs`` must share segments and lines; their windows may differ
    (the hammer test uses a force window on inputs and an exponential one on outputs), but
    both sides must carry the same density scale, so that ``Gyx / Gxx`` stays ``Y / X``.
    """
    if (
        inputs.ffts.shape[0] != outputs.ffts.shape[0]
        or inputs.ffts.shape[2] != outputs.ffts.shape[2]
    ):
        raise SignalError(
            f"input segments {inputs.ffts.shape} and output segments {outputs.ffts.shape} "
            "must share the segment count and the frequency lines"
        )
    if not np.allclose(inputs.density_scale, outputs.density_scale, rtol=1e-12, atol=0.0):
        raise SignalError("input and output segment spectra must share one density_scale")
    x, y = inputs.ffts, outputs.ffts
    n = x.shape[0]
    scale = inputs.density_scale / n
    # scaled in place: a long record's (outputs x inputs x lines) matrix is not held twice
    gxx = np.einsum("sif,sjf->ijf", x, x.conj())
    gxx *= scale
    gyx = np.einsum("sof,sif->oif", y, x.conj())
    gyx *= scale
    # |Y|^2 from the real and imaginary parts' views: no conjugated copy of every segment
    gyy = np.einsum("sof,sof->of", y.real, y.real)
    gyy += np.einsum("sof,sof->of", y.imag, y.imag)
    gyy *= scale
    n_eff = effective_averages(inputs.window, inputs.noverlap, n)
    return SpectralMatrices(
        inputs.frequency_hz, gxx, gyx, gyy, n, n_eff, window_name, MappingProxyType(dict(settings))
    )


def cross_spectral_matrices(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    *,
    nperseg: int | None = None,
    noverlap: int | None = None,
    window: str | tuple | np.ndarray = "hann",
    detrend: str | bool = "constant",
) -> SpectralMatrices:
    """Welch estimate of ``Gxx``, ``Gyx`` and ``Gyy`` from ``inputs`` and ``outputs``.

    Parameters
    ----------
    inputs : array_like, shape (n_in, n_samples)
        Input records [input unit], e.g. force [N].
    outputs : array_like, shape (n_out, n_samples)
        Output records [output unit], e.g. acceleration [m/s^2].
    sample_rate_hz : float
        Sampling rate [Hz].
    nperseg : int, optional
        Segment length [samples]; default: the whole record.
    noverlap : int, optional
        Overlap [samples]; default ``nperseg // 2``.
    window : str, tuple or array_like
        Window name for ``scipy.signal.get_window`` or the samples; default Hann.
    detrend : {"constant", "linear", False}
        Per-segment detrending.

    Returns
    -------
    SpectralMatrices
        ``settings["n_samples_unused"]`` counts the trailing samples no segment covers.
    """
    x, y = as_input_output(inputs, outputs, sample_rate_hz)
    n = x.shape[1]
    nperseg = n if nperseg is None else int(nperseg)
    noverlap = nperseg // 2 if noverlap is None else int(noverlap)
    _check_segmenting(n, nperseg, noverlap)
    _, window_name = _window_array(window, nperseg)
    kwargs = dict(nperseg=nperseg, noverlap=noverlap, window=window, detrend=detrend)
    sx = segment_spectra(x, sample_rate_hz, **kwargs)
    sy = segment_spectra(y, sample_rate_hz, **kwargs)
    step = nperseg - noverlap
    unused = n - (nperseg + (sx.ffts.shape[0] - 1) * step)
    settings = dict(nperseg=nperseg, noverlap=noverlap, detrend=detrend, n_samples_unused=unused)
    return average_spectral_matrices(sx, sy, window_name=window_name, settings=settings)


def whole_record_spectra(
    inputs: np.ndarray, outputs: np.ndarray, sample_rate_hz: float, *, detrend: str | bool = False
) -> SpectralMatrices:
    """Spectral matrices of the whole record: one segment, no window, no overlap.

    The same core as :func:`cross_spectral_matrices`; ``Gyx / Gxx`` is then the plain FFT
    ratio ``Y / X``. Line spacing is ``sample_rate_hz / n_samples``.

    Parameters
    ----------
    inputs : array_like, shape (n_in, n_samples)
        Input records [input unit].
    outputs : array_like, shape (n_out, n_samples)
        Output records [output unit].
    sample_rate_hz : float
        Sampling rate [Hz].
    detrend : {"constant", "linear", False}
        Detrending of the record; default none (a transient keeps its mean).
    """
    x, _ = as_input_output(inputs, outputs, sample_rate_hz)
    return cross_spectral_matrices(
        inputs,
        outputs,
        sample_rate_hz,
        nperseg=x.shape[1],
        noverlap=0,
        window="boxcar",
        detrend=detrend,
    )


def cross_spectral_density(
    x: np.ndarray, y: np.ndarray, sample_rate_hz: float, **welch: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Cross spectral density ``E[Y conj(X)]`` of two 1-D records, as ``scipy.signal.csd``.

    Parameters
    ----------
    x, y : array_like, shape (n_samples,)
        Records [unit_x], [unit_y].
    sample_rate_hz : float
        Sampling rate [Hz].
    **welch
        ``nperseg``, ``noverlap``, ``window``, ``detrend`` of :func:`cross_spectral_matrices`.

    Returns
    -------
    (frequency_hz, Gyx) : (ndarray [Hz], ndarray [unit_x unit_y / Hz])
    """
    spectra = cross_spectral_matrices(np.ravel(x), np.ravel(y), sample_rate_hz, **welch)
    return spectra.frequency_hz, spectra.Gyx[0, 0]


def power_spectral_density(
    x: np.ndarray, sample_rate_hz: float, **welch: Any
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral densities of ``x[channel, sample]``, as ``scipy.signal.welch``.

    The core's output autospectra with the record as both input and output.

    Parameters
    ----------
    x : array_like, shape (n_channels, n_samples)
        Records [unit].
    sample_rate_hz : float
        Sampling rate [Hz].
    **welch
        ``nperseg``, ``noverlap``, ``window``, ``detrend`` of :func:`cross_spectral_matrices`.

    Returns
    -------
    (frequency_hz, Gxx) : (ndarray [Hz], ndarray [channel, frequency] [unit^2/Hz])
    """
    signals = as_signals(x, "x")
    spectra = cross_spectral_matrices(signals[:1], signals, sample_rate_hz, **welch)
    return spectra.frequency_hz, spectra.Gyy
