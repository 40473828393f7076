"""hopperid: experimental data reconciliation for the vibrating hopper of a
fertilizer-applying machine (Nukeshev et al., "Forced vibrations of the hopper of
fertilizer applying machine").

The Python API mirrors the command line; each stage's function is reachable from here:

- ``read_model``, ``assemble``, ``modal_analysis`` (model; ``hopperid modes``)
- ``read_log``, ``load_setup`` (ingest; ``hopperid ingest``)
- ``simulate_test`` (the virtual rig; ``hopperid simulate``)
- ``identify_logs`` (FRFs and modes; ``hopperid identify``)
- ``update_from_identification`` (model updating; ``hopperid update``)
- ``write_review`` (the rerun recording; ``hopperid review``)
- ``run``, ``run_campaign`` (pipelines; ``hopperid run``)
- ``design`` (supports that keep the modes clear of the operating band; ``hopperid design``)

Names are imported on first use, so ``import hopperid`` stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "read_model": "hopperid.model",
    "assemble": "hopperid.model",
    "modal_analysis": "hopperid.model",
    "read_log": "hopperid.ingest",
    "load_setup": "hopperid.ingest",
    "simulate_test": "hopperid.rig.simulate",
    "identify_logs": "hopperid.experiment.identify",
    "update_from_identification": "hopperid.experiment.update",
    "write_review": "hopperid.review",
    "run": "hopperid.pipeline.run",
    "run_campaign": "hopperid.pipeline.campaign",
    "design": "hopperid.design",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'hopperid' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
