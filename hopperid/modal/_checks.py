"""Input validation shared by the modal estimators (messages name the function)."""

from __future__ import annotations

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.frf._checks import band_mask as frf_band_mask
from hopperid.frf.estimators import coherence_variance


def check_frf(where: str, frequency_hz: np.ndarray, H: np.ndarray,
              variance: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray,
                                                          np.ndarray | None]:
    """Return ``(f, H, variance)`` as arrays after checking shapes and values.

    Raises
    ------
    IdentificationError
        If ``H`` is not 3-D ``H[output, input, frequency]``, the frequency vector does not
        match or is not strictly increasing, or the variance has the wrong shape or is not
        positive.
    """
    f = np.asarray(frequency_hz, dtype=float)
    H = np.asarray(H, dtype=complex)
    if H.ndim != 3:
        raise IdentificationError(
            f"{where}: H must be H[output, input, frequency], got {H.ndim} dimensions")
    if f.ndim != 1 or f.size != H.shape[2]:
        raise IdentificationError(
            f"{where}: frequency_hz has {f.size} lines, H has {H.shape[2]}")
    if f.size < 2 or np.any(np.diff(f) <= 0):
        raise IdentificationError(f"{where}: frequency_hz must be strictly increasing")
    if not np.all(np.isfinite(H)):
        raise IdentificationError(f"{where}: H holds non-finite values")
    if variance is not None:
        variance = np.asarray(variance, dtype=float)
        if variance.shape != H.shape:
            raise IdentificationError(
                f"{where}: variance shape {variance.shape} differs from H shape {H.shape}")
        if not np.all(np.isfinite(variance)) or np.any(variance <= 0):
            raise IdentificationError(f"{where}: variance must be finite and > 0")
    return f, H, variance


def band_mask(where: str, f: np.ndarray, band_hz: tuple[float, float] | None,
              min_lines: int = 8) -> np.ndarray:
    """Boolean mask of the lines inside ``band_hz`` (the whole vector if None), at least
    ``min_lines`` of them: :func:`hopperid.frf._checks.band_mask` raising
    :class:`IdentificationError` that names ``where``."""
    return frf_band_mask(f, band_hz, where=where, name="band_hz", min_lines=min_lines,
                         error=IdentificationError)


def check_orders(where: str, orders: range | list[int] | tuple[int, ...]) -> list[int]:
    """Sorted unique positive model orders."""
    out = sorted({int(n) for n in orders})
    if not out or out[0] < 1:
        raise IdentificationError(f"{where}: orders must be positive integers, got {orders}")
    return out


def line_weights(H: np.ndarray, variance: np.ndarray | None,
                 coherence: np.ndarray | None) -> np.ndarray:
    """Per output and line weights ``w[output, frequency]`` (inverse standard deviation).

    The variance is averaged over the inputs; from the coherence it is
    :func:`hopperid.frf.coherence_variance` up to a constant (the weights are relative);
    without either all weights are 1.
    """
    if variance is None and coherence is not None:
        variance = coherence_variance(H, coherence, None) + 1e-30
    if variance is None:
        return np.ones((H.shape[0], H.shape[2]))
    w = 1.0 / np.sqrt(np.mean(variance, axis=1))
    return w / np.median(w)
