"""Quick look: peak picking with half-power bandwidth, and Kennedy-Pancu circle fit.

Both work on single-degree-of-freedom approximations around each peak: use them on
well-separated, lightly damped modes. FRFs of any type are first converted to receptance
(half-power) or mobility (circle fit) by powers of ``i w``.

References
----------
.. [1] D. J. Ewins, *Modal Testing: Theory, Practice and Application*, 2nd ed., Research
   Studies Press (2000), sections 4.3 (peak picking) and 4.4 (circle fit).
.. [2] C. C. Kennedy, C. D. P. Pancu, "Use of vectors in vibration measurement and
   analysis", J. Aeronaut. Sci. 14 (1947) 603-625.
"""

from __future__ import annotations

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import band_mask, check_frf
from hopperid.modal.indicators import mpc, mpd
from hopperid.modal.results import ModalResult, ModeEstimate
from hopperid.modal.shapes import normalise_shape
from hopperid.model.response import convert_frf

def half_power(frequency_hz: np.ndarray, receptance: np.ndarray, peak: int
               ) -> tuple[float, float]:
    """Natural frequency [Hz] and damping ratio [-] from the half-power points of a peak.

    ``1 / |H|^2`` of an SDOF receptance is a quadratic in ``w^2``; the peak level is taken
    from a quadratic fit through the three lines about the peak, the half-power points
    are interpolated linearly in ``(w^2, 1 / |H|^2)``, and the exact SDOF relations
    give ``zeta^2 = (1 - 1 / sqrt(1 + rho^2)) / 2`` with ``rho = (w2^2 - w1^2) /
    (w2^2 + w1^2)`` and ``w_n^2 = (w1^2 + w2^2) / (2 (1 - 2 zeta^2))``.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    receptance : ndarray, shape (n_f,)
        One FRF (receptance, or a power sum of receptances).
    peak : int
        Index of the peak line.
    """
    u = (2 * np.pi * np.asarray(frequency_hz)) ** 2
    g = 1.0 / np.abs(np.asarray(receptance)) ** 2
    if not 0 < peak < u.size - 1:
        raise IdentificationError(f"half_power: peak={peak} must be an interior line")
    c = np.polyfit(u[peak - 1:peak + 2] - u[peak], g[peak - 1:peak + 2], 2)
    g_min = c[2] - c[1] ** 2 / (4 * c[0]) if c[0] > 0 else g[peak]
    level = 2.0 * min(g_min, g[peak])
    lo = peak - np.argmax(g[peak::-1] >= level)
    hi = peak + np.argmax(g[peak:] >= level)
    if g[lo] < level or g[hi] < level or lo == peak or hi == peak:
        raise IdentificationError(f"half_power: peak at {frequency_hz[peak]:.3f} Hz has "
                                  "no half-power points inside the data")
    u1 = np.interp(level, [g[lo + 1], g[lo]], [u[lo + 1], u[lo]])
    u2 = np.interp(level, [g[hi - 1], g[hi]], [u[hi - 1], u[hi]])
    rho = (u2 - u1) / (u2 + u1)
    zeta = np.sqrt((1 - 1 / np.sqrt(1 + rho**2)) / 2)
    wn = np.sqrt((u1 + u2) / (2 * (1 - 2 * zeta**2)))
    return float(wn / (2 * np.pi)), float(zeta)


def circle_fit(frequency_hz: np.ndarray, mobility: np.ndarray
               ) -> tuple[float, float, complex, float]:
    """Kennedy-Pancu circle fit of the mobility lines around one resonance.

    The circle is fitted algebraically (Kasa); the angle of each line about the centre
    follows ``theta(w) = theta0 - 2 arctan((w^2 - w_n^2) / (2 zeta w_n w))`` for viscous
    damping, fitted by least squares for ``w_n`` and ``zeta``.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n,)
        Lines around the resonance [Hz] (n >= 5).
    mobility : ndarray, shape (n,)
        Mobility FRF on those lines.

    Returns
    -------
    frequency_hz, damping_ratio, centre, radius
        Natural frequency [Hz], damping ratio [-], circle centre and radius (H units).
    """
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    y = np.asarray(mobility, dtype=complex)
    if y.size < 5:
        raise IdentificationError(f"circle_fit: need >= 5 lines, got {y.size}")
    A = np.column_stack([y.real, y.imag, np.ones(y.size)])
    sol = np.linalg.lstsq(A, -(np.abs(y) ** 2), rcond=None)[0]
    centre = complex(-sol[0] / 2, -sol[1] / 2)
    radius = float(np.sqrt(max(abs(centre) ** 2 - sol[2], 0.0)))
    theta = np.unwrap(np.angle(y - centre))
    k = int(np.argmax(np.abs(np.gradient(theta, w**2))))
    x0 = [theta[k], w[k], 0.02]

    def resid(p: np.ndarray) -> np.ndarray:
        return theta - (p[0] - 2 * np.arctan((w**2 - p[1] ** 2) / (2 * p[2] * p[1] * w)))

    from scipy.optimize import least_squares  # on use: not on the update's path

    p = least_squares(resid, x0, bounds=([-np.inf, w[0], 1e-5], [np.inf, w[-1], 0.5])).x
    return float(p[1] / (2 * np.pi)), float(p[2]), centre, radius


def summed_power(H: np.ndarray) -> np.ndarray:
    """``sum |H|^2`` over outputs and inputs, shape (n_f,): the mode indicator of peak
    picking and of the universal files' model order."""
    return np.sum(np.abs(H) ** 2, axis=(0, 1))


