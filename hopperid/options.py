"""The command line's shared option helpers.

Every numeric option of the ``hopperid`` command line is parsed by one of these argparse
``type`` callables, so a bad value (NaN, inf, out of range, not a number) is refused with a
one-line ``argument --NAME: ...`` error and exit code 2 before any work starts. Also here:
the "required options" group of a sub-command's help, and the check that an output file
is not one of the run's inputs.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path

from hopperid.errors import OutputError


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           integer: bool = False) -> Callable[[str], float]:
    """An argparse ``type``: a finite number in ``[low, high]`` (``(low, high]`` if ``low_open``).

    Parameters
    ----------
    low, high : float, optional
        Bounds (none by default).
    low_open : bool
        Exclude ``low`` itself (for quantities that must be strictly positive).
    integer : bool
        Parse an integer instead of a float.
    """
    def parse(text: str) -> float:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            kind = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
        if low is not None and (value < low or (low_open and value == low)):
            raise argparse.ArgumentTypeError(
                f"{text} must be {'>' if low_open else '>='} {low:g}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text} must be <= {high:g}")
        return value

    parse.__name__ = "integer" if integer else "number"   # argparse names it in errors
    return parse


#: Strictly positive finite floats (frequencies, durations, rates).
positive = number(0.0, low_open=True)
#: Non-negative finite floats (weights, amplitudes).
non_negative = number(0.0)
#: A fraction in [0, 1].
fraction = number(0.0, 1.0)


def band_values(text: str, *, single: bool = False) -> tuple[float, float]:
    """``"LO,HI"`` -> (lo, hi) [Hz], and with ``single`` also ``"F"`` -> (F, F), not yet
    checked for range (the one band parser: :func:`band`, the design's operating band).

    Raises
    ------
    ValueError
        ``"expected LO,HI in Hz"`` when the text is not that (the caller names it).
    """
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in ((1, 2) if single else (2,)):
        raise ValueError("expected LO,HI in Hz")
    return values[0], values[-1]


def band(text: str) -> tuple[float, float]:
    """An argparse ``type``: ``"LO,HI"`` -> (lo, hi) [Hz], finite with ``0 <= LO < HI``."""
    try:
        lo, hi = band_values(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{exc}, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise argparse.ArgumentTypeError(f"band {text!r} must be finite with 0 <= LO < HI")
    return lo, hi


def refuse_input_as_output(out: Path, inputs: Iterable[str | Path], option: str) -> None:
    """Raise :class:`OutputError` if the output file ``out`` is one of ``inputs``, a folder,
    or in a folder that does not exist (checked before any work, not after it)."""
    if out.resolve() in {Path(p).resolve() for p in inputs}:
        raise OutputError(f"{out}: {option} is an input of the run; it is never written over "
                          "(choose another file)")
    if out.is_dir():
        raise OutputError(f"{out}: {option} is a folder; give a file name")
    if not out.parent.is_dir():
        raise OutputError(f"{out}: {option}: the folder {out.parent} does not exist")
    if not os.access(out.parent, os.W_OK):
        raise OutputError(f"{out}: {option}: the folder {out.parent} is not writable")


def required_options(parser: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The "required options" group of a sub-command's parser (shown apart in its help)."""
    return parser.add_argument_group("required options")
