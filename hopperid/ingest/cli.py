"""``hopperid ingest LOG... [--setup SETUP.toml] [--json]``: what the logs hold and what is
wrong with them, per stream."""

from __future__ import annotations

import argparse
import math
import warnings
from typing import Any

from hopperid.formatting import json_text
from hopperid.ingest.logcache import read_log_cached
from hopperid.ingest.recording import Recording, Stream, merge_recordings
from hopperid.ingest.setup import TestSetup, full_scales, load_setup


def setup_warnings(recording: Recording, setup: TestSetup) -> list[str]:
    """Setup topics (and fields) missing from the logs, and log topics the setup does not name.

    A test drives one of the setup's excitations (a sweep log has no hammer topic): missing
    excitation topics are a problem only when none of them is in the logs.
    """
    have = {s.topic: s for s in recording.streams}
    out = []
    driven = any(e.topic in have for e in setup.excitations)
    for kind, items in (("sensor", setup.sensors), ("excitation", setup.excitations)):
        for item in items:
            stream = have.get(item.topic)
            if stream is None and not (kind == "excitation" and driven):
                out.append(f"{kind} {item.name}: topic {item.topic} is not in the logs")
            if stream is None:
                continue
            missing = [f for f in item.fields if f not in stream.channels]
            if missing:
                out.append(f"{kind} {item.name}: topic {item.topic} has no channel {', '.join(missing)}")
    named = set(setup.topics)
    out += [f"topic {t} in the logs is not in the setup {setup.path}" for t in recording.topics if t not in named]
    return out


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def stream_summary(s: Stream) -> dict[str, Any]:
    """The JSON summary of one stream."""
    c = s.checks
    return {
        "topic": s.topic, "message_type": s.message_type, "samples": s.samples,
        "sample_rate_hz": _num(c.sample_rate_hz), "duration_s": s.duration_s, "gaps": c.gaps,
        "gap_locations": [{"index": g.index, "time_s": g.time_s, "missing": g.missing} for g in c.gap_locations],
        "duplicates": c.duplicates, "backward": c.backward,
        "nonfinite": {x.channel: x.count for x in c.nonfinite}, "clipped": {x.channel: x.count for x in c.clipped},
        "source": s.source,
    }


def summary(recording: Recording, extra: list[str]) -> dict[str, Any]:
    """The ``--json`` document."""
    reads = [r.__dict__ for r in recording.reads]
    return {
        "streams": [stream_summary(s) for s in recording.streams],
        "warnings": list(recording.warnings) + extra,
        "read": {
            "messages_read": sum(r.messages_read for r in recording.reads),
            "messages_recovered": sum(r.messages_recovered for r in recording.reads),
            "complete": all(r.complete for r in recording.reads), "files": reads,
        },
        "history": list(recording.history),
    }


def text_report(doc: dict[str, Any]) -> str:
    """The table ``hopperid ingest`` prints of a :func:`summary` document."""
    head = f"{'topic':<24} {'type':<32} {'samples':>8} {'rate_hz':>11} {'duration_s':>10} {'gaps':>6} {'clipped':>7} {'nonfinite':>9}"
    lines = [head]
    for s in doc["streams"]:
        rate = "nan" if s["sample_rate_hz"] is None else f"{s['sample_rate_hz']:.4f}"
        lines.append(f"{s['topic']:<24} {s['message_type']:<32} {s['samples']:>8} {rate:>11} {s['duration_s']:>10.3f} "
                     f"{s['gaps']:>6} {sum(s['clipped'].values()):>7} {sum(s['nonfinite'].values()):>9}")
    r = doc["read"]
    lines.append(f"read {r['messages_read']} messages; files complete: {'yes' if r['complete'] else 'no'}"
                 + (f"; recovered {r['messages_recovered']} from damaged files" if not r["complete"] else ""))
    lines += [f"warning: {w}" for w in doc["warnings"]]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run ``hopperid ingest``; return the exit code."""
    setup = load_setup(args.setup) if args.setup else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the same text is in recording.warnings, printed below
        scales = full_scales(setup) if setup else None  # each log decoded once, then from its cache
        recording = merge_recordings([read_log_cached(p, full_scale=scales) for p in args.logs])
    doc = summary(recording, setup_warnings(recording, setup) if setup else [])
    print(json_text(doc) if args.json else text_report(doc))
    return 0


#: What ``hopperid ingest`` does (its ``--help`` description).
DESCRIPTION = ("Read test logs (ROS 2 or JSON MCAP, CSV, Parquet) and report per stream its "
               "rate, gaps, clipped and non-finite samples and any damage recovered; with "
               "--setup, check the setup's topics against the logs.")


def register(subparsers: Any) -> None:
    """Add the ``ingest`` sub-command."""
    p = subparsers.add_parser("ingest", help="read logs and report per stream: rate, gaps, clipping, NaNs, damage",
                              description=DESCRIPTION)
    add_arguments(p, "MCAP (ROS 2 CDR or JSON), CSV or Parquet files")
    p.set_defaults(func=run)


def add_arguments(p: Any, logs_help: str) -> None:
    """The arguments of ``hopperid ingest`` (the logs described by ``logs_help``)."""
    p.add_argument("logs", nargs="+", metavar="LOG", help=logs_help)
    p.add_argument("--setup", metavar="SETUP.toml", help="test-setup file: check its topics against the logs")
    p.add_argument("--json", action="store_true", help="print a JSON document instead of a table")
