"""Experiment-level identification: several tests -> one set of modes, paired with the model.

- :mod:`~hopperid.experiment.identify`: the modes of each test (pLSCF, ERA or peak picking on
  its FRF), the shapes mapped to the model's coordinates where the sensors resolve them
  (an SVD of the sensor map), the quality gate, modes merged across tests and paired with
  the model's (:func:`identify_logs`, :func:`identify_recordings`);
- :mod:`~hopperid.experiment.quality`: coherence screened against the model's expected
  response (a low coherence where little response is expected is not a fault);
- :mod:`~hopperid.experiment.update`: model updating to the identified tests' FRFs
  (:func:`update_from_identification`, :func:`update_from_logs`);
- :mod:`~hopperid.experiment.uff_identify`: the same identification from universal-file FRFs.

It imports the stages below it (``model``, ``ingest``, ``frf``, ``measurement``, ``modal``,
``updating``, ``exchange``), never ``pipeline``.
"""

from typing import Any

from hopperid.experiment.identify import Identification, IdentifiedMode, MergedMode, \
    TestIdentification, identify_logs, identify_recordings


def __getattr__(name: str) -> Any:
    """The updating entry points, imported on first use: ``hopperid identify`` needs
    neither the updating stage nor the scipy.stats it loads."""
    if name in ("update_from_identification", "update_from_logs"):
        from hopperid.experiment import update

        return getattr(update, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Identification", "IdentifiedMode", "MergedMode", "TestIdentification", "identify_logs",
           "identify_recordings", "update_from_identification", "update_from_logs"]
