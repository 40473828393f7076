"""Exchange with the modal-testing world: universal files (UFF) in and out, through pyuff.

- :mod:`hopperid.exchange.read`: :func:`~hopperid.exchange.read.read_uff` (datasets 58/58b,
  55, 15/2411, 82, 164, 151) into SI functions with node/direction DOFs;
- :mod:`hopperid.exchange.units`: unit labels, data types and dataset 164 to SI;
- :mod:`hopperid.exchange.functions`: FRF matrices (:class:`~hopperid.frf.FrfEstimate`),
  spectra and time histories from the functions;
- :mod:`hopperid.exchange.identify`: modes of measured FRFs of any structure (pLSCF);
- :mod:`hopperid.exchange.write`: FRFs, modes, nodes, trace lines, units as datasets.

pyuff is imported only here, and only when a file is read or written. See
docs/formats.md, section 7.
"""
