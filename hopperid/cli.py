"""The ``hopperid`` command line.

Each stage owns its sub-commands in ``hopperid/<stage>/cli.py``, a module with one function
``register(subparsers)`` that adds its parsers and sets ``func`` on each; ``func(args)``
returns the process exit code. This module only collects them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from hopperid.errors import HopperidError

#: Modules whose ``register(subparsers)`` adds sub-commands, in help order.
COMMAND_MODULES: tuple[str, ...] = (
    "hopperid.model.cli",
    "hopperid.ingest.cli",
    "hopperid.pipeline.cli",
    "hopperid.rig.cli",
    "hopperid.pipeline.identify_cli",
    "hopperid.pipeline.update_cli",
    "hopperid.review.cli",
)


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every stage's sub-commands."""
    parser = argparse.ArgumentParser(
        prog="hopperid",
        description="Experimental data reconciliation for the vibrating hopper: "
        "ingest, identify, update, review.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (2 for bad input, 0 for success)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except HopperidError as exc:
        print(f"hopperid {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"hopperid {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
