"""Writers: ROS 2 CDR MCAP, JSON-block MCAP, CSV and Parquet (``write_log``).

Used by the virtual rig and the round-trip tests. MCAP files are written with the
``mcap`` library's writer (zstd chunks, CRCs, message indexes and a summary), the
message records and indexes of all messages built at once into its chunks (the bytes of
one ``add_message`` call each); CDR payloads are encoded with numpy, all samples of a
stream at once.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from hopperid.errors import StreamError
from hopperid.ingest.json_mcap import JSON_SCHEMA, SCHEMA_NAME, encode_blocks
from hopperid.ingest.mcap_file import CHANNELS_KEY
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


#: A message record's opcode, length, channel id, sequence, log and publish time.
_MESSAGE_HEADER = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                            ("log_time", "<u8"), ("publish_time", "<u8")])


def _write_ordered(writer: Writer, ids: Sequence[int], stamps: Sequence[np.ndarray], payloads: Sequence[Sequence[bytes]]) -> None:
    """Add every message to ``writer`` in log-time order (ties: stream order, then sample order).

    The bytes are those of ``writer.add_message`` called message by message
    (:func:`_add_one_by_one`, kept for an mcap whose writer lacks the state
    :func:`_add_in_chunks` fills), built for all messages at once: the per-message calls
    were most of a simulated log's time (tests/ingest/test_roundtrip.py compares them)."""
    which = np.concatenate([np.full(s.size, k, np.int64) for k, s in enumerate(stamps)]) if stamps else np.zeros(0, np.int64)
    sample = np.concatenate([np.arange(s.size) for s in stamps]) if stamps else np.zeros(0, np.int64)
    times = np.concatenate(stamps) if stamps else np.zeros(0, np.int64)
    order = np.argsort(times, kind="stable")
    which, sample, times = which[order], sample[order], times[order]
    data = [payloads[k][i] for k, i in zip(which.tolist(), sample.tolist())]
    channel = np.asarray(ids, np.int64)[which] if len(ids) else np.zeros(0, np.int64)
    state = all(hasattr(writer, f"_Writer__{a}") for a in ("chunk_builder", "statistics", "finalize_chunk", "chunk_size"))
    add = _add_in_chunks if state and writer._Writer__chunk_builder is not None else _add_one_by_one
    add(writer, channel, sample & 0xFFFFFFFF, times, data)


def _add_one_by_one(writer: Writer, channel: np.ndarray, sequence: np.ndarray, times: np.ndarray, data: list[bytes]) -> None:
    """``writer.add_message`` for each message (the reference :func:`_add_in_chunks` matches)."""
    for c, i, t, d in zip(channel.tolist(), sequence.tolist(), times.tolist(), data):
        writer.add_message(channel_id=c, log_time=t, publish_time=t, sequence=i, data=d)


def _message_records(channel: np.ndarray, sequence: np.ndarray, times: np.ndarray, data: list[bytes]) -> tuple[bytes, np.ndarray]:
    """MCAP message records, concatenated, and the offset of each record in them [bytes]."""
    sizes = np.fromiter(map(len, data), np.int64, len(data))
    header = np.zeros(len(data), _MESSAGE_HEADER)
    header["op"], header["length"], header["channel"] = 0x05, 22 + sizes, channel
    header["sequence"], header["log_time"], header["publish_time"] = sequence, times, times
    size, packed = _MESSAGE_HEADER.itemsize, header.tobytes()
    parts: list[bytes] = [b""] * (2 * len(data))
    parts[0::2] = [packed[k:k + size] for k in range(0, len(packed), size)]
    parts[1::2] = data
    return b"".join(parts), np.cumsum(size + sizes) - size - sizes


