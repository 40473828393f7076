"""``hopperid design``: which supports keep the hopper clear of resonance."""

from __future__ import annotations

import argparse
from pathlib import Path

from hopperid.formatting import json_text
from hopperid.options import required_options
from hopperid.design.problem import DEFAULT_MARGIN, DEFAULT_VARY
from hopperid.errors import DesignError
from hopperid.options import band_values


def parse_band(text: str) -> tuple[float, float]:
    """``"7,10"`` -> (7.0, 10.0); ``"7.96"`` -> (7.96, 7.96) [Hz]
    (:func:`hopperid.options.band_values`; :class:`~hopperid.design.problem.Criteria`
    checks the range)."""
    try:
        return band_values(text, single=True)
    except ValueError as exc:
        raise DesignError(f"--operating-hz {text!r}: {exc}, e.g. 7,10") from None


def parse_bounds(text: str | None) -> dict[str, tuple[float, float]]:
    """``"support.c_x=20e3:60e3,support.b_z=10:200"`` -> {name: (low, high)} [SI]."""
    out: dict[str, tuple[float, float]] = {}
    for item in filter(None, (text or "").split(",")):
        name, eq, rng = item.partition("=")
        low, colon, high = rng.partition(":")
        try:
            if not eq or not colon:
                raise ValueError
            out[name.strip()] = (float(low), float(high))
        except ValueError:
            raise DesignError(f"--bounds {item!r}: expected NAME=LO:HI, e.g. "
                              "support.c_x=20e3:60e3") from None
    return out


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse outputs over inputs, into missing folders, or a folder for the model file;
    a folder for ``--plot`` gets ``design.png`` in it, a name without suffix ``.png`` (the
    image was written elsewhere, beside the folder, and the path printed was not it)."""
    inputs = {Path(p).resolve() for p in (args.model, args.uncertainty, args.catalogue) if p}
    if args.plot:
        plot = Path(args.plot)
        plot = plot / "design.png" if plot.is_dir() else plot
        args.plot = str(plot if plot.suffix else plot.with_suffix(".png"))
    for option in ("out", "plot"):
        path = getattr(args, option)
        if not path:
            continue
        if Path(path).resolve() in inputs:
            raise DesignError(f"--{option} {path}: would overwrite an input file")
        if Path(path).is_dir():
            raise DesignError(f"--{option} {path}: is a folder; give a file name")
        if not Path(path).parent.is_dir():
            raise DesignError(f"--{option} {path}: the folder {Path(path).parent} does not exist")


def run_design(args: argparse.Namespace) -> int:
    """Design the supports; print the proposal (JSON with --json)."""
    if args.verify and not args.setup:
        raise DesignError("--verify needs --setup SETUP.toml: the rig whose sensors and "
                          "excitations the virtual rig simulates (e.g. data/setup.toml)")
    from hopperid.design.catalogue import read_catalogue
    from hopperid.design.propose import design
    from hopperid.design.output import design_json, design_text
    from hopperid.design.robust import read_uncertainty
    from hopperid.model import read_model
    from hopperid.model.conditions import parse_across

    _check_outputs(args)
    model = read_model(args.model)
    vary = [v.strip() for v in args.vary.split(",") if v.strip()] if args.vary else DEFAULT_VARY
    result = design(model, parse_band(args.operating_hz), args.clearance, args.settle_s, vary,
                    parse_bounds(args.bounds),
                    read_uncertainty(args.uncertainty) if args.uncertainty else None,
                    read_catalogue(args.catalogue) if args.catalogue else None,
                    samples=args.samples, seed=args.seed,
                    across=[parse_across(a) for a in args.across or ()], margin=args.margin)
    doc = design_json(result)
    if args.plot:
        from hopperid.design.plot import plot_design

        doc["plot"] = str(plot_design(result, model, args.plot))
    if args.out:
        from hopperid.model import with_provenance, write_model

        write_model(with_provenance(result.model, design=f"hopperid design {args.model} "
                                    f"--operating-hz {args.operating_hz} --clearance "
                                    f"{args.clearance} --settle-s {args.settle_s} --margin "
                                    f"{args.margin}" + "".join(f" --across {a}" for a in
                                                               args.across or ())), args.out)
        doc["model_file"] = args.out
    if args.verify:
        from hopperid.design.verify import verify_design, verify_json

        doc["verify"] = verify_json(verify_design(result, args.setup, seed=args.seed))
    if args.json:
        print(json_text(doc))
    else:
        print(design_text(result), end="")
        for key in ("plot", "model_file"):
            if key in doc:
                print(f"{key.replace('_', ' ')}: {doc[key]}")
        if "verify" in doc:
            print(doc["verify"]["statement"])
    return 0


def register(subparsers) -> None:
    """Add ``hopperid design``."""
    p = subparsers.add_parser(
        "design", help="propose supports that keep the modes clear of the operating band",
        description="Find the smallest change of the support stiffness and damping (or "
                    "other parameters) that keeps every mode clear of the electromagnet's "
                    "operating band and makes free vibration settle in time. Exit 0 also "
                    "when nothing is feasible (the output then says what binds).")
    p.add_argument("model", help="model file (TOML), e.g. an update's updated_model.toml")
    required_options(p).add_argument("--operating-hz", required=True, metavar="LO,HI",
                   help="operating band of the electromagnet [Hz] (one value: a frequency)")
    p.add_argument("--clearance", type=float, default=0.15, metavar="R",
                   help="every mode at f <= LO(1-R) or f >= HI(1+R) (default 0.15)")
    p.add_argument("--settle-s", type=float, default=None, metavar="T",
                   help="free vibration decays to 5 %% within T [s]: zeta 2 pi f >= ln 20 / T")
    p.add_argument("--margin", type=float, default=DEFAULT_MARGIN, metavar="M",
                   help="keep every frequency M further from its limit and every decay rate "
                        "M faster than required, a fraction (default %(default)g); a proposal "
                        "that cannot is reported ON ITS LIMIT")
    p.add_argument("--across", action="append", default=None, metavar="NAME=LO:HI",
                   help="an operating range (repeatable), e.g. fill.m=0.5:10 from a nearly "
                        "empty hopper to a full one: clear and settling at every value")
    p.add_argument("--vary", default=None, metavar="NAMES",
                   help="comma-separated parameters as for update --free; HEAD.* for all of "
                        f"HEAD's (default {','.join(DEFAULT_VARY)})")
    p.add_argument("--bounds", default=None, metavar="NAME=LO:HI,...",
                   help="bounds [SI] (default x0.5-x2 stiffness, x0.25-x4 damping)")
    p.add_argument("--uncertainty", default=None, metavar="RESULTS",
                   help="an update's results.json: make the proposal clear with >= 95 %% "
                        "probability")
    p.add_argument("--catalogue", default=None, metavar="FILE",
                   help="TOML catalogue of mounts: answer with a part number per support")
    p.add_argument("--samples", type=int, default=2000,
                   help="Monte Carlo samples for --uncertainty and tolerances (default 2000)")
    p.add_argument("--seed", type=int, default=0, help="seed of starts and samples (default 0)")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="save mode frequencies against the main parameters here (a folder: "
                   "FOLDER/design.png; no suffix: .png)")
    p.add_argument("--out", default=None, metavar="TOML", help="write the proposed model here")
    p.add_argument("--verify", action="store_true",
                   help="simulate the proposed rig (sweep + hammer), identify it and check "
                        "that the identified modes are clear")
    p.add_argument("--setup", default=None, metavar="TOML",
                   help="rig setup for --verify (required with it): the sensors and excitations "
                        "simulated")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_design)
