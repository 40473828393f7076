"""Writers: ROS 2 CDR MCAP, JSON-block MCAP, CSV and Parquet (``write_log``).

Used by the virtual rig and the round-trip tests. MCAP files are written by our own
vectorised writer (:mod:`hopperid.ingest.mcap_write`: zstd chunks, CRCs, message indexes
and a summary), byte for byte the file of the ``mcap`` library's ``Writer`` given the same
messages in log-time order (ties: stream order, then sample order); CDR payloads are
encoded with numpy, all samples of a stream at once.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hopperid.errors import StreamError
from hopperid.ingest.json_mcap import JSON_SCHEMA, SCHEMA_NAME, encode_blocks
from hopperid.ingest.mcap_file import CHANNELS_KEY
from hopperid.ingest.mcap_write import McapChannel, McapMessages, McapSchema, write_mcap
from hopperid.ingest.recording import FLOAT64, IMU, KNOWN_CHANNELS, WRENCH, Recording, Stream
from hopperid.ingest.ros2 import encode_cdr
from hopperid.ingest.tables import write_table

_SEP = "=" * 80 + "\n"
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
_VECTOR3 = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
#: ros2msg schema text per message type, dependencies appended as ``ros2 bag`` does.
ROS2MSG: dict[str, str] = {
    IMU: _SEP.join([
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
        _HEADER, _TIME, "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n", _VECTOR3,
    ]),
    WRENCH: _SEP.join([
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n", _HEADER, _TIME,
        "MSG: geometry_msgs/Wrench\ngeometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n", _VECTOR3,
    ]),
    FLOAT64: "float64 data\n",
}
FORMATS = ("ros2", "json", "csv", "parquet")


def _check_stamps(stream: Stream) -> None:
    if stream.samples and stream.stamp_ns.min() < 0:
        raise StreamError(f"{stream.topic}: negative stamps cannot be MCAP log times")


def write_ros2_mcap(recording: Recording, path: str | Path, *, chunk_size: int = 1024 * 1024) -> None:
    """Write Imu / WrenchStamped / Float64 streams as ROS 2 CDR messages in an MCAP file.

    Header stamps and log times are the stream's ``stamp_ns``; the frame_id is the last
    part of the topic. Channels a stream lacks are written as 0.0 and the channels it has
    are listed in the channel metadata (``hopperid.channels``) so the reader returns them only.

    Parameters
    ----------
    recording : Recording
        Streams of type Imu, WrenchStamped or Float64, stamps >= 0 [ns].
    path : str or Path
    chunk_size : int
        Uncompressed chunk size [bytes] (zstd).

    Raises
    ------
    StreamError
        Another message type, negative stamps, or a channel the type does not have.
    """
    schema_ids: dict[str, int] = {}
    channels, messages = [], []
    for s in recording.streams:
        _check_stamps(s)
        if s.message_type not in ROS2MSG:
            raise StreamError(f"{s.topic}: cannot write {s.message_type!r} as ROS 2 CDR; use format='json'")
        schema_ids.setdefault(s.message_type, len(schema_ids) + 1)
        all_channels = tuple(c for c, _ in KNOWN_CHANNELS[s.message_type])
        meta = {} if s.channels == all_channels else {CHANNELS_KEY: ",".join(s.channels)}
        channels.append(McapChannel(s.topic, "cdr", schema_ids[s.message_type], meta))
        rows = encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values, s.topic.rstrip("/").rsplit("/", 1)[-1])
        messages.append(McapMessages.of_rows(s.stamp_ns, rows))
    schemas = [McapSchema(t, "ros2msg", ROS2MSG[t].encode()) for t in schema_ids]
    with open(path, "wb") as f:
        write_mcap(f, profile="ros2", library="hopperid", schemas=schemas, channels=channels, messages=messages, chunk_size=chunk_size)


def write_json_mcap(recording: Recording, path: str | Path, *, block_samples: int = 1000, chunk_size: int = 1024 * 1024) -> None:
    """Write every stream as JSON sample blocks (docs/formats.md) in an MCAP file.

    Stamps are written exactly (``stamps_ns``); floats as shortest round-trip text, so
    values read back bit-identical (NaN and inf as the JSON extensions NaN / Infinity).

    Parameters
    ----------
    recording : Recording
    path : str or Path
    block_samples : int
        Samples per JSON message.
    chunk_size : int
        Uncompressed chunk size [bytes] (zstd).
    """
    if block_samples < 1:
        raise ValueError(f"{block_samples=} must be >= 1")
    channels, messages = [], []
    for s in recording.streams:
        _check_stamps(s)
        channels.append(McapChannel(s.topic, "json", 1))
        blocks = encode_blocks(s.stamp_ns, s.channels, s.units, s.values, s.message_type, block_samples)
        messages.append(McapMessages.of_bytes(np.asarray([t for t, _ in blocks], np.int64), [p for _, p in blocks]))
    schemas = [McapSchema(SCHEMA_NAME, "jsonschema", json.dumps(JSON_SCHEMA).encode())]
    with open(path, "wb") as f:
        write_mcap(f, profile="", library="hopperid", schemas=schemas, channels=channels, messages=messages, chunk_size=chunk_size)


def write_log(recording: Recording, path: str | Path, format: str | None = None) -> None:
    """Write a recording to ``path``.

    Parameters
    ----------
    recording : Recording
    path : str or Path
    format : {"ros2", "json", "csv", "parquet"}, optional
        Default from the extension: ``.csv``, ``.parquet``; ``.mcap`` is ROS 2 CDR.
    """
    suffix = Path(path).suffix.lower()
    fmt = format or {".csv": "csv", ".parquet": "parquet", ".mcap": "ros2"}.get(suffix)
    if fmt not in FORMATS:
        raise ValueError(f"cannot tell the format of {path!s}: give format= one of {FORMATS}")
    if fmt == "ros2":
        write_ros2_mcap(recording, path)
    elif fmt == "json":
        write_json_mcap(recording, path)
    else:
        write_table(recording, path, fmt)
