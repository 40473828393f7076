"""Telling the lines of a running machine (harmonics) apart from structural modes.

A running hopper's electromagnet pulls with the square of its current, so its operating
frequency comes with multiples; they are sharp spectral lines, not modes. Three tests tell
them apart (``/work``'s OPERATIONAL-FACTS; Brincker et al. [1]_):

- **damping**: a line's subspace pole has a damping ratio near zero (limited only by the
  record length); a candidate is a line only if ``|zeta| < max_damping``;
- **amplitude distribution**: the response band-passed around a line is a sinusoid plus a
  little noise, whose amplitude distribution is flat-topped (kurtosis 1.5), while the
  response of a linear structure to broadband Gaussian forces is Gaussian (kurtosis 3)
  however narrow the band; the smallest kurtosis over the channels, each band-passed by
  :func:`bandpassed_kurtosis`, must be below ``max_kurtosis`` (the line stands out of the
  random response in the channels where it is strong, e.g. the rod's for the magnet; in the
  others it may be buried), and the count of channels where it is is reported;
- **sharp spectral peaks** (:func:`spectral_peaks`): a line the subspace fit misses (a
  weak one in a short record gets a poorly determined pole) still stands out of the
  channels' summed power spectrum; such a peak is a line when its band is flat-topped;
- **known operating frequencies** (``operating_hz``, e.g. the model file's magnet
  frequency or ``--operating-hz``): a low-damping candidate within ``frequency_tol`` of a
  multiple, or with the multiple inside its kurtosis band, is that multiple's line (one
  line, whatever its kurtosis; failing a multiple, a sharp spectral peak in its band is
  its frequency); a multiple with no subspace pole near it is still listed when its band
  is flat-topped.

A structural mode next to a line keeps its own, damped, pole: only candidates that pass
the damping test are ever taken for lines, and :func:`remove_lines` subtracts the lines'
sinusoids (frequency refined, amplitude and phase fitted per channel by least squares)
before the modes are identified, so that a loud line does not take the identification's
model order and dynamic range from the modes beside it.

References
----------
.. [1] R. Brincker, P. Andersen, N. Moller, "An indicator for separation of structural and
   harmonic modes in output-only modal testing", Proc. IMAC XVIII (2000) 1649-1654.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal.results import StabilizationDiagram


@dataclass(frozen=True)
class LineTests:
    """Thresholds of the harmonic tests.

    Attributes
    ----------
    max_damping : float
        Largest ``|damping ratio|`` of a line's pole [-].
    max_kurtosis : float
        Largest kurtosis of a line in its most flat-topped band-passed channel [-] (sine
        1.5, Gaussian 3).
    frequency_tol : float
        Relative distance [-] within which a candidate sits at a known multiple.
    half_width : float
        Half width of the kurtosis band, relative to the frequency [-] (at least
        ``5 / record length``).
    min_poles : int or None
        Fewest low-damping poles (over all orders) at one frequency that make a candidate;
        None: a third of the diagram's orders (a line is in nearly every order).
    """

    max_damping: float = 0.004
    max_kurtosis: float = 2.0
    frequency_tol: float = 0.003
    half_width: float = 0.01
    min_poles: int | None = None


@dataclass(frozen=True)
class Harmonic:
    """A spectral line of the running machine (not a mode).

    Attributes
    ----------
    frequency_hz : float
        Frequency of the line [Hz] (the median of its poles, or the known multiple; in
        :func:`hopperid.modal.ssi.identify_ssi_cov`'s results refined to the channels'
        Fourier power peak, :func:`refine_line_hz`).
    damping_ratio : float
        Median damping ratio of its subspace poles [-] (nan: no pole, found from the
        known operating frequency alone).
    kurtosis : float
        Smallest kurtosis of the channels band-passed around it [-].
    flat_channels : int
        Channels whose band-passed kurtosis is below the threshold.
    n_channels : int
        Channels tested.
    multiple : int or None
        ``k`` when the line sits at ``k`` x a known operating frequency.
    operating_hz : float or None
        That operating frequency [Hz].
    evidence : str
        Which tests called it a line.
    """

    frequency_hz: float
    damping_ratio: float
    kurtosis: float
    flat_channels: int
    n_channels: int
    multiple: int | None
    operating_hz: float | None
    evidence: str


def bandpassed_kurtosis(outputs: np.ndarray, sample_rate_hz: float, frequency_hz: float,
                        half_width_hz: float) -> np.ndarray:
    """Kurtosis [-] of each channel band-passed to ``frequency_hz +- half_width_hz``.

    Parameters
    ----------
    outputs : ndarray, shape (n_channels, n_samples)
        Responses (means removed).
    sample_rate_hz : float
        Sample rate [Hz].
    frequency_hz, half_width_hz : float
        Centre and half width of the 4th-order Butterworth band (zero phase) [Hz].

    Returns
    -------
    ndarray, shape (n_channels,)
        ``E[x^4] / E[x^2]^2`` of each band-passed channel, a tenth of the record trimmed at
        each end (the filter's transient): 1.5 for a sine, 3 for Gaussian noise.
    """
    from scipy.signal import butter, sosfiltfilt   # scipy.signal is slow to import

    nyquist = sample_rate_hz / 2
    lo, hi = frequency_hz - half_width_hz, frequency_hz + half_width_hz
    if not 0 < lo < hi < nyquist:
        raise IdentificationError(f"bandpassed_kurtosis: band {lo:g}-{hi:g} Hz must lie "
                                  f"within 0-{nyquist:g} Hz")
    sos = butter(4, [lo, hi], btype="bandpass", fs=sample_rate_hz, output="sos")
    x = sosfiltfilt(sos, np.asarray(outputs, dtype=float), axis=1)
    trim = x.shape[1] // 10
    x = x[:, trim:x.shape[1] - trim]
    m2 = np.mean(x ** 2, axis=1)
    return np.mean(x ** 4, axis=1) / np.maximum(m2, np.finfo(float).tiny) ** 2


def line_candidates(diagram: StabilizationDiagram, tests: LineTests = LineTests()
                    ) -> list[tuple[float, float, int]]:
    """``(frequency_hz, damping_ratio, n_poles)`` of each group of low-damping poles.

    Poles of every order with ``|zeta| < tests.max_damping`` are grouped by frequency
    (neighbours closer than ``tests.frequency_tol``); groups of at least
    ``tests.min_poles`` are candidates (median frequency [Hz] and damping ratio [-]).
    """
    least = tests.min_poles or max(3, len(diagram.orders) // 3)
    flat = diagram.flattened()
    low = np.abs(flat["damping_ratio"]) < tests.max_damping
    f, z = flat["frequency_hz"][low], flat["damping_ratio"][low]
    order = np.argsort(f)
    f, z = f[order], z[order]
    if f.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(f) / f[1:] > tests.frequency_tol) + 1
    out = []
    for fg, zg in zip(np.split(f, breaks), np.split(z, breaks)):
        if fg.size >= least:
            out.append((float(np.median(fg)), float(np.median(zg)), int(fg.size)))
    return out


def _multiple(f_hz: float, operating_hz: Sequence[float], tol: float
              ) -> tuple[int | None, float | None]:
    for f0 in operating_hz:
        k = int(round(f_hz / f0))
        if k >= 1 and abs(f_hz / (k * f0) - 1) < tol:
            return k, float(f0)
    return None, None


def _known_lines(operating_hz: Sequence[float], band_hz: tuple[float, float]
                 ) -> list[tuple[float, int, float]]:
    """``(frequency_hz, multiple, operating_hz)`` of the known multiples in the band."""
    out = []
    for f0 in operating_hz:
        k = max(1, int(np.ceil(band_hz[0] / f0)))
        while k * f0 <= band_hz[1]:
            out.append((k * f0, k, float(f0)))
            k += 1
    return out


def find_harmonics(diagram: StabilizationDiagram, outputs: np.ndarray, sample_rate_hz: float,
                   *, operating_hz: Sequence[float] = (), tests: LineTests = LineTests()
                   ) -> tuple[Harmonic, ...]:
    """The lines of a record: low-damping subspace poles that are flat-topped or sit at a
    known multiple, and known multiples that are flat-topped without a pole.

    Parameters
    ----------
    diagram : StabilizationDiagram
        The subspace diagram of ``outputs`` (its band bounds the search) [Hz].
    outputs : ndarray, shape (n_channels, n_samples)
        The responses the diagram came from.
    sample_rate_hz : float
        Their sample rate [Hz].
    operating_hz : sequence of float
        Known operating frequencies [Hz] (their multiples in the band are checked).
    tests : LineTests
        Thresholds.

    Returns
    -------
    tuple of Harmonic
        Ascending frequency.
    """
    length_s = outputs.shape[1] / sample_rate_hz
    known = [(f, k, f0) for f, k, f0 in _known_lines(operating_hz, diagram.band_hz)]
    peaks = [(f, *_multiple(f, operating_hz, tests.frequency_tol))
             for f in spectral_peaks(outputs, sample_rate_hz, diagram.band_hz)]
    found: list[Harmonic] = []
    for f, z, _ in line_candidates(diagram, tests):
        f, k, f0 = _at_line(f, known, tests, length_s) or _at_line(f, peaks, tests, length_s) \
            or (f, None, None)
        if not any(abs(h.frequency_hz / f - 1) < tests.frequency_tol for h in found):
            found += _tested(outputs, sample_rate_hz, length_s, f, z, k, f0, tests, pole=True)
    for f, k, f0 in known + peaks:
        if not any(abs(h.frequency_hz / f - 1) < tests.frequency_tol for h in found):
            found += _tested(outputs, sample_rate_hz, length_s, f, float("nan"), k, f0, tests,
                             pole=False)
    return tuple(sorted(found, key=lambda h: h.frequency_hz))


def spectral_peaks(outputs: np.ndarray, sample_rate_hz: float, band_hz: tuple[float, float],
                   min_ratio: float = 8.0, segments: int = 4) -> list[float]:
    """Frequencies [Hz] of sharp peaks of the channels' power spectra in the band.

    Welch's estimate with ``segments`` segments (lines ``segments / record length``
    apart); a line is a local maximum, in some channel, at least ``min_ratio`` times the
    median of that channel's neighbourhood (+-2 % of its frequency, at least +-10 lines).
    A line strong in a few channels only (the magnet's in the sensors near it) counts.
    """
    from scipy.signal import welch

    f, P = welch(outputs, fs=sample_rate_hz, nperseg=outputs.shape[1] // segments, axis=1)
    df = f[1] - f[0]
    inside = np.flatnonzero((f >= band_hz[0]) & (f <= band_hz[1]))
    out = []
    for i in inside[(inside > 0) & (inside < f.size - 1)]:
        half = max(10, int(0.02 * f[i] / df))
        peak = (P[:, i] >= P[:, i - 1]) & (P[:, i] >= P[:, i + 1])
        near = np.median(P[:, max(0, i - half):i + half + 1], axis=1)
        if np.any(peak & (P[:, i] > min_ratio * near)):
            out.append(float(f[i]))
    return out


def _band_width_hz(f: float, tests: LineTests, length_s: float) -> float:
    """Half width [Hz] of a candidate's kurtosis band."""
    return max(tests.half_width * f, 5.0 / length_s)


def _at_line(f: float, lines: Sequence[tuple[float, int | None, float | None]],
             tests: LineTests, length_s: float
             ) -> tuple[float, int | None, float | None] | None:
    """The line of ``lines`` (``(frequency_hz, multiple, operating_hz)``: the known
    multiples, or the spectral peaks) that a low-damping pole group at ``f`` [Hz] is, the
    nearest: within ``frequency_tol`` (at the pole's frequency, the line's multiple), or
    inside the pole's kurtosis band (at the line's frequency: the band's flat top is that
    line's, and a strong line's pole is biased by the record, seen 0.5 % off the magnet's
    line in a 120 s rig log); None when there is none."""
    width = _band_width_hz(f, tests, length_s)
    near = [line for line in lines if abs(line[0] - f) < max(width, tests.frequency_tol * line[0])]
    if not near:
        return None
    g, k, f0 = min(near, key=lambda line: abs(line[0] - f))
    return (f, k, f0) if abs(f / g - 1) < tests.frequency_tol else (g, k, f0)


def _tested(outputs: np.ndarray, rate_hz: float, length_s: float, f: float, z: float,
            k: int | None, f0: float | None, tests: LineTests, pole: bool) -> list[Harmonic]:
    """The candidate as a one-element list if the tests call it a line, else empty."""
    width = _band_width_hz(f, tests, length_s)
    if not width < f < rate_hz / 2 - width:
        return []
    kurt = bandpassed_kurtosis(outputs, rate_hz, f, width)
    least = float(np.min(kurt))
    flat = least < tests.max_kurtosis
    if not (flat or (pole and k is not None)):
        return []
    why = [f"pole damping {z:.5f}" if pole else "no subspace pole"]
    if flat:
        why.append(f"flat-topped (kurtosis {least:.2f} < {tests.max_kurtosis:g} in "
                   f"{int(np.sum(kurt < tests.max_kurtosis))} of {kurt.size} channels)")
    if k is not None:
        why.append(f"{k} x the operating frequency {f0:.4g} Hz")
    return [Harmonic(f, z, least, int(np.sum(kurt < tests.max_kurtosis)), int(kurt.size), k,
                     f0, "; ".join(why))]


def is_line(frequency_hz: float, damping_ratio: float, harmonics: Sequence[Harmonic],
            tests: LineTests = LineTests()) -> Harmonic | None:
    """The harmonic a pole of ``frequency_hz`` [Hz] and ``damping_ratio`` [-] is, if any."""
    if abs(damping_ratio) >= tests.max_damping:
        return None
    for h in harmonics:
        if abs(frequency_hz / h.frequency_hz - 1) < tests.frequency_tol:
            return h
    return None


def _line_power(outputs: np.ndarray, time_s: np.ndarray, f_hz: float) -> float:
    """Total power of the channels' Fourier sums at ``f_hz`` [Hz] (peaks at a line)."""
    e = np.exp(-2j * np.pi * f_hz * time_s)
    return float(np.sum(np.abs(outputs @ e) ** 2))


def refine_line_hz(outputs: np.ndarray, sample_rate_hz: float, frequency_hz: float,
                   search: float = 3e-3) -> float:
    """The frequency [Hz] within ``frequency_hz (1 +- search)`` (at least +- 4 / record
    length) that maximises the channels' total Fourier power: a grid 0.2 / record length
    apart, then a bounded scalar search around its best point (a line's frequency to a
    small fraction of ``1 / record length``)."""
    from scipy.optimize import minimize_scalar

    t = np.arange(outputs.shape[1]) / sample_rate_hz
    length = outputs.shape[1] / sample_rate_hz
    span = max(search * frequency_hz, 4.0 / length)
    grid = np.linspace(frequency_hz - span, frequency_hz + span,
                       int(np.ceil(2 * span * length / 0.2)) + 1)
    best = grid[int(np.argmax([_line_power(outputs, t, f) for f in grid]))]
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda f: -_line_power(outputs, t, f), bounds=(best - step, best + step),
                          method="bounded", options={"xatol": 1e-6 * frequency_hz})
    return float(res.x)


def remove_lines(outputs: np.ndarray, sample_rate_hz: float, frequencies_hz: Sequence[float]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Subtract the sinusoids of the lines from every channel.

    Parameters
    ----------
    outputs : ndarray, shape (n_channels, n_samples)
        Responses.
    sample_rate_hz : float
        Sample rate [Hz].
    frequencies_hz : sequence of float
        The lines' approximate frequencies [Hz] (refined by :func:`refine_line_hz`).

    Returns
    -------
    cleaned : ndarray, shape like ``outputs``
        The responses less a cosine and a sine at each refined frequency, fitted jointly
        to each channel by least squares.
    refined_hz : ndarray
        The refined frequencies [Hz].
    """
    y = np.asarray(outputs, dtype=float)
    refined = np.array([refine_line_hz(y, sample_rate_hz, f) for f in frequencies_hz])
    if refined.size == 0:
        return y.copy(), refined
    t = np.arange(y.shape[1]) / sample_rate_hz
    phase = 2 * np.pi * np.outer(t, refined)
    X = np.hstack([np.cos(phase), np.sin(phase)])              # (n_samples, 2 n_lines)
    coef = np.linalg.lstsq(X, y.T, rcond=None)[0]
    return y - (X @ coef).T, refined
