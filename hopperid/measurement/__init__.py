"""The measurement stage: a recording and its test setup -> what every later stage consumes.

- :mod:`~hopperid.measurement.measurement`: the setup's channels picked out of a
  :class:`~hopperid.ingest.Recording` on one time base (``strict``, or ``interpolate``:
  band-limited resampling, recorded), the accelerometer maps and the generalized-force
  vectors of the excitations (:class:`Measurement`, :func:`measurement_from_recording`);
- :mod:`~hopperid.measurement.checks`: non-finite samples, gravity-unit mistakes, a force
  logged at another rate;
- :mod:`~hopperid.measurement.frfs`: the excitation of a test (chirp, random, hammer,
  stepped sine) and its FRF estimate (:func:`test_frf`).

It imports ``model``, ``ingest`` and ``frf`` only.
"""

from hopperid.measurement.frfs import EXCITATIONS, classify_excitation, stabilized_variance, test_frf
from hopperid.measurement.measurement import TIME_BASES, Measurement, measurement_from_recording, \
    sensor_map

__all__ = ["EXCITATIONS", "TIME_BASES", "Measurement", "classify_excitation",
           "measurement_from_recording", "sensor_map", "stabilized_variance", "test_frf"]
