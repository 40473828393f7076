"""``hopperid ingest``: test logs (:mod:`hopperid.ingest.cli`) and universal files of time
histories (:mod:`hopperid.exchange.recording`), one report.

The command is registered here, in the stage above ``ingest``, so that ``ingest`` itself
keeps importing neither pyuff nor the exchange stage (``docs/layout.md``); a log's report
imports nothing of exchange but this module.
"""

from __future__ import annotations

import argparse
from typing import Any

from hopperid.formatting import json_text


def run(args: argparse.Namespace) -> int:
    """``hopperid ingest``: universal files through the exchange stage, logs as before."""
    from hopperid.exchange.files import is_uff
    from hopperid.ingest import cli

    uff = [p for p in args.logs if is_uff(p)]
    if not uff:
        return cli.run(args)
    from hopperid.errors import LogFormatError
    from hopperid.exchange.recording import uff_recordings

    if len(uff) < len(args.logs):
        raise LogFormatError(f"{uff[0]}: cannot mix universal files with test logs")
    recording = uff_recordings(uff)
    doc = cli.summary(recording, [])
    print(json_text(doc) if args.json else cli.text_report(doc))
    return 0


def register(subparsers: Any) -> None:
    """Add ``hopperid ingest`` (the ingest stage's arguments, this module's dispatch)."""
    from hopperid.ingest import cli

    p = subparsers.add_parser("ingest", help="read logs and report per stream: rate, gaps, clipping, NaNs, damage",
                              description=cli.DESCRIPTION + " Universal files (.uff, .unv) of "
                              "time histories are reported as one stream per file.")
    cli.add_arguments(p, "MCAP (ROS 2 CDR or JSON), CSV or Parquet files, or universal files "
                      "(.uff, .unv) of time histories (dataset 58, function type 1)")
    p.set_defaults(func=run)