class _MessageIndex:
    """A chunk's message index record of one channel, its (log time, offset) pairs as two
    arrays: written as mcap's ``MessageIndex.write`` writes its list of pairs."""

    def __init__(self, channel_id: int):
        self.channel_id, self.times, self.offsets = channel_id, [], []

    def write(self, stream) -> None:
        from mcap.opcode import Opcode

        pairs = np.column_stack([np.concatenate(self.times), np.concatenate(self.offsets)]).astype("<u8")
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(pairs.size * 8)
        stream.write(pairs.tobytes())
        stream.finish_record()


def _add_in_chunks(writer: Writer, channel: np.ndarray, sequence: np.ndarray, times: np.ndarray, data: list[bytes]) -> None:
    """What ``writer.add_message`` does message by message, chunk by chunk: the chunk
    builder's records, message indexes and times and the file's statistics, a chunk
    finished once its records pass the chunk size (mcap's own ``Writer`` state)."""
    builder, stats = writer._Writer__chunk_builder, writer._Writer__statistics
    records, starts = _message_records(channel, sequence, times, data)
    if times.size:
        stats.message_start_time = int(times.min()) if stats.message_count == 0 else min(stats.message_start_time, int(times.min()))
        stats.message_end_time = max(stats.message_end_time, int(times.max()))
    for c in dict.fromkeys(channel.tolist()):                 # first-seen order, as add_message counts
        stats.channel_message_counts[c] += int(np.count_nonzero(channel == c))
    stats.message_count += int(times.size)
    ends = np.append(starts[1:], len(records))
    first = 0
    while first < times.size:
        base = builder.count - int(starts[first])                  # chunk offset of record ``first``
        past = np.flatnonzero(base + ends[first:] > writer._Writer__chunk_size)
        last = first + int(past[0]) if past.size else times.size - 1
        span = slice(first, last + 1)
        builder.message_start_time = int(times[span].min()) if builder.num_messages == 0 else min(builder.message_start_time, int(times[span].min()))
        builder.message_end_time = max(builder.message_end_time, int(times[span].max()))
        for c in dict.fromkeys(channel[span].tolist()):
            mine = np.flatnonzero(channel[span] == c) + first
            index = builder.message_indices.setdefault(c, _MessageIndex(c))
            index.times.append(times[mine])
            index.offsets.append(base + starts[mine])
        builder.num_messages += last + 1 - first
        builder.record_writer.write(records[int(starts[first]):int(ends[last])])
        if past.size:
            writer._Writer__finalize_chunk()
        first = last + 1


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
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="hopperid")
        schema_ids, ids, stamps, payloads = {}, [], [], []
        for s in recording.streams:
            _check_stamps(s)
            if s.message_type not in ROS2MSG:
                raise StreamError(f"{s.topic}: cannot write {s.message_type!r} as ROS 2 CDR; use format='json'")
            if s.message_type not in schema_ids:
                schema_ids[s.message_type] = writer.register_schema(s.message_type, "ros2msg", ROS2MSG[s.message_type].encode())
            all_channels = tuple(c for c, _ in KNOWN_CHANNELS[s.message_type])
            meta = {} if s.channels == all_channels else {CHANNELS_KEY: ",".join(s.channels)}
            ids.append(writer.register_channel(s.topic, "cdr", schema_ids[s.message_type], meta))
            rows = encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values, s.topic.rstrip("/").rsplit("/", 1)[-1])
            payloads.append([r.tobytes() for r in rows])
            stamps.append(s.stamp_ns)
        _write_ordered(writer, ids, stamps, payloads)
        writer.finish()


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
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="", library="hopperid")
        schema_id = writer.register_schema(SCHEMA_NAME, "jsonschema", json.dumps(JSON_SCHEMA).encode())
        ids, stamps, payloads = [], [], []
        for s in recording.streams:
            _check_stamps(s)
            ids.append(writer.register_channel(s.topic, "json", schema_id))
            blocks = encode_blocks(s.stamp_ns, s.channels, s.units, s.values, s.message_type, block_samples)
            stamps.append(np.asarray([t for t, _ in blocks], np.int64))
            payloads.append([p for _, p in blocks])
        _write_ordered(writer, ids, stamps, payloads)
        writer.finish()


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
