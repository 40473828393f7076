"""``hopperid update``: tune the model's stiffness and damping to the measured FRFs."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from hopperid.errors import ParameterError, UpdateError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.options import required_options
from hopperid.forked import idle_cores
from hopperid.formatting import format_uncertain, format_value, json_text, parameter_unit
from hopperid.model.cli import add_required_ratio
from hopperid.experiment.identify_cli import add_band, add_time_base
from hopperid.settings import MarginSettings, UpdateSettings
from hopperid.options import refuse_input_as_output
from hopperid.experiment.update import update_from_logs
from hopperid.updating.reconcile import parse_exclusion
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.update import result_json, write_updated_model
from hopperid.options import non_negative, positive


def print_update(result) -> None:
    """Print the parameter table, the identifiability statement, modes and the verdict."""
    print(f"{'parameter':<18} {'unit':<6} {'initial':>10} {'updated ± std':>22}")
    for name, p in result.parameters.items():
        value = format_uncertain(p.value, p.std) if p.determined else \
            f"{format_value(p.value)} (undetermined)"
        print(f"{name:<18} {parameter_unit(name):<6} {format_value(p.initial):>10} {value:>22}")
    print()
    print(result.identifiability.statement)
    for c in result.identifiability.undetermined:
        print(f"  not determined: {c.label} ({c.kind}): {c.reason}; would need: {c.remedy}")
    print()
    print(f"FRF error: {result.frf_error_db_before['all']:.2f} dB before, "
          f"{result.frf_error_db_after['all']:.2f} dB after")
    print(f"{'mode':>4} {'f before [Hz]':>13} {'f after [Hz]':>12} {'zeta after [%]':>14}")
    for m in result.modes:
        print(f"{m.index:>4} {m.frequency_before_hz:13.3f} {m.frequency_after_hz:12.3f} "
              f"{100 * m.damping_after:14.2f}")
    print()
    for g in result.margins:
        print(g.statement)
    if result.measurement:
        print()
        print("measurement errors (estimated with the parameters):")
        for name, value in result.measurement.items():
            print(f"  {name:<18} {format_uncertain(value, result.measurement_std[name])}")
    for e in result.exclusions:
        print(f"left out {e.label}: {e.reason}")
    print()
    print(f"status: {result.status}")
    print(result.verdict)


def run_update(args: argparse.Namespace) -> int:
    """Identify the logs, update the model and write it."""
    setup = load_setup(args.setup)
    model_path = args.model or setup.model
    inputs = [args.setup, model_path, *args.logs, *([args.from_modes] if args.from_modes else [])]
    refuse_input_as_output(Path(args.out), inputs, "--out")
    model = read_model(model_path)
    if bool(args.from_modes) == bool(args.logs):
        raise UpdateError("update: give test logs, or --from-modes RESULTS.json, not both")
    if args.from_modes:
        from hopperid.experiment.modes_update import run_from_modes

        return run_from_modes(args, model, str(model_path))
    band = (args.operating_hz, args.operating_hz)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = update_from_logs(
                args.logs, setup, model, args.free.split(","), band_hz=args.band,
                time_base=args.time_base, workers=idle_cores(),
                fit=FitOptions(regularization=args.regularization),
                reconcile=ReconcileOptions(not args.no_gross_errors,
                                           [parse_exclusion(e) for e in args.exclude or ()]),
                margins=MarginOptions(band, args.required_ratio))
        except ParameterError as exc:   # the --free list (other errors name their cause)
            raise UpdateError(f"{model_path}: --free: {exc}") from None
    tmp = Path(args.out).with_name(f".{Path(args.out).name}.{os.getpid()}.tmp")
    try:
        write_updated_model(result, tmp)
        os.replace(tmp, args.out)
    except BaseException:       # a full disk: no partial model, no temporary left
        tmp.unlink(missing_ok=True)
        raise
    if args.json:
        print(json_text(result_json(result)))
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
    p.add_argument("logs", nargs="*", help="test logs; one test each (or --from-modes)")
    p.add_argument("--from-modes", metavar="RESULTS.json",
                   help="fit identified modes instead (e.g. hopperid identify --output-only "
                   "--json): frequencies, damping and MAC; the mass scale stays undetermined")
    required = required_options(p)
    required.add_argument("--setup", required=True, help="test-setup file (TOML)")
    required.add_argument("--free", required=True,
                          help="free parameters, comma-separated, e.g. support.c_x,rod.b "
                          "(pipeline key [update] free)")
    required.add_argument("--out", required=True, help="updated model file to write")
    p.add_argument("--model", help="starting model file (default: the setup's [rig] model)")
    add_band(p, UpdateSettings.band_hz, "the FRFs are fitted over", "[update] band_hz")
    f = MarginSettings.band_hz[0]
    p.add_argument("--operating-hz", type=positive, default=f,
                   help=f"operating frequency [Hz] for the margins (pipeline key [margins] "
                   f"operating_hz; default {f:.2f})")
    add_required_ratio(p, MarginSettings.required_ratio)
    p.add_argument("--regularization", type=non_negative, default=UpdateSettings.regularization,
                   help="Tikhonov weight toward the starting values (pipeline key [update] "
                   f"regularization; default {UpdateSettings.regularization:g})")
    p.add_argument("--exclude", action="append", metavar="CHANNEL[:LO-HI]",
                   help="leave a channel (and band [Hz]) out of the fit, e.g. s3.z:38-44 "
                   "(repeatable; pipeline key [update] exclude)")
    p.add_argument("--no-gross-errors", action="store_true",
                   help="do not detect and leave out gross errors, only --exclude (pipeline "
                   "key [update] gross_errors = false)")
    add_time_base(p)
    p.add_argument("--json", action="store_true", help="print the JSON document on stdout")
    p.set_defaults(func=run_update)
