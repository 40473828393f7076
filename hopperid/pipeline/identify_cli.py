"""``hopperid identify``: the modal table of a set of test logs."""

from __future__ import annotations

import argparse
import json
import sys

from hopperid.errors import SetupFileError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.pipeline.frfs import EXCITATIONS
from hopperid.pipeline.measurement import TIME_BASES
from hopperid.pipeline.identify import METHODS, Identification, \
    identification_document, identify_logs


def parse_band(text: str) -> tuple[float, float]:
    """``"LO,HI"`` -> (lo, hi) [Hz]."""
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO,HI in Hz, got {text!r}") from None
    if not 0 <= lo < hi:
        raise argparse.ArgumentTypeError(f"band {text!r} must have 0 <= LO < HI")
    return lo, hi


def add_time_base(p: argparse.ArgumentParser) -> None:
    """The ``--time-base`` option of the commands that read logs."""
    p.add_argument("--time-base", choices=TIME_BASES, default="interpolate",
                   help="streams off one time base: interpolate onto one grid (warned, "
                   "recorded) or refuse (strict)")


def print_table(result: Identification) -> None:
    """Print the modal table and what was not observed."""
    freqs = result.model_modes.frequency_hz
    print(f"{'mode':>4} {'f [Hz]':>9} {'+-':>7} {'zeta [%]':>8} {'+-':>6} {'MPC':>5} "
          f"{'model':>12} {'MAC':>5}  tests")
    for k, m in enumerate(result.modes):
        model = "-" if m.model_mode is None else f"{m.model_mode + 1} ({freqs[m.model_mode]:.2f})"
        mac = "-" if m.model_mode is None else f"{m.mac:.3f}"
        print(f"{k + 1:>4} {m.frequency_hz:9.4f} {m.frequency_std_hz:7.4f} "
              f"{100 * m.damping_ratio:8.3f} {100 * m.damping_ratio_std:6.3f} {m.mpc:5.3f} "
              f"{model:>12} {mac:>5}  {','.join(str(t + 1) for t in m.tests)}")
    for item in result.not_observed:
        print(f"model mode {item['model_mode'] + 1} ({item['frequency_hz']:.2f} Hz): "
              f"not observed: {item['reason']}")
    for t, test in enumerate(result.tests):
        print(f"test {t + 1}: {', '.join(test.measurement.sources)}: {test.excitation}, "
              f"{test.frf.estimator}, references {', '.join(test.measurement.input_names)}, "
              f"{len(test.modal.modes)} modes")


def run_identify(args: argparse.Namespace) -> int:
    """Identify the modes of the logs (or universal files) and print them."""
    from hopperid.pipeline.uff_identify import is_uff, run_identify_uff

    if any(is_uff(p) for p in args.logs):
        return run_identify_uff(args)
    if args.setup is None:
        raise SetupFileError("identify: --setup is required for test logs (not for .uff files)")
    setup = load_setup(args.setup)
    model = read_model(args.model or setup.model)
    result = identify_logs(args.logs, setup, model, method=args.method,
                           band_hz=args.band or (2.0, 45.0),
                           orders=range(2, (args.max_order or 40) + 1), time_base=args.time_base,
                           excitation=args.excitation)
    if args.json:
        print(json.dumps(identification_document(result), indent=2))
    else:
        print_table(result)
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hopperid identify``."""
    p = subparsers.add_parser("identify", help="FRFs and modal parameters from test logs",
                              description="Estimate FRFs from each test log (the estimator "
                              "suited to its excitation), identify the modes automatically, "
                              "map the shapes onto the model's coordinates and pair them "
                              "with the model's modes.")
    p.add_argument("logs", nargs="+", help="test logs (MCAP, CSV, Parquet; one test each), "
                   "or universal files (.uff, .unv) of measured FRFs of any structure")
    p.add_argument("--setup", help="test-setup file (TOML); required for logs")
    p.add_argument("--model", help="model file (default: the setup's [rig] model)")
    p.add_argument("--method", choices=METHODS, default="plscf")
    p.add_argument("--band", type=parse_band, default=None,
                   help="LO,HI [Hz] (default 2,45; for .uff files their whole band)")
    p.add_argument("--max-order", type=int, default=None,
                   help="highest model order (default 40; for .uff files from the peak count)")
    p.add_argument("--excitation", choices=("auto", *EXCITATIONS), default="auto")
    add_time_base(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_identify)
