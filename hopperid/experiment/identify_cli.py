"""``hopperid identify``: the modal table of a set of test logs."""

from __future__ import annotations

import argparse
import sys
import warnings

from hopperid.forked import idle_cores
from hopperid.formatting import json_text, plural
from hopperid.experiment.tables import TABLE_HEADER, mode_row
from hopperid.errors import SetupFileError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.measurement.frfs import EXCITATIONS
from hopperid.measurement.measurement import TIME_BASES
from hopperid.options import band, number
from hopperid.experiment.identify import METHODS, Identification, \
    identification_document, identify_logs
from hopperid.settings import LOWEST_ORDER, FrfSettings, IdentifySettings


#: ``"LO,HI"`` -> (lo, hi) [Hz] (validated: :func:`hopperid.options.band`).
parse_band = band


def add_band(p: argparse.ArgumentParser, default: tuple[float, float], what: str,
             key: str) -> None:
    """A ``--band LO,HI`` option [Hz] with the pipeline's default and key named in its help."""
    p.add_argument("--band", type=parse_band, default=default, metavar="LO,HI",
                   help=f"band [Hz] {what} (pipeline key {key}; default "
                   f"{default[0]:g},{default[1]:g})")


def add_time_base(p: argparse.ArgumentParser) -> None:
    """The ``--time-base`` option of the commands that read logs."""
    p.add_argument("--time-base", choices=TIME_BASES, default="interpolate",
                   help="streams off one time base: put them on one grid, band-limited "
                   "(Wiener-filled gaps, FFT delays; warned, recorded), or refuse (strict)")


#: Header of the modal table (then a ``tests`` column).
def emit(result, document: dict, table, as_json: bool, caught=()) -> int:
    """Print ``document`` as JSON or ``table(result)``, then the result's warnings and the
    ``caught`` warning texts on stderr, each once."""
    if as_json:
        print(json_text(document))
    else:
        table(result)
    print_warnings([*result.warnings, *caught])
    return 0


def print_warnings(texts) -> None:
    """One ``warning: TEXT`` line on stderr per distinct text, in order."""
    for w in dict.fromkeys(texts):
        print(f"warning: {w}", file=sys.stderr)


def print_table(result: Identification) -> None:
    """Print the modal table and what was not observed."""
    print(TABLE_HEADER + "  tests")
    for k, m in enumerate(result.modes):
        print(mode_row(k, m, result.model_modes.frequency_hz))
    for item in result.not_observed:
        print(f"model mode {item['model_mode'] + 1} ({item['frequency_hz']:.2f} Hz): "
              f"not observed: {item['reason']}")
    for t, test in enumerate(result.tests):
        print(f"test {t + 1}: {', '.join(test.measurement.sources)}: {test.excitation}, "
              f"{test.frf.estimator}, references {', '.join(test.measurement.input_names)}, "
              f"{_mode_count(result, t)}")
    for item in result.not_resolved:
        print(f"not resolved: {item['frequency_hz']:.2f} Hz in {item['log']}: {item['reason']}")


def _mode_count(result: Identification, t: int) -> str:
    """How many modes test ``t`` gave and how many of them the table lists (one count in
    every output: the rest failed the quality gate, listed as not resolved)."""
    found = len(result.tests[t].modal.modes)
    listed = sum(t in m.tests for m in result.modes)
    if listed == found:
        return plural(found, "mode")
    return f"{plural(found, 'mode')}, {listed} in the table ({found - listed} not resolved)"


def log_band_and_orders(args: argparse.Namespace
                        ) -> tuple[tuple[float, float], range | None]:
    """The band [Hz] and model orders for test logs: the options, else the pipeline's
    defaults (``[frf] band_hz``; orders None: sized to each test's data, as ``[identify]
    orders`` absent); .uff files choose their own."""
    orders = None if args.max_order is None else range(LOWEST_ORDER, args.max_order + 1)
    return args.band or FrfSettings.band_hz, orders


def run_identify(args: argparse.Namespace) -> int:
    """Identify the modes of the logs (or universal files) and print them."""
    from hopperid.experiment.uff_cli import is_uff, run_identify_uff

    if any(is_uff(p) for p in args.logs):
        with warnings.catch_warnings(record=True) as caught:   # as for logs (below)
            warnings.simplefilter("always")
            code = run_identify_uff(args)
        print_warnings(str(c.message) for c in caught)
        return code
    if args.test is not None:
        raise SetupFileError("identify: --test picks a test of a results.uff; test logs are "
                             "one test each")
    if args.setup is None:
        raise SetupFileError("identify: --setup is required for test logs (not for .uff files)")
    from hopperid.experiment.operational_cli import identify_operational, output_only_wanted

    setup = load_setup(args.setup)
    model = read_model(args.model or setup.model)
    band_hz, orders = log_band_and_orders(args)
    with warnings.catch_warnings(record=True) as caught:   # one "warning:" line each, no
        warnings.simplefilter("always")                    # Python warning display, on
        if output_only_wanted(args, setup):                # either path
            result, document, table = identify_operational(args, setup, model, band_hz,
                                                           idle_cores())
        else:
            result = identify_logs(args.logs, setup, model, method=args.method,
                                   band_hz=band_hz, orders=orders, time_base=args.time_base,
                                   excitation=args.excitation, workers=idle_cores())
            document, table = identification_document(result), print_table
    return emit(result, document, table, args.json, [str(c.message) for c in caught])


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hopperid identify``."""
    p = subparsers.add_parser("identify", help="FRFs and modal parameters from test logs",
                              description="Estimate FRFs from each test log (the estimator "
                              "suited to its excitation), identify the modes automatically, "
                              "map the shapes onto the model's coordinates and pair them "
                              "with the model's modes.")
    p.add_argument("logs", nargs="+", help="test logs (MCAP, CSV, Parquet; one test each), "
                   "or universal files (.uff, .unv) of measured FRFs of any structure")
    p.add_argument("--setup", help="test-setup file (TOML); required for test logs, optional "
                   "for .uff files (maps their nodes onto the sensors)")
    p.add_argument("--model", help="model file (default: the setup's [rig] model)")
    p.add_argument("--method", choices=METHODS, default=IdentifySettings.method,
                   help="identification method: poly-reference least-squares complex "
                   "frequency domain, eigensystem realization or peak picking (pipeline key "
                   f"[identify] method; default {IdentifySettings.method})")
    lo, hi = FrfSettings.band_hz
    p.add_argument("--band", type=parse_band, default=None, metavar="LO,HI",
                   help="band [Hz] the FRFs are estimated and identified over (pipeline key "
                   f"[frf] band_hz; default {lo:g},{hi:g}; for .uff files their whole band)")
    p.add_argument("--max-order", type=number(2, 400, integer=True), default=None,
                   help="highest model order of the stabilization diagram (pipeline key "
                   "[identify] orders = [2, N]; default sized to each test (log or .uff "
                   "file): 12 per resonance peak of the band's summed power and reference, "
                   "60 to 120, below the band's line count; .uff files try 4/3 and 5/3 of it when the "
                   "fit diverges)")
    p.add_argument("--excitation", choices=("auto", *EXCITATIONS), default="auto",
                   help="the test's excitation; auto classifies it from the force signal")
    add_time_base(p)
    p.add_argument("--test", default=None, metavar="KEY",
                   help="of a results.uff holding several tests: the one to identify (its "
                   "FRFs' ID line reads '... test KEY ...', e.g. 1)")
    from hopperid.experiment.operational_cli import add_options

    add_options(p)
    p.add_argument("--json", action="store_true", help="print the JSON document on stdout")
    p.set_defaults(func=run_identify)
