"""Running filters along the last axis (frequency lines or samples), with numpy only.

The few 1-D filters the stages use, without importing ``scipy.ndimage`` (over half a
second of start-up for three one-line filters). Each is ``scipy.ndimage``'s filter of the
same name with ``mode="nearest"`` along the last axis: the edges are extended by their end
values, and a window of ``size`` lines centred on line ``i`` covers ``i - size // 2`` to
``i - size // 2 + size - 1`` (an even window reaches one line further back than forward).
The maximum and median are exactly scipy's; the mean equals it to rounding.
"""

from __future__ import annotations

import numpy as np

from hopperid.errors import SignalError


def _windows(values: np.ndarray, size: int, where: str) -> np.ndarray:
    """Read-only view ``[..., line, size]`` of the edge-extended windows of ``values``."""
    if int(size) != size or size < 1:
        raise SignalError(f"{where}: window size must be a positive integer, got {size!r}")
    a = np.asarray(values)
    before = size // 2
    padded = np.pad(a, [(0, 0)] * (a.ndim - 1) + [(before, size - 1 - before)], mode="edge")
    return np.lib.stride_tricks.sliding_window_view(padded, int(size), axis=-1)


def running_mean(values: np.ndarray, size: int) -> np.ndarray:
    """Mean of each ``size``-line window along the last axis (edges extended) [unit of values].

    Summed window offset by window offset (no running sum: spectra spanning many decades
    would lose their small lines to the cancellation of a cumulative sum)."""
    w = _windows(np.asarray(values, dtype=float), size, "running_mean")
    total = w[..., 0].copy()
    for k in range(1, w.shape[-1]):
        total += w[..., k]
    return total / size


def running_max(values: np.ndarray, size: int) -> np.ndarray:
    """Largest value of each ``size``-line window along the last axis (edges extended)."""
    return _windows(values, size, "running_max").max(axis=-1)


def running_median(values: np.ndarray, size: int) -> np.ndarray:
    """Median of each ``size``-line window along the last axis (edges extended); for an even
    ``size`` the upper of the two middle values (scipy's ``median_filter``: rank ``size // 2``)."""
    w = _windows(values, size, "running_median")
    return np.partition(w, size // 2, axis=-1)[..., size // 2]
