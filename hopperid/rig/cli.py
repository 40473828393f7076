"""``hopperid simulate``: run a test on the virtual rig and write its log and truth sidecar."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

from hopperid.ingest.setup import load_setup
from hopperid.ingest.writers import FORMATS, write_log
from hopperid.model import read_model
from hopperid.rig.drops import DropPattern
from hopperid.rig.simulate import TESTS, RigOptions, simulate_test
from hopperid.rig.truth import write_truth


def parse_assignments(text: str | None, what: str) -> dict[str, float]:
    """``"a=1,b=2.5"`` -> ``{"a": 1.0, "b": 2.5}``; raise SystemExit naming ``what`` if malformed."""
    out: dict[str, float] = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        name, sep, value = part.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise SystemExit(f"hopperid simulate: {what} expects NAME=VALUE[,NAME=VALUE...], got {part!r}")
    return out


def _floats(text: str, count: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count:
        raise SystemExit(f"hopperid simulate: {what} expects {count} comma-separated numbers, got {text!r}")
    return values


def _options(args: argparse.Namespace) -> RigOptions:
    opt = RigOptions(oversample=args.oversample, amplitude_n=args.amplitude_n,
                     chirp_method=args.chirp_method, ideal=args.ideal)
    if args.hammer_direction:
        opt = replace(opt, hammer_direction=_floats(args.hammer_direction, 3, "--hammer-direction"))
    return opt


def _drops(args: argparse.Namespace) -> DropPattern:
    starts = _floats(args.drop_burst_at_s, len(args.drop_burst_at_s.split(",")), "--drop-burst-at-s") \
        if args.drop_burst_at_s else ()
    try:
        return DropPattern(fraction=args.drop_fraction, burst_samples=args.drop_burst,
                           bursts=args.drop_bursts, burst_starts_s=starts,
                           topics=tuple(args.drop_topic or ()))
    except ValueError as err:
        raise SystemExit(f"hopperid simulate: --drop-*: {err}") from None


def run_simulate(args: argparse.Namespace) -> int:
    """Simulate, write the log and ``LOG.truth.json``, print a one-paragraph summary."""
    model, setup = read_model(args.model), load_setup(args.setup)
    offsets: dict[str, float] = {}
    for item in args.clock_offset or ():
        offsets.update(parse_assignments(item, "--clock-offset"))
    start = time.perf_counter()
    recording, truth = simulate_test(
        model, setup, args.test, duration_s=args.duration_s, rate_hz=args.rate_hz,
        band_hz=_floats(args.band, 2, "--band"), seed=args.seed,  # type: ignore[arg-type]
        true_parameters=parse_assignments(args.true, "--true"), drops=_drops(args),
        clock_offsets_s=offsets, excitation=args.excitation, options=_options(args))
    elapsed = time.perf_counter() - start
    out = Path(args.out)
    write_log(recording, out, format=args.format)
    sidecar = write_truth(truth, out)
    print(f"{args.test} test, {args.duration_s:g} s at {args.rate_hz:g} Hz, seed {args.seed}: "
          f"{len(recording.streams)} streams simulated in {elapsed:.2f} s")
    print(f"wrote {out} ({out.stat().st_size} bytes) and {sidecar}")
    for warning in recording.warnings:
        print(f"warning: {warning}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hopperid simulate``."""
    p = subparsers.add_parser(
        "simulate", help="simulate a lab test on the virtual rig and write its log",
        description="Simulate a test of the hopper on its model (with optional 'true' parameters) "
        "through a virtual DAQ (noise, anti-alias filter, decimation, quantization, drops, clock "
        "offsets); write the log and a LOG.truth.json sidecar with the truth.")
    p.add_argument("model", help="nominal model file (TOML)")
    p.add_argument("--setup", required=True, help="test-setup file (TOML): sensors and excitations")
    p.add_argument("--test", choices=TESTS, default="chirp")
    p.add_argument("--duration-s", type=float, default=60.0, help="record length [s] (default 60)")
    p.add_argument("--band", default="2,45", help="excited band LO,HI [Hz] (default 2,45)")
    p.add_argument("--rate-hz", type=float, default=1000.0, help="output sample rate [Hz] (default 1000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--true", help="true parameters differing from the model, NAME=VALUE,... "
                   "(e.g. support.3.c_z=56000,rod.b=1.4)")
    p.add_argument("--drop-fraction", type=float, default=0.0,
                   help="fraction of messages dropped at random, each stream its own (default 0)")
    p.add_argument("--drop-burst", type=int, default=0, metavar="SAMPLES",
                   help="also drop bursts of this many consecutive messages (default 0: none)")
    p.add_argument("--drop-bursts", type=int, default=1, metavar="COUNT",
                   help="bursts per stream, at seeded random places (default 1)")
    p.add_argument("--drop-burst-at-s", metavar="T,T...", help="burst start times [s] instead")
    p.add_argument("--drop-topic", action="append", metavar="TOPIC",
                   help="drop only in this stream (repeatable; default every stream)")
    p.add_argument("--clock-offset", action="append", metavar="TOPIC=SECONDS",
                   help="offset added to a topic's stamps [s] (repeatable)")
    p.add_argument("--format", choices=FORMATS, default=None, help="log format (default from the extension)")
    p.add_argument("--excitation", help="setup excitation to drive (default: the first suitable one)")
    p.add_argument("--amplitude-n", type=float, default=None,
                   help="magnet amplitude [N] (random: RMS); default 0.5 (random 0.25)")
    p.add_argument("--chirp-method", choices=("linear", "log"), default="linear")
    p.add_argument("--hammer-direction", help="hammer force direction X,Y,Z in the hopper frame")
    p.add_argument("--oversample", type=int, default=4, help="simulation rate / output rate (default 4)")
    p.add_argument("--ideal", action="store_true", help="no noise, quantization or clipping")
    p.add_argument("--out", required=True, help="log file to write")
    p.set_defaults(func=run_simulate)
