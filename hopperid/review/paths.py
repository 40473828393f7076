"""Entity paths and timeline names of the review recording (one place, used by tests too).

Timelines
---------
``time``
    A duration timeline: seconds since each log's first sample (the gap logs; the raw
    signals are static strip charts over it).
``mode_phase``
    Mode animations, a sequence timeline: frame ``k`` of ``n`` is the phase ``2 pi k / n``.

FRFs, the stabilization diagram, the modal table, the MAC and the update's cost and
parameters are static (they show on every timeline): line plots drawn as 2D scenes with
their own axes in Hz, dB, iterations (:mod:`hopperid.review.plot2d`). Mode frames are on
``mode_phase`` and on the first second of ``time``.
"""

from __future__ import annotations

import re

TIME = "time"
MODE_PHASE = "mode_phase"

#: Curves of one FRF pair, in drawing order.
FRF_CURVES = ("measured", "model_initial", "model_updated")


def slug(name: str) -> str:
    """An entity-path part for a free-form name: runs of characters other than letters,
    digits, ``.``, ``-`` and ``_`` become ``_``; leading/trailing ``_`` are dropped."""
    out = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_")
    return out or "_"


def split_channel(channel: str) -> tuple[str, str]:
    """``"linear_acceleration.x"`` -> ``("linear_acceleration", "x")``; ``"data"`` -> ``("data", "data")``."""
    head, _, tail = channel.rpartition(".")
    return (head, tail) if head else (channel, channel)


def log_path(log: str) -> str:
    """Entity of one log's strip charts (every stream of it, one scene)."""
    return f"signals/{slug(log)}"


def stream_path(log: str, topic: str) -> str:
    """Entity of one stream (its gap log, on the ``time`` timeline)."""
    return f"{log_path(log)}/{slug(topic)}"


def largest_path(inputs: tuple[str, ...] | list[str]) -> str:
    """Entity of one test's largest responses (named by the test's excitations)."""
    return f"frf/{slug('_'.join(inputs))}"


def grid_path(inputs: tuple[str, ...] | list[str]) -> str:
    """Entity of one test's grid of every FRF pair (named by the test's excitations)."""
    return f"frf_grid/{slug('_'.join(inputs))}"


def mode_root(k: int) -> str:
    """Entity of mode ``k`` (0-based): every shape set of it (a view each, side by side)."""
    return f"modes/mode_{k + 1}"


def mode_path(k: int, label: str) -> str:
    """Entity of mode ``k`` (0-based) drawn with the ``label`` ("model"/"measured") shapes."""
    return f"{mode_root(k)}/{slug(label)}"


#: An output-only test's response spectra with the modes and, apart, the harmonics (a plot).
SPECTRA_PATH = "spectra/plot"
#: Its table of the harmonics (markdown), apart from the modal table.
HARMONICS_TABLE_PATH = "spectra/harmonics"
#: The harmonics marked on the stabilization diagram (their own entity, not the modes').
STABILIZATION_HARMONICS_PATH = "stabilization/harmonics"
