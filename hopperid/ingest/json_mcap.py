"""JSON sample blocks in MCAP (message encoding "json", schema encoding "jsonschema").

Each message holds a block of samples of one topic (docs/formats.md)::

    {"channels": ["linear_acceleration.x", ...], "units": ["m/s^2", ...],
     "values": [[...], ...],                 # channels x samples
     "stamps_ns": [...]                      # or "t0_ns" + "sample_rate_hz"
     "message_type": "sensor_msgs/msg/Imu"}  # optional
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from hopperid.errors import LogFormatError
from hopperid.ingest.ros2 import Part
from hopperid.ingest.units import to_si

SCHEMA_NAME = "hopperid/SampleBlock"
BLOCK_KEYS = frozenset({"channels", "units", "values", "stamps_ns", "t0_ns", "sample_rate_hz", "message_type"})
JSON_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SCHEMA_NAME,
    "type": "object",
    "required": ["channels", "units", "values"],
    "additionalProperties": False,
    "properties": {
        "channels": {"type": "array", "items": {"type": "string"}},
        "units": {"type": "array", "items": {"type": "string"}},
        "values": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
        "stamps_ns": {"type": "array", "items": {"type": "integer"}},
        "t0_ns": {"type": "integer"},
        "sample_rate_hz": {"type": "number", "exclusiveMinimum": 0},
        "message_type": {"type": "string"},
    },
}


def block_stamps(block: Mapping[str, Any], n: int, where: str) -> np.ndarray:
    """Stamps [ns] of a block: ``stamps_ns``, or ``t0_ns + rint(i * 1e9 / sample_rate_hz)``."""
    if "stamps_ns" in block:
        if "t0_ns" in block or "sample_rate_hz" in block:
            raise LogFormatError(f"{where}: give either stamps_ns or t0_ns + sample_rate_hz, not both")
        stamps = np.asarray(block["stamps_ns"], dtype=np.int64)
    elif "t0_ns" in block and "sample_rate_hz" in block:
        rate = float(block["sample_rate_hz"])
        if not rate > 0:
            raise LogFormatError(f"{where}: sample_rate_hz must be > 0, got {rate!r}")
        stamps = int(block["t0_ns"]) + np.rint(np.arange(n) * (1e9 / rate)).astype(np.int64)
    else:
        raise LogFormatError(f"{where}: block needs stamps_ns, or t0_ns and sample_rate_hz")
    if stamps.shape != (n,):
        raise LogFormatError(f"{where}: {stamps.size} stamps for {n} samples")
    return stamps


def parse_block(payload: bytes, where: str) -> tuple[Part, str]:
    """One JSON block -> (Part in SI units, message type or "")."""
    try:
        block = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise LogFormatError(f"{where}: not a JSON sample block ({exc})") from None
    if not isinstance(block, dict):
        raise LogFormatError(f"{where}: a JSON sample block must be an object")
    unknown = sorted(set(block) - BLOCK_KEYS)
    if unknown or not {"channels", "units", "values"} <= set(block):
        raise LogFormatError(f"{where}: unknown keys {unknown} or missing channels/units/values in the block")
    channels, units = tuple(block["channels"]), tuple(block["units"])
    try:
        values = np.asarray(block["values"], dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise LogFormatError(f"{where}: values are not a channels x samples array of numbers ({exc})") from None
    values = values.reshape(len(channels), -1) if values.size == 0 else values
    if values.ndim != 2 or values.shape[0] != len(channels) or len(units) != len(channels):
        raise LogFormatError(f"{where}: {len(channels)} channels, {len(units)} units, values of shape {values.shape}")
    stamps = block_stamps(block, values.shape[1], where)
    si, notes = [], []
    for c, (ch, unit) in enumerate(zip(channels, units)):
        v, u, note = to_si(values[c], ch, unit, where)
        values[c] = v
        si.append(u)
        notes += [note] if note else []
    return Part(stamps, values, channels, tuple(si), notes=tuple(notes)), str(block.get("message_type", ""))


def decode_json(buf: np.ndarray, start: np.ndarray, length: np.ndarray, where: str) -> tuple[Part, str]:
    """Decode the JSON blocks of one topic in one MCAP chunk, joined in file order."""
    parts, mtype = [], ""
    for i, (a, n) in enumerate(zip(start.tolist(), length.tolist())):
        part, mtype = parse_block(buf[a: a + n].tobytes(), f"{where}, message {i}")
        if parts and (part.channels, part.units) != (parts[0].channels, parts[0].units):
            raise LogFormatError(f"{where}, message {i}: channels or units differ from the topic's first block")
        parts.append(part)
    first = parts[0]
    notes = tuple(dict.fromkeys(n for p in parts for n in p.notes))
    return Part(np.concatenate([p.stamp_ns for p in parts]), np.concatenate([p.values for p in parts], axis=1), first.channels, first.units, notes=notes), mtype


def encode_blocks(stamp_ns: np.ndarray, channels: tuple[str, ...], units: tuple[str, ...], values: np.ndarray, message_type: str, block_samples: int) -> list[tuple[int, bytes]]:
    """Split a stream into JSON blocks of ``block_samples``: [(first stamp [ns], payload)]."""
    out = []
    for a in range(0, max(stamp_ns.size, 1), block_samples):
        sl = slice(a, a + block_samples)
        block = {"message_type": message_type, "channels": list(channels), "units": list(units),
                 "stamps_ns": stamp_ns[sl].tolist(), "values": values[:, sl].tolist()}
        first = int(stamp_ns[a]) if stamp_ns.size else 0
        out.append((first, json.dumps(block, allow_nan=True).encode()))
    return out
