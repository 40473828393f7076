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

#: Sub-command -> the module whose ``register(subparsers)`` adds it, in help order. Only
#: the module of the command being run is imported, so start-up stays short.
COMMANDS: dict[str, str] = {
    "modes": "hopperid.model.cli",
    "ingest": "hopperid.ingest.cli",
    "simulate": "hopperid.rig.cli",
    "identify": "hopperid.pipeline.identify_cli",
    "update": "hopperid.pipeline.update_cli",
    "review": "hopperid.review.cli",
    "run": "hopperid.pipeline.cli",
    "campaign": "hopperid.pipeline.cli",
    "design": "hopperid.design.cli",
}


def required_options(parser: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The "required options" group of a sub-command's parser (shown apart in its help)."""
    return parser.add_argument_group("required options")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hopperid")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown"


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the top-level parser: every sub-command, or only ``command``'s module's."""
    parser = argparse.ArgumentParser(
        prog="hopperid",
        description="Experimental data reconciliation for the vibrating hopper: "
        "ingest, identify, update, review.",
    )
    parser.add_argument("--version", action="version", version=f"hopperid {_version()}",
                        help="print the version and exit")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    modules = [COMMANDS[command]] if command in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    for name in modules:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (2 for bad input, 0 for success)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[0] if argv else None)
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
