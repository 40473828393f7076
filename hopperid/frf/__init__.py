"""FRF estimation: inputs and outputs ``[channel, sample]`` in, :class:`FrfEstimate` out.

One cross-spectral core (:mod:`hopperid.frf.spectra`) under estimators suited to each
excitation: random (:func:`estimate_frf_random`), chirp (:func:`estimate_frf_sweep`),
hammer (:func:`estimate_frf_impact`) and stepped sine (:func:`estimate_frf_stepped_sine`).
"""

from hopperid.frf.api import estimate_frf
from hopperid.frf.estimators import (
    estimate_frf_random,
    frf_from_spectra,
    coherence_variance,
    frf_variance,
    h1,
    h2,
    hv,
    multiple_coherence,
    ordinary_coherence,
)
from hopperid.frf.impact import (
    correct_exponential_window_poles,
    detect_impacts,
    estimate_frf_impact,
)
from hopperid.frf.merge import merge_references
from hopperid.frf.result import FrfEstimate
from hopperid.frf.spectra import (
    SpectralMatrices,
    cross_spectral_density,
    cross_spectral_matrices,
    power_spectral_density,
    whole_record_spectra,
)
from hopperid.frf.stepped import StepSchedule, detect_steps, estimate_frf_stepped_sine
from hopperid.frf.sweep import estimate_frf_sweep

__all__ = [
    "FrfEstimate",
    "SpectralMatrices",
    "StepSchedule",
    "correct_exponential_window_poles",
    "cross_spectral_density",
    "cross_spectral_matrices",
    "detect_impacts",
    "detect_steps",
    "estimate_frf",
    "estimate_frf_impact",
    "estimate_frf_random",
    "estimate_frf_stepped_sine",
    "estimate_frf_sweep",
    "frf_from_spectra",
    "coherence_variance",
    "frf_variance",
    "h1",
    "h2",
    "hv",
    "merge_references",
    "multiple_coherence",
    "ordinary_coherence",
    "power_spectral_density",
    "whole_record_spectra",
]
