"""``hopperid modes``: the model's natural frequencies, damping and resonance margins."""

from __future__ import annotations

import argparse
import json

import numpy as np

from hopperid.model.lagrange import assemble
from hopperid.model.modes import PAPER_OPERATING_HZ, Modes, modal_analysis, resonance_margins
from hopperid.model.spec import read_model
from hopperid.options import band, non_negative, positive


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


def modes_json(modes: Modes, margins) -> dict:
    """The ``--json`` document of ``hopperid modes``."""
    return {"coordinates": list(modes.coordinates), "modes": [
        {"frequency_hz": float(modes.frequency_hz[k]),
         "damped_frequency_hz": float(modes.damped_frequency_hz[k]),
         "damping_ratio": float(modes.damping_ratio[k]),
         "shape": {c: float(v) for c, v in zip(modes.coordinates, modes.shapes[:, k])},
         "margin_hz": margins[k].margin_hz, "margin_ratio": margins[k].margin_ratio,
         "clear": margins[k].clear, "statement": margins[k].statement}
        for k in range(len(modes.frequency_hz))]}


def run_modes(args: argparse.Namespace) -> int:
    """Print the modal table of a model file."""
    model = read_model(args.model)
    modes = modal_analysis(assemble(model))
    margins = resonance_margins(modes.frequency_hz, modes.damping_ratio, _band(args),
                                args.required_margin)
    if args.json:
        print(json.dumps(modes_json(modes, margins), indent=2))
        return 0
    print(f"model {model.name} ({args.model}): {len(modes.frequency_hz)} modes")
    print(f"{'mode':>4} {'f [Hz]':>8} {'fd [Hz]':>8} {'zeta [%]':>8} {'margin':>14}  dominant")
    for k, m in enumerate(margins):
        flag = "" if m.clear else "  <-- too close"
        print(f"{k + 1:>4} {modes.frequency_hz[k]:8.3f} {modes.damped_frequency_hz[k]:8.3f} "
              f"{100 * modes.damping_ratio[k]:8.2f} {m.margin_hz:+7.2f} Hz {m.side:>5}  "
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
    p.add_argument("--required-margin", type=non_negative, default=0.15,
                   help="separation counted as clear, fraction of the band edge (default 0.15)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_modes)
