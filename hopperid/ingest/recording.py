"""The canonical recording: streams of exactly stamped samples, channels x samples.

Every reader returns a :class:`Recording`; every writer takes one. Arrays held by the
frozen dataclasses are made read-only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hopperid.errors import StreamError
from hopperid.ingest.checks import StreamChecks, check_stream

IMU = "sensor_msgs/msg/Imu"
WRENCH = "geometry_msgs/msg/WrenchStamped"
FLOAT64 = "std_msgs/msg/Float64"

_XYZ = ("x", "y", "z")
#: Channels and units of the message types with a fixed layout.
KNOWN_CHANNELS: Mapping[str, tuple[tuple[str, str], ...]] = {
    IMU: tuple((f"linear_acceleration.{a}", "m/s^2") for a in _XYZ)
    + tuple((f"angular_velocity.{a}", "rad/s") for a in _XYZ),
    WRENCH: tuple((f"wrench.force.{a}", "N") for a in _XYZ)
    + tuple((f"wrench.torque.{a}", "N m") for a in _XYZ),
    FLOAT64: (("data", ""),),
}


def _frozen(a: np.ndarray, dtype: type) -> np.ndarray:
    """A read-only view of ``a`` as ``dtype`` (no copy when it already has that dtype)."""
    view = np.asarray(a, dtype=dtype).view()
    view.setflags(write=False)
    return view


@dataclass(frozen=True)
class Stream:
    """One topic: exact stamps and channels x samples values.

    Attributes
    ----------
    topic : str
    message_type : str
        e.g. ``"sensor_msgs/msg/Imu"``.
    encoding : str
        ``"ros2"``, ``"json"``, ``"csv"`` or ``"parquet"``.
    stamp_ns : ndarray of int64, shape (samples,)
        Exact stamps [ns] (header stamps; log time for messages without a header).
    time_s : ndarray of float64, shape (samples,)
        ``stamp_ns * 1e-9`` [s].
    channels : tuple of str
        Channel names, e.g. ``"linear_acceleration.x"``.
    units : tuple of str
        Unit per channel (``"m/s^2"``, ``"rad/s"``, ``"N"``, ``"N m"``; ``""`` unknown).
    values : ndarray of float64, shape (channels, samples)
        Raw values as logged (accelerometers: specific force, +9.81 m/s^2 up at rest).
    source : str
        File the stream was read from.
    checks : StreamChecks
    """

    topic: str
    message_type: str
    encoding: str
    stamp_ns: np.ndarray
    time_s: np.ndarray
    channels: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    source: str
    checks: StreamChecks

    def __post_init__(self) -> None:
        object.__setattr__(self, "stamp_ns", _frozen(self.stamp_ns, np.int64))
        object.__setattr__(self, "time_s", _frozen(self.time_s, np.float64))
        object.__setattr__(self, "values", _frozen(self.values, np.float64))
        n = self.stamp_ns.shape[0]
        if self.values.shape != (len(self.channels), n) or self.time_s.shape != (n,):
            raise StreamError(
                f"{self.topic}: values {self.values.shape}, time {self.time_s.shape} do not match "
                f"{len(self.channels)} channels x {n} samples"
            )
        if len(self.units) != len(self.channels):
            raise StreamError(f"{self.topic}: {len(self.units)} units for {len(self.channels)} channels")

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.stamp_ns.shape[0])

    @property
    def duration_s(self) -> float:
        """Last minus first stamp [s] (0 for fewer than two samples)."""
        return float(self.stamp_ns[-1] - self.stamp_ns[0]) * 1e-9 if self.samples > 1 else 0.0


def make_stream(
    topic: str,
    message_type: str,
    encoding: str,
    stamp_ns: np.ndarray,
    channels: Sequence[str],
    units: Sequence[str],
    values: np.ndarray,
    source: str,
    full_scale: Sequence[float] | None = None,
) -> Stream:
    """Build a :class:`Stream`, deriving ``time_s`` and computing its checks.

    Parameters
    ----------
    topic, message_type, encoding : str
        See :class:`Stream`.
    stamp_ns : ndarray of int64, shape (samples,)
        Stamps [ns].
    channels, units : sequence of str
        One name and one unit per channel.
    values : ndarray of float64, shape (channels, samples)
    source : str
        File the samples come from.
    full_scale : sequence of float, optional
        Declared full scale per channel (nan: none), used by the clipping check.

    Returns
    -------
    Stream
    """
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64).reshape(len(channels), stamp_ns.shape[0])
    checks = check_stream(topic, stamp_ns, values, channels, full_scale)
    return Stream(
        topic=topic, message_type=message_type, encoding=encoding, stamp_ns=stamp_ns,
        time_s=stamp_ns * 1e-9, channels=tuple(channels), units=tuple(units),
        values=values, source=source, checks=checks,
    )


def recheck(stream: Stream, full_scale: Sequence[float] | None = None) -> Stream:
    """Return ``stream`` with its checks recomputed.

    Parameters
    ----------
    stream : Stream
    full_scale : sequence of float, optional
        Declared full scale per channel (nan: none); default the stream's current one.
    """
    fs = stream.checks.full_scale if full_scale is None else full_scale
    return replace(stream, checks=check_stream(stream.topic, stream.stamp_ns, stream.values, stream.channels, fs))


@dataclass(frozen=True)
class ReadReport:
    """How reading one file went.

    Attributes
    ----------
    source : str
    messages_read : int
        Messages (or table rows, or JSON sample blocks) decoded into streams.
    messages_recovered : int
        Messages saved from a damaged or incomplete file (0 when the file was complete
        and undamaged).
    complete : bool
        The file was read to its end marker (MCAP: footer and magic) without damage.
    stopped_at_byte : int
        Byte offset where reading stopped (-1 when it did not stop early).
    stopped_at_record : str
        Record where reading stopped, e.g. ``"Chunk #3"`` (``""`` when it did not).
    reason : str
        Why reading stopped or what was damaged (``""`` when nothing was).
    messages_lost : int
        Messages known lost (from the message indexes of skipped chunks; -1 unknown).
    """

    source: str
    messages_read: int
    messages_recovered: int = 0
    complete: bool = True
    stopped_at_byte: int = -1
    stopped_at_record: str = ""
    reason: str = ""
    messages_lost: int = 0


@dataclass(frozen=True)
class Recording:
    """Streams read from one or more files, with what happened to them.

    Attributes
    ----------
    sources : tuple of str
    streams : tuple of Stream
    warnings : tuple of str
        Reading warnings and every stream's check warnings.
    history : tuple of str
        What was done to the data, in order.
    reads : tuple of ReadReport
        One per source file.
    """

    sources: tuple[str, ...]
    streams: tuple[Stream, ...]
    warnings: tuple[str, ...] = ()
    history: tuple[str, ...] = ()
    reads: tuple[ReadReport, ...] = field(default=())

    @property
    def topics(self) -> tuple[str, ...]:
        """Topics in stream order."""
        return tuple(s.topic for s in self.streams)


def get_stream(recording: Recording, topic: str) -> Stream:
    """Return the stream of ``topic``.

    Parameters
    ----------
    recording : Recording
    topic : str

    Raises
    ------
    StreamError
        No such topic; the message lists the topics there are.
    """
    for s in recording.streams:
        if s.topic == topic:
            return s
    raise StreamError(
        f"no stream {topic!r} in {', '.join(recording.sources) or 'the recording'}; "
        f"topics: {', '.join(recording.topics) or 'none'}"
    )


def _join(parts: Sequence[Stream]) -> tuple[Stream, str]:
    first = parts[0]
    for p in parts[1:]:
        if (p.message_type, p.channels, p.units) != (first.message_type, first.channels, first.units):
            raise StreamError(
                f"{first.topic}: cannot join {p.source} to {first.source}: message type, "
                "channels or units differ"
            )
    stamps = np.concatenate([p.stamp_ns for p in parts])
    values = np.concatenate([p.values for p in parts], axis=1)
    joined = make_stream(first.topic, first.message_type, first.encoding, stamps, first.channels,
                         first.units, values, ";".join(p.source for p in parts), first.checks.full_scale)
    note = f"joined {first.topic} from " + ", ".join(f"{p.source} ({p.samples} samples)" for p in parts)
    return joined, note


def merge_recordings(recordings: Sequence[Recording]) -> Recording:
    """Merge recordings of several files into one.

    Parameters
    ----------
    recordings : sequence of Recording

    Returns
    -------
    Recording
        Sources, warnings, history and read reports of all, in order.

    Notes
    -----
    A topic found in several files is joined in the order given (for split logs), which
    is recorded in the history; its checks are recomputed, so overlapping or out-of-order
    files show up as backward stamps. Streams must agree on type, channels and units.
    """
    by_topic: dict[str, list[Stream]] = {}
    for r in recordings:
        for s in r.streams:
            by_topic.setdefault(s.topic, []).append(s)
    streams, history = [], [h for r in recordings for h in r.history]
    warnings = [w for r in recordings for w in r.warnings]
    for parts in by_topic.values():
        if len(parts) == 1:
            streams.append(parts[0])
            continue
        joined, note = _join(parts)
        streams.append(joined)
        history.append(note)
        warnings.extend(joined.checks.warnings)
    return Recording(
        sources=tuple(s for r in recordings for s in r.sources), streams=tuple(streams),
        warnings=tuple(dict.fromkeys(warnings)), history=tuple(history),
        reads=tuple(x for r in recordings for x in r.reads),
    )
