"""The ``hopperid`` command line.

Each stage owns its sub-commands in ``hopperid/<stage>/cli.py``, a module with one function
``register(subparsers)`` that adds its parsers and sets ``func`` on each; ``func(args)``
returns the process exit code. This module only collects them.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

# One BLAS thread unless the user says otherwise: hopperid's matrices are small (a few
# thousand lines by tens of columns), where OpenBLAS threads gain little on an idle machine
# and, on a busy one, wait for each other (measured 10x slower on a loaded 2-core machine;
# benchmarks/bench_identify.py). Set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hopperid.errors import HopperidError

#: Sub-command -> (the module whose ``register(subparsers)`` adds it, its one-line help), in
#: help order. Only the module of the command being run is imported, and ``hopperid --help``
#: imports none (tests/test_startup.py checks these lines against the modules' own).
COMMANDS: dict[str, tuple[str, str]] = {
    "modes": ("hopperid.model.cli", "natural frequencies, damping and resonance margins"),
    "ingest": ("hopperid.exchange.ingest_cli", "read logs and report per stream: rate, gaps, clipping, NaNs, damage"),
    "simulate": ("hopperid.rig.cli", "simulate a lab test on the virtual rig and write its log"),
    "identify": ("hopperid.experiment.identify_cli", "FRFs and modal parameters from test logs"),
    "update": ("hopperid.experiment.update_cli", "update stiffness and damping to measured FRFs"),
    "review": ("hopperid.review.cli", "write a rerun recording reviewing a result folder or raw logs"),
    "run": ("hopperid.pipeline.cli", "run a pipeline file on one test (or --campaign)"),
    "campaign": ("hopperid.pipeline.cli", "run a pipeline file's [campaign] on Dask"),
    "design": ("hopperid.design.cli", "propose supports that keep the modes clear of the operating band"),
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hopperid")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown"


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the top-level parser.

    With a known ``command``, its module registers its full parser; otherwise (``--help``,
    no or an unknown command) every command is listed by name and help line alone, so no
    stage module is imported.
    """
    parser = argparse.ArgumentParser(
        prog="hopperid",
        description="Experimental data reconciliation for the vibrating hopper: "
        "ingest, identify, update, review.",
    )
    parser.add_argument("--version", action="version", version=f"hopperid {_version()}",
                        help="print the version and exit")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    if command in COMMANDS:
        importlib.import_module(COMMANDS[command][0]).register(subparsers)
        return parser
    for name, (_, line) in COMMANDS.items():
        subparsers.add_parser(name, help=line)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (2 for bad input, 0 for success)."""
    own_process = argv is None          # the hopperid command, not a call from Python
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[0] if argv else None)
    args = parser.parse_args(argv)
    if own_process:                     # a process-wide allocator setting: not a caller's
        from hopperid.memory import return_freed_arrays

        return_freed_arrays()
    try:
        return int(args.func(args) or 0)
    except HopperidError as exc:
        print(f"hopperid {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return _closed_stdout()
    except KeyboardInterrupt:
        print(f"hopperid {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:            # a missing file, a full or read-only disk, ...
        print(f"hopperid {args.command}: error: {_os_error_text(exc)}", file=sys.stderr)
        return 2


def _os_error_text(exc: OSError) -> str:
    """``exc`` as the user reads it: the file and the system's reason."""
    if exc.filename is None:
        return str(exc.strerror or exc)
    return f"{exc.filename}: {exc.strerror or exc}"


def _closed_stdout() -> int:
    """The reader of stdout went away (``hopperid ... | head -1``): stop quietly, and keep
    the interpreter's final flush from raising again (Python's signal documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):   # no file descriptor behind stdout (a test's capture)
        pass
    return 141                      # 128 + SIGPIPE, as a shell reports a piped writer


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
