"""The result of every FRF estimator: :class:`FrfEstimate`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from hopperid.errors import SignalError


def _frozen(array: np.ndarray, dtype: type) -> np.ndarray:
    out = np.array(array, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class FrfEstimate:
    """A frequency response estimate ``H[output, input, frequency]`` with its uncertainty.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Frequency lines [Hz], ascending.
    H : ndarray, shape (n_out, n_in, n_freq), complex
        FRF [output unit / input unit], time dependence ``exp(+i omega t)``.
    coherence : ndarray, shape (n_out, n_freq)
        Multiple coherence of each output with all inputs [-], in [0, 1].
    n_averages : int
        Averages behind each line (segments, impacts, sweeps; fitted cycles of the
        shortest step for stepped sine; 1 for a whole-record estimate).
    H_variance : ndarray, shape (n_out, n_in, n_freq)
        Variance of ``|H|`` (equal to the variance of each of ``Re H`` and ``Im H`` for
        circular errors; the complex variance ``E|dH|^2`` is twice it) [(output/input
        unit)^2]. ``inf`` where a line carries no information.
    estimator : str
        "H1", "H2", "Hv", "whole-record", "stepped-sine" ...
    window : str
        Window applied to the segments ("hann", "boxcar", "force+exponential", ...).
    settings : Mapping
        Every setting used and every count of what was dropped, read-only.
    exponential_window_tau_s : float or None
        Time constant [s] of the exponential window on the responses (hammer tests); the
        poles identified from ``H`` are shifted by ``-1/tau`` (see
        :func:`hopperid.frf.impact.correct_exponential_window_poles`). ``None`` if no
        exponential window was used.
    """

    frequency_hz: np.ndarray
    H: np.ndarray
    coherence: np.ndarray
    n_averages: int
    H_variance: np.ndarray
    estimator: str
    window: str
    settings: Mapping[str, Any] = field(default_factory=dict)
    exponential_window_tau_s: float | None = None

    def __post_init__(self) -> None:
        f = _frozen(self.frequency_hz, float)
        h = _frozen(self.H, complex)
        if f.ndim != 1 or h.ndim != 3 or h.shape[2] != f.size:
            raise SignalError(
                f"H must be [output, input, frequency] with {f.size} lines; got {h.shape}"
            )
        coherence = _frozen(self.coherence, float)
        variance = _frozen(self.H_variance, float)
        if coherence.shape != (h.shape[0], f.size) or variance.shape != h.shape:
            raise SignalError(
                f"coherence {coherence.shape} must be {(h.shape[0], f.size)} and "
                f"H_variance {variance.shape} must be {h.shape}"
            )
        for name, value in (
            ("frequency_hz", f),
            ("H", h),
            ("coherence", coherence),
            ("H_variance", variance),
        ):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    @property
    def n_outputs(self) -> int:
        """Number of outputs (first axis of ``H``)."""
        return self.H.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs (references, second axis of ``H``)."""
        return self.H.shape[1]
