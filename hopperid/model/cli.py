"""``hopperid modes``: the model's natural frequencies, damping and resonance margins."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from hopperid.formatting import json_text
from hopperid.model.lagrange import assemble
from hopperid.model.modes import PAPER_OPERATING_HZ, Modes, dominant_coordinates, modal_analysis, \
    mode_rows, resonance_margins
from hopperid.model.spec import read_model
from hopperid.options import band, non_negative, positive


class _DeprecatedAlias(argparse.Action):
    """An old option name: stores into the new one and warns on stderr."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"hopperid: {option_string} is deprecated; use {self.metavar}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_required_ratio(p: argparse.ArgumentParser, default: float = 0.15) -> None:
    """``--required-ratio`` (the pipeline's ``[margins] required_ratio``) and its deprecated
    alias ``--required-margin``."""
    p.add_argument("--required-ratio", type=non_negative, default=default,
                   help="separation counted as clear, as a fraction of the operating band "
                   f"edge (pipeline key [margins] required_ratio; default {default:g})")
    p.add_argument("--required-margin", type=non_negative, dest="required_ratio",
                   default=argparse.SUPPRESS, action=_DeprecatedAlias,
                   metavar="--required-ratio", help=argparse.SUPPRESS)


def _band(args: argparse.Namespace) -> tuple[float, float]:
    if args.band:
        return args.band
    f = PAPER_OPERATING_HZ if args.operating_hz is None else args.operating_hz
    return f, f


def dominant(shape: np.ndarray, coordinates: tuple[str, ...], share: float = 0.03) -> str:
    """Coordinates holding at least ``share`` of a unit shape's energy, largest first."""
    return ", ".join(f"{coordinates[k]} {shape[k]:+.2f}"
                     for k in dominant_coordinates(shape, share))


def modes_json(modes: Modes, margins, undamped: bool = False) -> dict:
    """The ``--json`` document of ``hopperid modes``: the results' mode rows
    (:func:`~hopperid.model.modes.mode_rows`) with their margins, and the undamped
    frequency only when asked for."""
    rows = mode_rows(modes)
    for row, margin, undamped_hz in zip(rows, margins, modes.undamped_frequency_hz):
        if undamped:
            row["undamped_frequency_hz"] = float(undamped_hz)
        row.update({"margin_hz": margin.margin_hz, "margin_ratio": margin.margin_ratio,
                    "decay_rate_1_s": margin.decay_rate_1_s, "clear": margin.clear,
                    "settles": margin.settles, "statement": margin.statement})
    return {"coordinates": list(modes.coordinates), "modes": rows}


def _condition(cond) -> dict:
    return {name: value for name, value in cond}


def across_json(grid, ranges) -> dict:
    """The ``across`` entry of ``hopperid modes --across --json``: the grid and, per mode
    (frequency order), its range and worst conditions."""
    return {"ranges": {a.name: [a.low, a.high] for a in grid.across},
            "grid": {a.name: [float(v) for v in axis] for a, axis in zip(grid.across, grid.axes)},
            "unresolved_intervals": grid.unresolved,
            "modes": [{"mode": r.mode, "frequency_hz_range": list(r.frequency_hz),
                       "clear": r.clear, "settles": r.settles,
                       "worst_clearance": {"condition": _condition(r.worst_clearance_at),
                                           "frequency_hz": r.worst_clearance.frequency_hz,
                                           "statement": r.worst_clearance.statement},
                       "worst_settling": {"condition": _condition(r.worst_settling_at),
                                          "decay_rate_1_s": r.worst_settling.decay_rate_1_s,
                                          "statement": r.worst_settling.statement}}
                      for r in ranges]}


def _print_across(grid, ranges) -> None:
    names = ", ".join(f"{a.name} {a.low:g}-{a.high:g}" for a in grid.across)
    print(f"\nacross {names} ({len(grid.conditions)} conditions, modes in frequency order; "
          f"{grid.unresolved} grid intervals unresolved):")
    print(f"{'mode':>4} {'f range [Hz]':>17}  {'verdict':<24} worst condition")
    for r in ranges:
        verdict = ("clear" if r.clear else "TOO CLOSE") + ("" if r.settles else ", TOO SLOW")
        where = ", ".join(f"{n} = {v:.4g}" for n, v in r.worst_clearance_at)
        print(f"{r.mode:>4} {r.frequency_hz[0]:8.3f}-{r.frequency_hz[1]:<8.3f}  {verdict:<24} "
              f"{where}: {r.worst_clearance.statement}")


def run_modes(args: argparse.Namespace) -> int:
    """Print the modal table of a model file."""
    model = read_model(args.model)
    modes = modal_analysis(assemble(model))
    margins = resonance_margins(modes.frequency_hz, modes.damping_ratio, _band(args),
                                args.required_ratio, args.settle_s)
    across = None
    if args.across:
        from hopperid.model.conditions import judge_across, parse_across
        from hopperid.model.criterion import Criterion

        lo, hi = sorted(_band(args))
        across = judge_across(model, Criterion((lo, hi), args.required_ratio, args.settle_s),
                              [parse_across(a) for a in args.across])
    if args.json:
        doc = modes_json(modes, margins, args.undamped)
        if across is not None:
            doc["across"] = across_json(*across)
        print(json_text(doc))
        return 0
    print(f"model {model.name} ({args.model}): {len(modes.frequency_hz)} modes")
    extra = f" {'undamped f [Hz]':>15}" if args.undamped else ""
    print(f"{'mode':>4} {'f [Hz]':>8}{extra} {'zeta [%]':>8} {'margin [Hz]':>17}  dominant")
    for k, m in enumerate(margins):
        flag = "" if m.clear else "  <-- too close"
        extra = f" {modes.undamped_frequency_hz[k]:15.3f}" if args.undamped else ""
        print(f"{k + 1:>4} {modes.frequency_hz[k]:8.3f}{extra} "
              f"{100 * modes.damping_ratio[k]:8.2f} {m.margin_hz:+11.2f} {m.side:>5}  "
              f"{dominant(modes.shapes[:, k], modes.coordinates)}{flag}")
    print()
    for m in margins:
        print(m.statement)
    if across is not None:
        _print_across(*across)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hopperid modes``."""
    p = subparsers.add_parser("modes", help="natural frequencies, damping and resonance margins",
                              description="Modal analysis of a model file and the margins of "
                              "its natural frequencies to the electromagnet's operating band.")
    p.add_argument("model", help="model file (TOML)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--operating-hz", type=positive, default=None,
                       help=f"operating frequency [Hz] (default {PAPER_OPERATING_HZ:.2f})")
    group.add_argument("--band", type=band, help="operating band LO,HI [Hz]")
    add_required_ratio(p)
    p.add_argument("--settle-s", type=positive, default=None, metavar="T",
                   help="also judge settling: free vibration to 5 %% within T [s], "
                        "zeta 2 pi f >= ln 20 / T (docs/criterion.md)")
    p.add_argument("--across", action="append", default=None, metavar="NAME=LO:HI",
                   help="margins over an operating range (repeatable), e.g. fill.m=0.5:10: "
                        "each mode's frequency range and worst condition")
    p.add_argument("--undamped", action="store_true",
                   help="also list the undamped natural frequencies of C phi = w^2 M phi "
                   "(the paper's), as undamped_frequency_hz")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_modes)
