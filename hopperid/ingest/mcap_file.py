"""Read an MCAP file (ROS 2 CDR and JSON-block channels) into a :class:`Recording`."""

from __future__ import annotations

from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np
from mcap.records import Channel, Schema

from hopperid.ingest.json_mcap import decode_json
from hopperid.ingest.mcap_fast import scan_clean
from hopperid.ingest.recording import KNOWN_CHANNELS, Recording, Stream, make_stream
from hopperid.ingest.recover import MessageBlock, scan_mcap
from hopperid.ingest.ros2 import Part, decode_cdr, normalize_type

#: Channel metadata key listing the channels a writer stored (comma separated); the
#: reader keeps only those of a fixed-layout message.
CHANNELS_KEY = "hopperid.channels"

FullScale = Mapping[str, Mapping[str, float]]

#: Decoded bytes of one topic gathered before they are joined into one block, as they
#: come: a block is above the CLI's 4 MiB allocator threshold
#: (:func:`hopperid.memory.return_freed_arrays`), so it is a memory map of its own, and the
#: next batches' small parts reuse the heap the joined ones leave. Joined only at the end,
#: every part of a long log was on the heap at once and its space stayed with the process:
#: reading the 240 s chirp log (93 MiB decoded) peaked at 220 MiB, 189 MiB joined as they
#: come (both with the file's pages dropped once read, :func:`mcap_fast._forget`).
JOIN_BYTES = 4 * 2**20


def _unsupported(n: int, why: str) -> tuple[Part, str]:
    empty = Part(np.zeros(0, np.int64), np.zeros((0, 0)), (), (), failed=(f"{n} messages: {why}",))
    return empty, ""


def _decode_topic(block: MessageBlock, idx: np.ndarray, channel: Channel | None, schema: Schema | None, path: str) -> tuple[Part, str]:
    args = (block.buffer, block.payload_start[idx], block.payload_length[idx])
    if channel is None:
        return _unsupported(idx.size, f"channel id {int(block.channel_id[idx[0]])} has no Channel record")
    if channel.message_encoding == "cdr" and schema is not None and schema.encoding == "ros2msg":
        return decode_cdr(*args, block.log_time_ns[idx], schema), normalize_type(schema.name)
    if channel.message_encoding == "json":
        return decode_json(*args, f"{path}, topic {channel.topic}, {block.origin}")
    enc = schema.encoding if schema is not None else "no schema"
    return _unsupported(idx.size, f"message encoding {channel.message_encoding!r} / schema {enc!r} is not supported")


def _decode_block(block: MessageBlock, schemas: dict[int, Schema], channels: dict[int, Channel], path: str) -> dict[int, tuple[Part, str]]:
    order = np.argsort(block.channel_id, kind="stable")
    ids, first = np.unique(block.channel_id[order], return_index=True)
    bounds = list(first) + [order.size]
    out = {}
    for k, cid in enumerate(ids.tolist()):
        idx = order[bounds[k]: bounds[k + 1]]
        channel = channels.get(cid)
        schema = schemas.get(channel.schema_id) if channel is not None else None
        out[cid] = _decode_topic(block, idx, channel, schema, path)
    return out


def _concat_parts(parts: list[Part]) -> Part:
    """Parts of one layout (the same channels) joined in order."""
    first = parts[0]
    return Part(
        np.concatenate([p.stamp_ns for p in parts]), np.concatenate([p.values for p in parts], axis=1),
        first.channels, first.units, generic=sum(p.generic for p in parts),
        failed=tuple(f for p in parts for f in p.failed), notes=tuple(dict.fromkeys(n for p in parts for n in p.notes)),
    )


def _join_parts(parts: list[Part], topic: str, path: str) -> Part:
    if all(p.channels == parts[0].channels for p in parts):
        return _concat_parts(parts)
    names = tuple(dict.fromkeys(c for p in parts for c in p.channels))
    units = dict(u for p in parts for u in zip(p.channels, p.units))
    values = []
    for p in parts:
        rows = {c: p.values[i] for i, c in enumerate(p.channels)}
        values.append(np.stack([rows.get(c, np.full(p.stamp_ns.size, np.nan)) for c in names]) if names else np.zeros((0, p.stamp_ns.size)))
    notes = [n for p in parts for n in p.notes]
    if any(p.channels != names for p in parts if p.stamp_ns.size):
        notes.append(f"{topic}: blocks carry different fields; missing ones set to nan")
    return Part(
        np.concatenate([p.stamp_ns for p in parts]), np.concatenate(values, axis=1),
        names, tuple(units[c] for c in names), generic=sum(p.generic for p in parts),
        failed=tuple(f for p in parts for f in p.failed), notes=tuple(dict.fromkeys(notes)),
    )


@dataclass
class _Topic:
    """One channel id's decoded parts in file order, the leading ones joined into blocks."""

    parts: list[Part] = field(default_factory=list)
    mtype: str = ""
    loose: int = 0         # parts at the end not joined yet
    loose_bytes: int = 0


