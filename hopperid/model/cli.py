"""``hopperid modes``: the model's natural frequencies, damping and resonance margins."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from hopperid.formatting import json_text
from hopperid.model.lagrange import assemble
from hopperid.model.modes import PAPER_OPERATING_HZ, Modes, modal_analysis, resonance_margins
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
    energy = np.abs(shape) ** 2 / np.sum(np.abs(shape) ** 2)
    order = [k for k in np.argsort(-energy) if energy[k] >= share]
    return ", ".join(f"{coordinates[k]} {shape[k]:+.2f}" for k in order)


def modes_json(modes: Modes, margins, undamped: bool = False) -> dict:
    """The ``--json`` document of ``hopperid modes`` (``mode`` from 1; the undamped
    frequency only when asked for)."""
    rows = []
    for k in range(len(modes.frequency_hz)):
        row = {"mode": k + 1, "frequency_hz": float(modes.frequency_hz[k]),
               "damping_ratio": float(modes.damping_ratio[k])}
        if undamped:
            row["undamped_frequency_hz"] = float(modes.undamped_frequency_hz[k])
        row.update({"shape": {c: float(v) for c, v in zip(modes.coordinates, modes.shapes[:, k])},
                    "margin_hz": margins[k].margin_hz, "margin_ratio": margins[k].margin_ratio,
                    "clear": margins[k].clear, "statement": margins[k].statement})
        rows.append(row)
    return {"coordinates": list(modes.coordinates), "modes": rows}


def run_modes(args: argparse.Namespace) -> int:
    """Print the modal table of a model file."""
    model = read_model(args.model)
    modes = modal_analysis(assemble(model))
    margins = resonance_margins(modes.frequency_hz, modes.damping_ratio, _band(args),
                                args.required_ratio)
    if args.json:
        print(json_text(modes_json(modes, margins, args.undamped)))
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
    p.add_argument("--undamped", action="store_true",
                   help="also list the undamped natural frequencies of C phi = w^2 M phi "
                   "(the paper's), as undamped_frequency_hz")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_modes)
