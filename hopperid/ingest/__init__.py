"""Ingest: read the rig's accelerometer and force logs (MCAP ROS 2 / JSON, CSV, Parquet)
into a canonical :class:`Recording`, check the streams, recover damaged files, write logs.

Names are imported on first use (PEP 562), so that reading an MCAP file does not load
pandas (tables), scipy.signal (band-limited resampling) or the MCAP writer.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "StreamChecks": "checks", "check_stream": "checks",
    "channel_means": "preprocess", "remove_mean": "preprocess",
    "to_common_time_base": "preprocess",
    "read_log": "readers", "read_logs": "readers",
    "ReadReport": "recording", "Recording": "recording", "Stream": "recording", "get_stream": "recording",
    "make_stream": "recording", "merge_recordings": "recording",
    "TestSetup": "setup", "full_scales": "setup", "load_setup": "setup",
    "write_log": "writers",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'hopperid.ingest' has no attribute {name!r}")
    return getattr(importlib.import_module(f"hopperid.ingest.{_EXPORTS[name]}"), name)
