"""ROS 2 CDR payloads: vectorized decoding and encoding of the fixed layouts
(sensor_msgs/msg/Imu, geometry_msgs/msg/WrenchStamped, std_msgs/msg/Float64) and the
generic ``mcap_ros2`` decoder for every other message type.

CDR layout (little-endian, see docs/formats.md): a 4-byte encapsulation header
``00 01 00 00``; alignment counts from byte 4. A std_msgs/Header is int32 sec, uint32
nanosec, uint32 string length (with the NUL), the frame_id bytes, then padding to 8.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from mcap.records import Schema

from hopperid.errors import StreamError
from hopperid.ingest.recording import FLOAT64, IMU, KNOWN_CHANNELS, WRENCH
from hopperid.ingest.recover import gather_as

#: Per fixed type: (payload bytes after the header alignment, ((channel, byte offset after alignment), ...)).
_IMU_OFF = {"linear_acceleration": 200, "angular_velocity": 104}
FIXED_LAYOUTS: dict[str, tuple[int, tuple[tuple[str, int], ...]]] = {
    IMU: (296, tuple((f"{g}.{a}", o + 8 * i) for g, o in _IMU_OFF.items() for i, a in enumerate("xyz"))),
    WRENCH: (48, tuple((f"wrench.{g}.{a}", 24 * j + 8 * i) for j, g in enumerate(("force", "torque")) for i, a in enumerate("xyz"))),
}
CDR_LE = 0x0100  # encapsulation bytes 00 01 (CDR, little-endian) read as a little-endian uint16


@dataclass(frozen=True)
class Part:
    """Decoded samples of one topic from one block of messages.

    ``values`` is channels x samples; ``generic`` counts messages that needed the generic
    decoder; ``failed`` lists messages that could not be decoded at all (with why);
    ``notes`` says what was done to the values (unit conversions).
    """

    stamp_ns: np.ndarray
    values: np.ndarray
    channels: tuple[str, ...]
    units: tuple[str, ...]
    generic: int = 0
    failed: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()


def normalize_type(name: str) -> str:
    """``"sensor_msgs/Imu"`` -> ``"sensor_msgs/msg/Imu"``; other names unchanged."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def _fixed(buf: np.ndarray, start: np.ndarray, length: np.ndarray, log_time: np.ndarray, mtype: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decode fixed-layout payloads; returns (ok mask, stamp_ns, values[channel, sample])."""
    if mtype == FLOAT64:
        ok = (gather_as(buf, start, "<u2")[:, 0] == CDR_LE) & (length == 12)
        return ok, log_time, gather_as(buf, start + 4, "<f8")[:, 0][None, :]
    tail, fields = FIXED_LAYOUTS[mtype]
    head = gather_as(buf, start, "<u4", 4)  # encapsulation, header sec, nanosec, frame_id length
    align = (12 + head[:, 3].astype(np.int64) + 7) // 8 * 8
    ok = ((head[:, 0] & 0xFFFF) == CDR_LE) & (length >= 16) & (length == 4 + align + tail)
    stamp = head[:, 1].view(np.int32).astype(np.int64) * 1_000_000_000 + head[:, 2]
    offsets = np.array([off for _, off in fields])
    lo = int(offsets.min())
    if ok.all() and (align == align[0]).all():  # the usual case: one frame_id, one gather
        base = start + 4 + int(align[0]) + lo
        words = gather_as(buf, base, "<f8", (int(offsets.max()) + 8 - lo) // 8)
        return ok, stamp, np.ascontiguousarray(words[:, (offsets - lo) // 8].T)
    base = start + 4 + np.where(ok, align, 0)
    values = np.empty((len(fields), start.size), dtype=np.float64)
    for c0, c1, off in _runs(fields):  # consecutive float64 fields in one gather
        values[c0:c1] = gather_as(buf, base + off, "<f8", c1 - c0).T
    return ok, stamp, values


def _runs(fields: tuple[tuple[str, int], ...]) -> list[tuple[int, int, int]]:
    """Group fields at consecutive 8-byte offsets: [(first channel, end channel, offset)]."""
    runs: list[tuple[int, int, int]] = []
    for c, (_, off) in enumerate(fields):
        if runs and runs[-1][2] + 8 * (c - runs[-1][0]) == off:
            runs[-1] = (runs[-1][0], c + 1, runs[-1][2])
        else:
            runs.append((c, c + 1, off))
    return runs


def _get(obj: Any, path: str) -> float:
    for name in path.split("."):
        obj = getattr(obj, name)
    return float(obj)


def _leaves(obj: Any, prefix: str, out: dict[str, float]) -> None:
    """Numeric leaf fields of a decoded message, flattened to ``a.b[i]`` names."""
    if isinstance(obj, (bool, int, float, np.integer, np.floating)):
        out[prefix] = float(obj)
    elif isinstance(obj, (list, tuple, np.ndarray)):
        for i, v in enumerate(obj):
            _leaves(v, f"{prefix}[{i}]", out)
    elif hasattr(obj, "__slots__"):
        for name in obj.__slots__:
            if not (prefix == "" and name == "header"):
                _leaves(getattr(obj, name), f"{prefix}.{name}" if prefix else name, out)


def _stamp(obj: Any, log_time: int) -> int:
    stamp = getattr(getattr(obj, "header", None), "stamp", None)
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec) if stamp is not None else int(log_time)


def _decode_each(buf: np.ndarray, start: np.ndarray, length: np.ndarray, log_time: np.ndarray, schema: Schema, channels: Sequence[str] | None) -> tuple[list[int], list[int], list[dict[str, float]], list[str]]:
    """Decode payloads one by one: (indices decoded, stamps, field rows, failures)."""
    from mcap_ros2.decoder import DecoderFactory  # only for payloads off the fixed layouts

    kept, stamps, rows, failed = [], [], [], []
    try:
        decoder = DecoderFactory().decoder_for("cdr", schema)
    except Exception as exc:  # a schema text mcap_ros2 cannot parse
        return kept, stamps, rows, [f"{start.size} messages: schema {schema.name!r} cannot be parsed ({type(exc).__name__}: {exc})"]
    for i, (a, n, t) in enumerate(zip(start.tolist(), length.tolist(), log_time.tolist())):
        try:
            obj = decoder(buf[a: a + n].tobytes())
            row: dict[str, float] = {}
            if channels is None:
                _leaves(obj, "", row)
            else:
                row = {c: _get(obj, c) for c in channels}
        except Exception as exc:  # mcap_ros2 raises struct.error, McapROS2DecodeError, ...
            failed.append(f"message {i} ({type(exc).__name__}: {exc})")
            continue
        kept.append(i)
        rows.append(row)
        stamps.append(_stamp(obj, t))
    return kept, stamps, rows, failed


def _rows_to_values(rows: list[dict[str, float]], names: Sequence[str]) -> np.ndarray:
    return np.array([[r.get(c, np.nan) for r in rows] for c in names], dtype=np.float64).reshape(len(names), len(rows))


def decode_generic(buf: np.ndarray, start: np.ndarray, length: np.ndarray, log_time: np.ndarray, schema: Schema) -> Part:
    """Decode payloads of any ROS 2 type one by one with ``mcap_ros2``'s decoder.

    Every numeric leaf field (the header excepted) becomes a channel named by its dotted
    path (``a.b[i]``), in first-seen order; a field missing from some messages is nan
    there. Stamps are the header stamps, else the log times [ns]. Units are unknown ("").
    Arguments as for :func:`decode_cdr`.
    """
    _, stamps, rows, failed = _decode_each(buf, start, length, log_time, schema, None)
    names = tuple(dict.fromkeys(k for r in rows for k in r))
    return Part(np.asarray(stamps, np.int64), _rows_to_values(rows, names), names, ("",) * len(names), generic=len(rows), failed=tuple(failed))


def decode_cdr(buf: np.ndarray, start: np.ndarray, length: np.ndarray, log_time: np.ndarray, schema: Schema) -> Part:
    """Decode the CDR payloads of one topic in one block (file order kept).

    Fixed-layout types are decoded with numpy; payloads that do not match the layout
    (another encapsulation, an unexpected length) go to the generic decoder, as do all
    other types. Messages no decoder can read are left out and listed in ``failed``.

    Parameters
    ----------
    buf : ndarray of uint8
        Bytes holding the payloads.
    start, length : ndarray of int64, shape (messages,)
        Payload offsets into ``buf`` and lengths [bytes].
    log_time : ndarray of int64, shape (messages,)
        MCAP log times [ns] (the stamps of messages without a header).
    schema : mcap.records.Schema
        The ros2msg schema of the topic.

    Returns
    -------
    Part
    """
    mtype = normalize_type(schema.name)
    if mtype not in KNOWN_CHANNELS:
        return decode_generic(buf, start, length, log_time, schema)
    names = tuple(c for c, _ in KNOWN_CHANNELS[mtype])
    units = tuple(u for _, u in KNOWN_CHANNELS[mtype])
    ok, stamp, values = _fixed(buf, start, length, log_time, mtype)
    if ok.all():
        return Part(stamp, values, names, units)
    bad = np.flatnonzero(~ok)
    kept, stamps, rows, failed = _decode_each(buf, start[bad], length[bad], log_time[bad], schema, names)
    sel = bad[np.asarray(kept, dtype=np.int64)]
    stamp, values, ok = stamp.copy(), values.copy(), ok.copy()
    stamp[sel], values[:, sel], ok[sel] = stamps, _rows_to_values(rows, names), True
    failed = [f"message {bad[int(f.split()[1])]} {f.split(' ', 2)[2]}" if f.startswith("message ") else f for f in failed]
    return Part(stamp[ok], values[:, ok], names, units, generic=len(kept), failed=tuple(failed))


def _header_bytes(stamp_ns: np.ndarray, frame_id: str) -> tuple[np.ndarray, int]:
    """Encapsulation + std_msgs/Header bytes, one row per sample; and the aligned body size."""
    sec, nsec = np.divmod(np.asarray(stamp_ns, np.int64), 1_000_000_000)
    if sec.size and (sec.min() < -(2**31) or sec.max() >= 2**31):
        raise StreamError("stamps outside the int32 seconds range of ROS 2 headers")
    text = frame_id.encode() + b"\0"
    align = (12 + len(text) + 7) // 8 * 8
    head = np.zeros((sec.size, 4 + align), dtype=np.uint8)
    head[:, 1] = 1
    head[:, 4:16] = np.stack([sec.astype(np.int32).view(np.uint32), nsec.astype(np.uint32), np.full(sec.size, len(text), np.uint32)], axis=1).astype("<u4").view(np.uint8)
    head[:, 16: 16 + len(text)] = np.frombuffer(text, np.uint8)
    return head, align


def encode_cdr(message_type: str, stamp_ns: np.ndarray, channels: Sequence[str], values: np.ndarray, frame_id: str) -> np.ndarray:
    """Encode samples as CDR payloads, one row of bytes per sample.

    Channels the stream lacks are written as 0.0 (Imu orientation: the identity
    quaternion with orientation_covariance[0] = -1, "no estimate", as ROS asks).

    Parameters
    ----------
    message_type : str
        Imu, WrenchStamped or Float64.
    stamp_ns : ndarray of int64, shape (samples,)
        Header stamps [ns].
    channels : sequence of str
        Fields of the message type, one per row of ``values``.
    values : ndarray, shape (channels, samples)
    frame_id : str

    Returns
    -------
    ndarray of uint8, shape (samples, payload bytes)
    """
    values = np.asarray(values, np.float64)
    n = values.shape[1]
    if message_type == FLOAT64:
        out = np.zeros((n, 12), np.uint8)
        out[:, 1] = 1
        out[:, 4:] = values[0].astype("<f8").view(np.uint8).reshape(n, 8)
        return out
    if message_type not in FIXED_LAYOUTS:
        raise StreamError(f"cannot encode {message_type!r} as ROS 2 CDR (only {', '.join(KNOWN_CHANNELS)}); write JSON MCAP instead")
    tail, fields = FIXED_LAYOUTS[message_type]
    body = np.zeros((n, tail // 8), dtype="<f8")
    if message_type == IMU:
        body[:, 3], body[:, 4] = 1.0, -1.0  # orientation w; orientation_covariance[0]
    where = dict(fields)
    for c, name in enumerate(channels):
        if name not in where:
            raise StreamError(f"channel {name!r} is not a field of {message_type}")
        body[:, where[name] // 8] = values[c]
    head, _ = _header_bytes(stamp_ns, frame_id)
    return np.concatenate([head, body.view(np.uint8).reshape(n, tail)], axis=1)
