"""One entry point that picks the estimator suited to the excitation."""

from __future__ import annotations

from typing import Any

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.frf.estimators import estimate_frf_random
from hopperid.frf.impact import estimate_frf_impact
from hopperid.frf.result import FrfEstimate
from hopperid.frf.stepped import estimate_frf_stepped_sine
from hopperid.frf.sweep import estimate_frf_sweep

#: Excitation name -> estimator.
ESTIMATOR_BY_EXCITATION = {
    "chirp": estimate_frf_sweep,
    "random": estimate_frf_random,
    "hammer": estimate_frf_impact,
    "stepped-sine": estimate_frf_stepped_sine,
}


def estimate_frf(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    excitation: str,
    **settings: Any,
) -> FrfEstimate:
    """Estimate ``H[output, input, frequency]`` with the estimator suited to ``excitation``.

    Parameters
    ----------
    inputs : array_like, shape (n_in, n_samples)
        Excitation records [input unit], e.g. force [N].
    outputs : array_like, shape (n_out, n_samples)
        Responses [output unit], e.g. acceleration [m/s^2].
    sample_rate_hz : float
        Sampling rate [Hz].
    excitation : {"chirp", "random", "hammer", "stepped-sine"}
        Dispatches to :func:`~hopperid.frf.sweep.estimate_frf_sweep`,
        :func:`~hopperid.frf.estimators.estimate_frf_random`,
        :func:`~hopperid.frf.impact.estimate_frf_impact` or
        :func:`~hopperid.frf.stepped.estimate_frf_stepped_sine`.
    **settings
        Keyword arguments of that estimator; an unknown key raises ``TypeError`` naming it.
    """
    try:
        estimator = ESTIMATOR_BY_EXCITATION[excitation]
    except KeyError:
        raise IdentificationError(
            f"{excitation=} must be one of {tuple(ESTIMATOR_BY_EXCITATION)}"
        ) from None
    return estimator(inputs, outputs, sample_rate_hz, **settings)
