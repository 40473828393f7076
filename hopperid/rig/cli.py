"""``hopperid simulate``: run a test on the virtual rig and write its log and truth sidecar."""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import replace
from pathlib import Path

from hopperid.options import required_options
from hopperid.errors import OptionError
from hopperid.ingest.setup import load_setup
from hopperid.ingest.writers import FORMATS, write_log
from hopperid.model import read_model
from hopperid.rig.sensors import PanelResonance, random_lab_faults
from hopperid.rig.drops import DropPattern
from hopperid.rig.simulate import TESTS, RigOptions, simulate_test
from hopperid.rig.truth import truth_path, write_truth
from hopperid.options import non_negative, number, positive


def parse_assignments(text: str | None, what: str) -> dict[str, float]:
    """``"a=1,b=2.5"`` -> ``{"a": 1.0, "b": 2.5}``; raise OptionError naming ``what`` if malformed."""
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
            raise OptionError(f"{what} expects NAME=VALUE[,NAME=VALUE...], got {part!r}")
    return out


def _floats(text: str, count: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count or not all(map(math.isfinite, values)):
        raise OptionError(f"{what} expects {count} comma-separated numbers, got {text!r}")
    return values


def _options(args: argparse.Namespace) -> RigOptions:
    opt = RigOptions(oversample=args.oversample, amplitude_n=args.amplitude_n,
                     chirp_method=args.chirp_method, ideal=args.ideal,
                     operating_hz=args.operating_hz)
    if args.hammer_direction:
        opt = replace(opt, hammer_direction=_floats(args.hammer_direction, 3, "--hammer-direction"))
    return replace(opt, faults=_faults(args))


def _panel(text: str | None) -> PanelResonance | None:
    if not text:
        return None
    channel, _, rest = text.partition(":")
    numbers = rest.split(":")
    try:
        values = [float(v) for v in numbers]
        return PanelResonance(channel, *values)
    except (TypeError, ValueError):
        raise OptionError(f"--panel expects SENSOR.AXIS:FREQUENCY_HZ[:DAMPING_RATIO] "
                          f"(e.g. s3.z:41), got {text!r}") from None


def _faults(args: argparse.Namespace):
    setup = load_setup(args.setup)
    sensors = {s.name: len(s.fields) for s in setup.sensors}
    axes = {f"{s}.{'xyz'[k]}" for s, n in sensors.items() for k in range(n)}
    panel = _panel(args.panel)
    if panel is not None and panel.channel not in axes:
        raise OptionError(f"--panel channel {panel.channel!r} is no sensor axis of {args.setup}")
    for name in ("position_error_m", "sensitivity_error", "max_delay_s"):
        if getattr(args, name) < 0:
            raise OptionError(f"--{name.replace('_', '-')} must be >= 0")
    faults = random_lab_faults(sensors, args.fault_seed, args.position_error_m,
                               args.sensitivity_error, args.max_delay_s, panel)
    gains = _channel_gains(args.channel_gain or [], axes, args.setup)
    return replace(faults, sensitivity={**faults.sensitivity, **gains}) if gains else faults


def _channel_gains(texts: list[str], axes: set[str], setup: str) -> dict[str, float]:
    """``--channel-gain s2.y:0.5`` (repeatable): a channel's true over declared sensitivity;
    ``axes``: the setup's sensor axes (``"s2.y"``)."""
    out = {}
    for text in texts:
        channel, _, value = text.partition(":")
        try:
            factor = float(value)
        except ValueError:
            factor = float("nan")
        if channel not in axes or not (math.isfinite(factor) and factor != 0):
            raise OptionError(f"--channel-gain expects SENSOR.AXIS:FACTOR with a sensor axis of "
                              f"{setup} and a finite non-zero factor (e.g. s2.y:0.5, s4.z:-1), "
                              f"got {text!r}")
        out[channel] = factor
    return out


def _drops(args: argparse.Namespace) -> DropPattern:
    starts = _floats(args.drop_burst_at_s, len(args.drop_burst_at_s.split(",")), "--drop-burst-at-s") \
        if args.drop_burst_at_s else ()
    try:
        return DropPattern(fraction=args.drop_fraction, burst_samples=args.drop_burst,
                           bursts=args.drop_bursts, burst_starts_s=starts,
                           topics=tuple(args.drop_topic or ()))
    except ValueError as err:
        raise OptionError(f"--drop-*: {err}") from None


def _write_whole(recording, truth, out: Path, fmt: str | None) -> Path:
    """Write the log and its truth sidecar beside ``out`` and move them into place; return
    the sidecar. A full disk or any failure leaves neither a partial file nor a temporary."""
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.tmp{out.suffix}")
    try:
        write_log(recording, tmp, format=fmt)
        os.replace(write_truth(truth, tmp), truth_path(out))
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        truth_path(tmp).unlink(missing_ok=True)
        raise
    return truth_path(out)


def run_simulate(args: argparse.Namespace) -> int:
    """Simulate, write the log and ``LOG.truth.json``, print a one-paragraph summary."""
    model, setup = read_model(args.model), load_setup(args.setup)
    offsets: dict[str, float] = {}
    for item in args.clock_offset or ():
        offsets.update(parse_assignments(item, "--clock-offset"))
    out = Path(args.out)
    if out.resolve() in {Path(p).resolve() for p in (args.model, args.setup, setup.model)}:
        raise OptionError(f"{out}: --out is an input of the simulation; it is never written over")
    if out.is_dir():
        raise OptionError(f"{out}: --out is a folder; give a log file name (e.g. {out / 'test.mcap'})")
    if not out.parent.is_dir():
        raise OptionError(f"{out}: --out: the folder {out.parent} does not exist")
    start = time.perf_counter()
    try:
        recording, truth = simulate_test(
            model, setup, args.test, duration_s=args.duration_s, rate_hz=args.rate_hz,
            band_hz=_floats(args.band, 2, "--band"), seed=args.seed,  # type: ignore[arg-type]
            true_parameters=parse_assignments(args.true, "--true"), drops=_drops(args),
            clock_offsets_s=offsets, excitation=args.excitation, options=_options(args))
    except ValueError as exc:   # an option the test cannot be simulated with (it names it)
        raise OptionError(f"{exc}") from None
    elapsed = time.perf_counter() - start
    sidecar = _write_whole(recording, truth, out, args.format)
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
    required = required_options(p)
    required.add_argument("--setup", required=True, help="test-setup file (TOML): sensors and excitations")
    p.add_argument("--test", choices=TESTS, default="chirp", help="the test to run (default chirp)")
    p.add_argument("--duration-s", type=positive, default=60.0, help="record length [s] (default 60)")
    p.add_argument("--band", default="2,45", help="excited band LO,HI [Hz] (default 2,45)")
    p.add_argument("--rate-hz", type=positive, default=1000.0, help="output sample rate [Hz] (default 1000)")
    p.add_argument("--seed", type=number(0, integer=True), default=0, help="random seed of noise and drops (default 0)")
    p.add_argument("--true", help="true parameters differing from the model, NAME=VALUE,... "
                   "(e.g. support.3.c_z=56000,rod.b=1.4)")
    p.add_argument("--drop-fraction", type=number(0.0, 1.0), default=0.0,
                   help="fraction of messages dropped at random, each stream its own (default 0)")
    p.add_argument("--drop-burst", type=number(0, integer=True), default=0, metavar="SAMPLES",
                   help="also drop bursts of this many consecutive messages (default 0: none)")
    p.add_argument("--drop-bursts", type=number(1, integer=True), default=1, metavar="COUNT",
                   help="bursts per stream, at seeded random places (default 1)")
    p.add_argument("--drop-burst-at-s", metavar="T,T...", help="burst start times [s] instead")
    p.add_argument("--drop-topic", action="append", metavar="TOPIC",
                   help="drop only in this stream (repeatable; default every stream)")
    p.add_argument("--clock-offset", action="append", metavar="TOPIC=SECONDS",
                   help="offset added to a topic's stamps [s] (repeatable)")
    p.add_argument("--format", choices=FORMATS, default=None, help="log format (default from the extension)")
    p.add_argument("--excitation", help="setup excitation to drive (default: the first suitable one)")
    p.add_argument("--amplitude-n", type=positive, default=None,
                   help="magnet amplitude [N] (random: RMS); default 0.5 (random 0.25)")
    p.add_argument("--chirp-method", choices=("linear", "log"), default="linear",
                   help="frequency law of the chirp sweep (default linear)")
    p.add_argument("--operating-hz", type=positive, default=None,
                   help="operating test: the magnet's frequency [Hz] (lines at it and its "
                   "multiples; default the model file's excitation frequency_hz)")
    p.add_argument("--hammer-direction", help="hammer force direction X,Y,Z in the hopper frame")
    p.add_argument("--oversample", type=number(1, 64, integer=True), default=4, help="simulation rate / output rate (default 4)")
    p.add_argument("--ideal", action="store_true", help="no noise, quantization or clipping")
    lab = p.add_argument_group("lab faults (random per sensor, seeded by --fault-seed; in the truth sidecar)")
    lab.add_argument("--position-error-m", type=non_negative, default=0.0,
                     help="std of each sensor's mounting offset per hopper axis [m] (e.g. 0.003)")
    lab.add_argument("--sensitivity-error", type=non_negative, default=0.0,
                     help="std of each channel's relative sensitivity error (e.g. 0.015)")
    lab.add_argument("--max-delay-s", type=non_negative, default=0.0,
                     help="DAQ delay per sensor, uniform in [0, this] [s] (e.g. 0.00025)")
    lab.add_argument("--panel", metavar="SENSOR.AXIS:HZ[:ZETA]",
                     help="a local panel resonance under one sensor axis, e.g. s3.z:41:0.02")
    lab.add_argument("--channel-gain", action="append", metavar="SENSOR.AXIS:FACTOR",
                     help="a channel's true over declared sensitivity, repeatable: s2.y:0.5 "
                          "(a sensitivity typed wrong), s4.z:-1 (a sensor mounted backwards)")
    lab.add_argument("--fault-seed", type=int, default=0, help="seed of the random faults (default 0)")
    required.add_argument("--out", required=True, help="log file to write")
    p.set_defaults(func=run_simulate)
