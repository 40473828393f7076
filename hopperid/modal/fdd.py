"""Frequency-domain decomposition (FDD/EFDD): the second opinion on output-only modes.

The output cross-spectral matrix ``G[f]`` (Welch: Hann segments, half overlap) is split by
an SVD at every line; near a mode a singular value ``s_j(f)`` peaks (the first, unless a
stronger broadband response lies over it) and its vector ``u_j`` is the shape. For each
mode asked about (e.g. SSI-cov's, with their shapes), the peaks of the first
``singular_values`` singular values within ``+- search`` of its frequency are candidates;
the one whose vector has the largest MAC with the given shape gives the FDD frequency and
shape, and that MAC says whether FDD sees the same mode. EFDD's damping: the lines around
the peak whose ``u_j`` has a MAC above ``bell_mac`` with the peak's form the mode's SDOF
bell; its inverse FFT is the SDOF correlation function, whose envelope's logarithmic
decrement between 0.9 and 0.2 of its first peak gives ``zeta = d / sqrt(4 pi^2 + d^2)``.

References
----------
.. [1] R. Brincker, L. Zhang, P. Andersen, "Modal identification of output-only systems
   using frequency domain decomposition", Smart Mater. Struct. 10 (2001) 441-445.
.. [2] R. Brincker, C. E. Ventura, P. Andersen, "Damping estimation by frequency domain
   decomposition", Proc. IMAC XIX (2001) 698-703.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal.indicators import mac
from hopperid.modal.shapes import normalise_shape


@dataclass(frozen=True, eq=False)
class FddMode:
    """FDD's view of one mode.

    Attributes
    ----------
    frequency_hz : float
        Peak of the first singular value [Hz] (nan: no peak within the search band).
    damping_ratio : float
        EFDD damping ratio [-] (nan: the bell holds too few lines, or no decay to fit).
    shape : ndarray, shape (n_channels,)
        First singular vector at the peak, normalised (largest component real positive).
    mac : float
        MAC of ``shape`` with the mode's given shape [-].
    bell_lines : int
        Lines of the SDOF bell.
    singular_index : int
        Which singular value (0: the first) the mode is seen in.
    """

    frequency_hz: float
    damping_ratio: float
    shape: np.ndarray
    mac: float
    bell_lines: int
    singular_index: int = 0


def output_spectra(outputs: np.ndarray, sample_rate_hz: float, segment: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Welch cross-spectral matrix ``G[line, i, j]`` of the channels and its lines [Hz]."""
    from scipy.signal import csd

    y = np.asarray(outputs, dtype=float)
    f, G = csd(y[:, None, :], y[None, :, :], fs=sample_rate_hz, nperseg=segment, axis=-1)
    return f, np.moveaxis(G, -1, 0)


def _efdd_damping(s1: np.ndarray, bell: np.ndarray, df_hz: float) -> float:
    """Damping ratio from the SDOF bell's correlation function (log decrement)."""
    if bell.sum() < 5:
        return float("nan")
    r = np.fft.irfft(np.where(bell, s1, 0.0))
    r = r[: r.size // 2] / r[0]
    peaks = [k for k in range(1, r.size - 1) if abs(r[k]) >= abs(r[k - 1]) and
             abs(r[k]) >= abs(r[k + 1]) and abs(r[k]) > 0]
    ext = [(k, abs(r[k])) for k in peaks if 0.2 < abs(r[k]) < 0.9]
    if len(ext) < 3:
        return float("nan")
    k, a = np.array(ext).T
    slope = np.polyfit(np.arange(k.size), np.log(a), 1)[0]      # per half period
    d = -2.0 * slope                                              # per period
    return float(d / np.sqrt(4 * np.pi ** 2 + d ** 2))


def fdd_modes(outputs: np.ndarray, sample_rate_hz: float, frequencies_hz: Sequence[float],
              shapes: Sequence[np.ndarray], *, segment_s: float | None = None,
              search: float = 0.03, bell_mac: float = 0.8, singular_values: int = 3
              ) -> tuple[FddMode, ...]:
    """FDD frequency, shape and MAC, and EFDD damping, of each given mode.

    Parameters
    ----------
    outputs : ndarray, shape (n_channels, n_samples)
        Responses, means removed.
    sample_rate_hz : float
        Sample rate [Hz].
    frequencies_hz : sequence of float
        Where the modes are (e.g. SSI-cov's) [Hz].
    shapes : sequence of ndarray, shape (n_channels,)
        Their shapes (MAC reference).
    segment_s : float, optional
        Welch segment length [s]; default a twelfth of the record (lines 12 / record
        length apart).
    search : float
        Relative half width of the band searched for the peak [-].
    bell_mac : float
        Least MAC of a line's singular vector with the peak's to be in the bell [-].
    singular_values : int
        How many singular values are searched for the mode's peak.
    """
    y = np.asarray(outputs, dtype=float)
    n = y.shape[1]
    segment = int(round((segment_s or n / sample_rate_hz / 12) * sample_rate_hz))
    if segment < 16 or segment > n:
        raise IdentificationError(f"fdd_modes: segment of {segment} samples for a record of {n}")
    f, G = output_spectra(y, sample_rate_hz, segment)
    U, S, _ = np.linalg.svd(G)
    out = []
    for f0, ref in zip(frequencies_hz, shapes):
        inside = np.flatnonzero(np.abs(f / f0 - 1) <= search)
        if inside.size == 0:
            out.append(FddMode(float("nan"), float("nan"), np.full(y.shape[0], np.nan),
                               float("nan"), 0))
            continue
        out.append(max((_peak_mode(f, S[:, j], U[:, :, j], inside, np.asarray(ref), bell_mac, j)
                        for j in range(min(singular_values, S.shape[1]))),
                       key=lambda m: m.mac))
    return tuple(out)


def _peak_mode(f: np.ndarray, s: np.ndarray, u: np.ndarray, inside: np.ndarray,
               ref: np.ndarray, bell_mac: float, j: int) -> FddMode:
    """The mode seen at the peak of singular value ``s`` (vectors ``u[line, channel]``)."""
    k = int(inside[np.argmax(s[inside])])
    shape = normalise_shape(u[k])[0]
    bell = _connected((np.abs(mac(u.T, u[k][:, None])[:, 0]) > bell_mac) & (f > 0), k)
    return FddMode(float(f[k]), _efdd_damping(s, bell, f[1] - f[0]), shape,
                   float(mac(shape[:, None], ref[:, None])[0, 0]), int(bell.sum()), j)


def _connected(mask: np.ndarray, k: int) -> np.ndarray:
    """The run of True in ``mask`` that holds index ``k``."""
    out = np.zeros_like(mask)
    if not mask[k]:
        return out
    lo = k
    while lo > 0 and mask[lo - 1]:
        lo -= 1
    hi = k
    while hi < mask.size - 1 and mask[hi + 1]:
        hi += 1
    out[lo:hi + 1] = True
    return out
