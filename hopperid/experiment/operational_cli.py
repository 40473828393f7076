"""``hopperid identify --output-only``: the modes of running-machine logs, lines apart.

Also taken automatically (and said so) when no log holds an excitation stream of the setup.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:     # the command's options are built without loading the stages
    from hopperid.experiment.operational import OperationalIdentification
    from hopperid.ingest import TestSetup
    from hopperid.model import Model


def output_only_wanted(args: argparse.Namespace, setup: TestSetup) -> bool:
    """``--output-only``, or every log without an excitation stream (a note on stderr).

    Raises
    ------
    IdentificationError
        Some logs hold an excitation stream and some do not (name them; ask for
        ``--output-only`` to identify them all from their responses).
    """
    from hopperid.experiment.operational import log_outline, output_only_test
    from hopperid.ingest.logcache import read_log_cached

    if args.output_only or not setup.excitations:
        return True
    # each log's topics, one decoded log at a time (holding every log decoded at once
    # doubled identify's peak memory on long logs; identify reads them again from the cache)
    wanted, note = output_only_test([log_outline(read_log_cached(log)) for log in args.logs],
                                    setup)
    if note:
        print(f"note: {note}", file=sys.stderr)
    return wanted


def print_operational_table(result: OperationalIdentification) -> None:
    """Print the output-only modes, the lines apart, and what was not observed."""
    from hopperid.experiment.tables import TABLE_HEADER, mode_row

    print(f"output-only (SSI-cov), band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz; "
          "shapes unscaled (no force: the modal masses are undetermined)")
    print(TABLE_HEADER + "  logs")
    for k, m in enumerate(result.modes):
        print(mode_row(k, m, result.model_modes.frequency_hz))
    for h in result.harmonics:
        print(f"harmonic {h.frequency_hz:.4f} Hz (not a mode): {h.evidence}")
    for item in result.not_observed:
        print(f"model mode {item['model_mode'] + 1} ({item['frequency_hz']:.2f} Hz): "
              f"not observed: {item['reason']}")


def identify_operational(args: argparse.Namespace, setup: TestSetup, model: Model,
                         band_hz: tuple[float, float], workers: int):
    """Identify the logs output-only: the result, its JSON document and its table printer
    (for :func:`hopperid.experiment.identify_cli.emit`)."""
    from hopperid.experiment.operational import identify_operational_logs, operational_document

    result = identify_operational_logs(args.logs, setup, model, band_hz=band_hz,
                                       operating_hz=args.operating_hz, time_base=args.time_base,
                                       workers=workers)
    return result, operational_document(result), print_operational_table


def add_options(p: argparse.ArgumentParser) -> None:
    """``--output-only`` and ``--operating-hz`` of ``hopperid identify``."""
    p.add_argument("--output-only", action="store_true",
                   help="operational identification from the accelerometers alone (SSI-cov; "
                   "automatic when no log holds an excitation stream): modes with unscaled "
                   "shapes, the machine's lines listed apart under harmonics")
    p.add_argument("--operating-hz", type=_frequencies, default=None, metavar="F[,F...]",
                   help="known operating frequencies [Hz] whose multiples are lines, not "
                   "modes (default: the model file's excitation frequency_hz)")


def _frequencies(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"expects positive frequencies F[,F...] [Hz], got "
                                         f"{text!r}")
    return values
