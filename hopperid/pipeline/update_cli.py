"""``hopperid update``: tune the model's stiffness and damping to the measured FRFs."""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

from hopperid.errors import ParameterError, UpdateError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.pipeline.outputs import refuse_input_as_output
from hopperid.pipeline.identify_cli import add_time_base, parse_band
from hopperid.pipeline.update import update_from_logs
from hopperid.updating.update import result_json, write_updated_model
from hopperid.options import non_negative, positive


def print_update(result) -> None:
    """Print the parameter table, the identifiability statement, modes and the verdict."""
    print(f"{'parameter':<18} {'initial':>12} {'updated':>12} {'+- std':>12}")
    for name, p in result.parameters.items():
        std = f"{p.std:12.4g}" if p.determined else "undetermined"
        print(f"{name:<18} {p.initial:12.6g} {p.value:12.6g} {std:>12}")
    print()
    print(result.identifiability.statement)
    for c in result.identifiability.undetermined:
        print(f"  not determined: {c.label} ({c.kind}): {c.reason}; would need: {c.remedy}")
    print()
    print(f"FRF error: {result.frf_error_db_before['all']:.2f} dB before, "
          f"{result.frf_error_db_after['all']:.2f} dB after")
    for m, g in zip(result.modes, result.margins):
        print(f"mode {m.index}: {m.frequency_before_hz:7.3f} -> {m.frequency_after_hz:7.3f} Hz,"
              f" zeta {100 * m.damping_after:5.2f} %  {g.statement}")
    print()
    print(result.verdict)


def run_update(args: argparse.Namespace) -> int:
    """Identify the logs, update the model and write it."""
    setup = load_setup(args.setup)
    model_path = args.model or setup.model
    refuse_input_as_output(Path(args.out), [args.setup, model_path, *args.logs], "--out")
    model = read_model(model_path)
    band = None if args.operating_hz is None else (args.operating_hz, args.operating_hz)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = update_from_logs(args.logs, setup, model, args.free.split(","),
                                      band_hz=args.band, time_base=args.time_base,
                                      operating_band_hz=band, regularization=args.regularization)
        except (ParameterError, UpdateError) as exc:
            raise UpdateError(f"{model_path}: --free: {exc}") from None
    tmp = Path(args.out).with_name(f".{Path(args.out).name}.{os.getpid()}.tmp")
    write_updated_model(result, tmp)
    os.replace(tmp, args.out)
    if args.json:
        print(json.dumps(result_json(result), indent=2))
    else:
        print_update(result)
        print(f"\nwrote {args.out}")
    for w in dict.fromkeys(str(w.message) for w in caught):
        print(f"warning: {w}", file=sys.stderr)
    return 0 if result.converged else 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hopperid update``."""
    p = subparsers.add_parser("update", help="update stiffness and damping to measured FRFs",
                              description="Fit the model's free parameters so that predicted "
                              "and measured FRFs agree (weighted by their variance), report "
                              "what the tests cannot determine, and write the updated model.")
    p.add_argument("logs", nargs="+", help="test logs; one test each")
    p.add_argument("--setup", required=True, help="test-setup file (TOML)")
    p.add_argument("--model", help="starting model file (default: the setup's [rig] model)")
    p.add_argument("--free", required=True, help="free parameters, e.g. support.c_x,rod.b")
    p.add_argument("--out", required=True, help="updated model file to write")
    p.add_argument("--band", type=parse_band, default=(2.0, 45.0), help="LO,HI [Hz]")
    p.add_argument("--operating-hz", type=positive, default=None,
                   help="operating frequency for the margins (default 7.96 Hz)")
    p.add_argument("--regularization", type=non_negative, default=0.0,
                   help="Tikhonov weight toward the starting values (default 0)")
    add_time_base(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_update)
