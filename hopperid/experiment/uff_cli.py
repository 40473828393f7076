"""``hopperid identify FILE.uff ...``: modes of universal files, from FRFs (pLSCF) or from
time histories (output-only), called by the identify command
(:mod:`hopperid.experiment.identify_cli`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from hopperid.errors import IdentificationError, SetupFileError
from hopperid.exchange.files import is_uff
from hopperid.experiment.tables import print_uff_operational, print_uff_table
from hopperid.experiment.uff_identify import identify_uff, uff_document
from hopperid.formatting import json_text
from hopperid.ingest import TestSetup
from hopperid.model import Model

__all__ = ["holds_frfs", "is_uff", "run_identify_uff", "run_uff_operational"]


def run_identify_uff(args) -> int:
    """``hopperid identify FILE.uff ...`` (called by the identify command)."""
    from hopperid.errors import LogFormatError
    from hopperid.ingest import load_setup
    from hopperid.model import read_model

    others = [p for p in args.logs if not is_uff(p)]
    if others:
        raise LogFormatError(f"{others[0]}: cannot mix test logs with universal files")
    if args.model and not args.setup:
        raise SetupFileError("identify: --model needs --setup for .uff files (the setup's "
                             "sensors place the files' nodes on the model)")
    if args.method != "plscf":
        raise IdentificationError(f"identify: --method {args.method}: .uff files take plscf only")
    setup = load_setup(args.setup) if args.setup else None
    model = read_model(args.model or setup.model) if setup else None
    if args.output_only or not holds_frfs(args.logs):
        return run_uff_operational(args, setup, model)
    orders = None if args.max_order is None else range(2, args.max_order + 1)
    result = identify_uff(args.logs, band_hz=args.band, orders=orders, setup=setup, model=model,
                          test=args.test)
    if args.json:
        print(json_text(uff_document(result)))
    else:
        print_uff_table(result)
    return 0


def holds_frfs(paths: Sequence[str | Path]) -> bool:
    """Whether any of the universal files holds an FRF (function type 4); files of time
    histories alone are identified output-only."""
    from hopperid.experiment.uff_operational import read_time_functions

    return any(fn.kind == "frf" for fn in read_time_functions(paths)[0])


def run_uff_operational(args, setup: TestSetup | None, model: Model | None) -> int:
    """``hopperid identify FILE.uff --output-only`` (or files of time histories only)."""
    import sys

    from hopperid.experiment.uff_operational import identify_uff_operational, \
        uff_operational_document

    if not args.output_only:
        print(f"note: {', '.join(map(str, args.logs))}: time histories, no FRF: identified "
              "output-only (SSI-cov)", file=sys.stderr)
    found = identify_uff_operational(args.logs, band_hz=args.band,
                                     operating_hz=args.operating_hz or (), setup=setup,
                                     model=model)
    if args.json:
        print(json_text(uff_operational_document(found)))
    else:
        print_uff_operational(found)
    return 0