def find_peaks(x: np.ndarray, prominence: float, height: float | None = None) -> np.ndarray:
    """Indices of the peaks of ``x`` at least ``height`` high that stand out by at least
    ``prominence``: ``scipy.signal.find_peaks(x, height=height, prominence=prominence)``'s
    peaks, in numpy (scipy's import is half a second of ``hopperid identify``).

    A peak is a sample, or the middle of a flat run, above both neighbours (not at either
    end); its prominence is its height above the higher of the lowest points on either
    side before a higher sample (or the end), as scipy's ``peak_prominences`` with no
    window.

    Parameters
    ----------
    x : ndarray, shape (n,)
    prominence : float
        Least prominence [unit of x].
    height : float, optional
        Least height [unit of x].
    """
    x = np.asarray(x, dtype=float)
    starts = np.flatnonzero(np.r_[True, x[1:] != x[:-1]])   # runs of equal samples
    ends = np.r_[starts[1:], x.size] - 1
    v = x[starts]
    k = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])) + 1
    peaks = (starts[k] + ends[k]) // 2
    if height is not None:
        peaks = peaks[x[peaks] >= height]
    keep = [p for p in peaks if x[p] - max(_side_minima(x, p)) >= prominence]
    return np.array(keep, dtype=int)


def _side_minima(x: np.ndarray, p: int) -> tuple[float, float]:
    """The lowest sample on each side of the peak ``p`` before a higher one (or the end)."""
    left, right = np.flatnonzero(x[:p] > x[p]), np.flatnonzero(x[p + 1:] > x[p])
    lo = left[-1] + 1 if left.size else 0
    hi = p + 1 + right[0] if right.size else x.size
    return float(x[lo:p + 1].min()), float(x[p:hi].min())


def power_peaks(H: np.ndarray, prominence: float, depth: float | None = None) -> np.ndarray:
    """Lines of the resonance peaks of ``ln`` :func:`summed_power` (the one summed-power
    peak picking).

    Parameters
    ----------
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs.
    prominence : float
        How far a peak stands out of its neighbourhood in ``ln`` of the power [-].
    depth : float, optional
        Peaks only within this much of the highest (not in the noise floor) [-, ln].
    """
    power = np.log(summed_power(H) + np.finfo(float).tiny)
    return find_peaks(power, prominence, None if depth is None else power.max() - depth)


def suggested_max_order(H: np.ndarray, prominence_decades: float = 0.3,
                        depth_decades: float = 3.0, lowest: int = 60, highest: int = 120
                        ) -> int:
    """Highest pLSCF order for the band: 12 per resonance peak of the summed power and
    reference, at least ``lowest``, at most ``highest``.

    Peaks of ``log10 sum |H|^2`` (over rows and columns, :func:`power_peaks`) that stand
    out by ``prominence_decades`` and lie within ``depth_decades`` of the highest (not in
    the noise floor) are counted; each needs two poles per reference and the noise modes as
    many again, with margin for close pairs hidden in one peak.

    Parameters
    ----------
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs on the band's lines (references ``n_in``).
    """
    ln10 = np.log(10.0)
    peaks = power_peaks(H, prominence_decades * ln10, depth_decades * ln10)
    return int(np.clip(12 * peaks.size // max(H.shape[1], 1), lowest, highest))


def identify_peaks(frequency_hz: np.ndarray, H: np.ndarray, *, band_hz: tuple[float, float],
                   frf_type: str = "receptance", method: str = "half_power",
                   prominence: float = 1.0, circle_lines: int = 9) -> ModalResult:
    """Quick-look modes by peak picking (half-power bandwidth) or circle fit.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]`` of type ``frf_type``.
    band_hz : (float, float)
        Band [Hz].
    frf_type : {"receptance", "mobility", "accelerance"}
        Type of H.
    method : {"half_power", "circle"}
        SDOF estimator of frequency and damping.
    prominence : float
        Prominence of a peak in the natural log of the summed receptance power [-].
    circle_lines : int
        Lines on each side of the peak used by the circle fit.

    Returns
    -------
    ModalResult
        Shapes are the FRF columns (reference of largest response) at the peak line.
    """
    f, H, _ = check_frf("identify_peaks", frequency_hz, H)
    if method not in ("half_power", "circle"):
        raise IdentificationError(f"identify_peaks: method={method!r} must be "
                                  "'half_power' or 'circle'")
    mask = band_mask("identify_peaks", f, band_hz)
    f, H = f[mask], H[:, :, mask]
    R = convert_frf(H, f, frf_type, "receptance", name="frf_type", error=IdentificationError)
    power = np.sqrt(summed_power(R))
    modes = []
    for k in power_peaks(R, prominence):
        ref = int(np.argmax(np.sum(np.abs(R[:, :, k]) ** 2, axis=0)))
        if method == "half_power":
            fn, zeta = half_power(f, power, int(k))
        else:
            o = int(np.argmax(np.abs(R[:, ref, k])))
            sl = slice(max(k - circle_lines, 0), k + circle_lines + 1)
            Y = convert_frf(R[o, ref, sl], f[sl], "receptance", "mobility")
            fn, zeta = circle_fit(f[sl], Y)[:2]
        shape, _ = normalise_shape(R[:, ref, k])
        top = int(np.argmax(np.abs(shape)))
        part = R[top, :, k] / shape[top]  # FRF row at the peak, scaled to the shape
        modes.append(ModeEstimate(fn, zeta, float("nan"), float("nan"), float(mpc(shape)),
                                  float(mpd(shape)), shape, part,
                                  "peak" if method == "half_power" else "circle", 1))
    settings = {"method": method, "band_hz": tuple(band_hz), "frf_type": frf_type,
                "prominence": prominence}
    return ModalResult(tuple(modes), None, (), settings)