def _collect(topics: dict[int, _Topic], decoded: dict[int, tuple[Part, str]]) -> None:
    """Add a block's decoded parts; a topic's loose parts of one layout are joined once
    they hold :data:`JOIN_BYTES` (the same Part at the end as joining all at once)."""
    for cid, (part, mtype) in decoded.items():
        t = topics.setdefault(cid, _Topic())
        t.parts.append(part)
        t.mtype = t.mtype or mtype
        t.loose += 1
        t.loose_bytes += part.values.nbytes + part.stamp_ns.nbytes
        tail = t.parts[-t.loose:]
        if t.loose_bytes >= JOIN_BYTES and all(p.channels == tail[0].channels for p in tail):
            t.parts[-t.loose:] = [_concat_parts(tail)]
            t.loose = t.loose_bytes = 0


def _select(part: Part, channel: Channel) -> Part:
    wanted = channel.metadata.get(CHANNELS_KEY)
    if not wanted:
        return part
    keep = [part.channels.index(c) for c in wanted.split(",") if c in part.channels]
    return replace(part, values=part.values[keep], channels=tuple(part.channels[i] for i in keep), units=tuple(part.units[i] for i in keep))


def _stream(part: Part, mtype: str, channel: Channel, path: str, full_scale: FullScale | None) -> Stream:
    enc = "json" if channel.message_encoding == "json" else "ros2"
    fs_map = (full_scale or {}).get(channel.topic, {})
    fs = [fs_map.get(c, np.nan) for c in part.channels]
    return make_stream(channel.topic, mtype, enc, part.stamp_ns, part.channels, part.units, part.values, path, fs)


def _empty_part(channel: Channel, schemas: dict[int, Schema]) -> tuple[Part, str]:
    schema = schemas.get(channel.schema_id)
    mtype = normalize_type(schema.name) if schema is not None and channel.message_encoding == "cdr" else ""
    known = KNOWN_CHANNELS.get(mtype, ())
    return Part(np.zeros(0, np.int64), np.zeros((len(known), 0)), tuple(c for c, _ in known), tuple(u for _, u in known)), mtype


def _failed_count(failed: tuple[str, ...]) -> int:
    """Messages behind failure notes: ``"N messages: why"`` counts N, ``"message i (why)"`` one."""
    return sum(int(f.split()[0]) if f.split()[0].isdigit() else 1 for f in failed)


def _topic_notes(part: Part, topic: str, path: str, where: str) -> tuple[list[str], list[str]]:
    warnings, history = [], [f"{topic}: {n}" for n in part.notes]
    if part.failed:
        warnings.append(f"{path}: {topic}: {_failed_count(part.failed)} messages not decoded, left out: " + "; ".join(part.failed[:5]))
    if part.generic and where in KNOWN_CHANNELS:
        warnings.append(f"{path}: {topic}: {part.generic} messages did not match the fixed {where} layout; decoded with the generic decoder")
    if part.stamp_ns.size == 0:
        warnings.append(f"{path}: {topic}: no messages")
    return warnings, history


def read_mcap(path: str, *, full_scale: FullScale | None = None) -> Recording:
    """Read an MCAP log: ROS 2 CDR and JSON-block channels, one stream per topic.

    Parameters
    ----------
    path : str
    full_scale : mapping, optional
        ``{topic: {channel: full scale}}`` for the clipping check (channel's unit).

    Returns
    -------
    Recording
        Samples in file order; damage is reported in ``warnings`` and ``reads``.

    Raises
    ------
    LogFormatError
        Not an MCAP file; damaged with nothing recoverable; a malformed JSON block.
    """
    path = str(path)
    topics: dict[int, _Topic] = {}
    clean = scan_clean(path, lambda b, s, c: _collect(topics, _decode_block(b, s, c, path)))
    if clean is not None:
        _, report, warnings, channels, schemas = clean
        del clean
    else:  # damaged or unusual: the recovering scanner, decoding in a worker thread
        topics.clear()   # what the fast path decoded before it gave up
        with ThreadPoolExecutor(max_workers=1) as pool:
            futures, report, warnings, channels, schemas = scan_mcap(
                path, lambda b, s, c: pool.submit(_decode_block, b, dict(s), dict(c), path))
            for future in futures:
                _collect(topics, future.result())
            del futures
    streams, history, dropped = [], [], 0
    for cid in sorted(set(channels) | set(topics)):
        topic = topics.pop(cid, None)
        if topic is None:
            part, mtype = _empty_part(channels[cid], schemas)
            topic = _Topic([part], mtype)
        channel = channels.get(cid)
        part = _join_parts(topic.parts, channel.topic if channel else f"channel {cid}", path)
        mtype = topic.mtype
        del topic   # each stream's blocks are released once joined (not all of them at the end)
        dropped += _failed_count(part.failed)
        if channel is None:
            warnings.append(f"{path}: channel id {cid}: {'; '.join(part.failed)}; left out")
            continue
        w, h = _topic_notes(part, channel.topic, path, mtype)
        warnings += w
        history += h
        s = _stream(_select(part, channel), mtype, channel, path, full_scale)
        streams.append(s)
        warnings += list(s.checks.warnings)
    report = replace(report, messages_read=report.messages_read - dropped)
    return Recording(sources=(path,), streams=tuple(streams), warnings=tuple(warnings), history=tuple(history), reads=(report,))
