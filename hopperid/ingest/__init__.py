"""Ingest: read the rig's accelerometer and force logs (MCAP ROS 2 / JSON, CSV, Parquet)
into a canonical :class:`Recording`, check the streams, recover damaged files, write logs.
"""

from hopperid.ingest.checks import StreamChecks, check_stream
from hopperid.ingest.preprocess import remove_mean, to_common_time_base
from hopperid.ingest.readers import read_log, read_logs
from hopperid.ingest.recording import ReadReport, Recording, Stream, get_stream, make_stream, merge_recordings
from hopperid.ingest.setup import TestSetup, full_scales, load_setup
from hopperid.ingest.writers import write_log

__all__ = [
    "ReadReport", "Recording", "Stream", "StreamChecks", "TestSetup", "check_stream", "full_scales",
    "get_stream", "load_setup", "make_stream", "merge_recordings", "read_log", "read_logs",
    "remove_mean", "to_common_time_base", "write_log",
]
