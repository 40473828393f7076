"""FRF estimation: inputs and outputs ``[channel, sample]`` in, :class:`FrfEstimate` out.

One cross-spectral core (:mod:`hopperid.frf.spectra`) under estimators suited to each
excitation: random (:func:`estimate_frf_random`), chirp (:func:`estimate_frf_sweep`),
hammer (:func:`estimate_frf_impact`) and stepped sine (:func:`estimate_frf_stepped_sine`).
"""
