"""The SSI stabilization figure of an output-only test (matplotlib Agg, no pyplot).

One panel per test: the SSI-cov poles by model order (stable, not stable), the selected
modes numbered as in the report's modes table, and the harmonics (lines of the running
machine, never modes) marked apart in their own colour, over the response spectra
(lines included; ``spectrum.<k>.level_db``: each channel's PSD over its median, averaged
[dB]). Drawn from the results files
alone (the document and ``arrays.npz``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hopperid.figures.plots import SELECTED_SPREAD, TITLE_Y, per_test_panels

#: Colour of the harmonics (the modes are red, ``C3``).
HARMONIC_COLOUR = "C1"


def _spectrum(ax, arrays: dict[str, np.ndarray], k: int) -> None:
    """The sum of test ``k``'s response spectra behind its poles (own dB axis, right)."""
    if f"spectrum.{k}.level_db" not in arrays:
        return
    back = ax.twinx()
    f, level = arrays[f"spectrum.{k}.frequency_hz"], arrays[f"spectrum.{k}.level_db"]
    back.fill_between(f, level, level.min(), color="0.88", zorder=0)
    back.plot(f, level, color="0.55", lw=0.8)
    back.set_ylabel("response PSD [dB re median]", color="0.45")
    ax.set_zorder(back.get_zorder() + 1)
    ax.patch.set_visible(False)


def _marks(ax, frequencies_hz: list[float], names: list[str], colour: str, ls: str) -> None:
    top = ax.get_xaxis_transform()
    for f, name in zip(frequencies_hz, names):
        ax.axvline(f, color=colour, lw=0.9, ls=ls, zorder=1)
        ax.text(f, 1.01, name, transform=top, color=colour, fontsize=8, ha="center",
                va="bottom", clip_on=False)


def _panel(ax, arrays: dict[str, np.ndarray], document: dict[str, Any], k: int,
           rows: np.ndarray) -> None:
    order = arrays["stabilization.order"][rows]
    freq = arrays["stabilization.frequency_hz"][rows]
    stable = arrays["stabilization.stable"][rows].astype(bool)
    _spectrum(ax, arrays, k)
    tests = (document.get("identify") or {}).get("tests", [])
    log = str(tests[k]["log"][0]) if k < len(tests) and tests[k].get("log") else ""
    modes = [(i, m["frequency_hz"]) for i, m in enumerate(document.get("modes", []), start=1)
             if m.get("frequency_hz") is not None and (not log or log in m.get("tests", [log]))]
    near = np.zeros(freq.shape, bool)
    for _, f_mode in modes:
        near |= np.abs(freq / f_mode - 1) < SELECTED_SPREAD
    ax.plot(freq[~stable], order[~stable], "x", color="0.55", ms=3, mew=0.7, label="not stable")
    ax.plot(freq[stable & ~near], order[stable & ~near], "o", color="C0", ms=3.5, mfc="none",
            mew=0.9, label="stable")
    ax.plot(freq[stable & near], order[stable & near], "o", color="C3", ms=3.5, mew=0.0,
            label="stable, of a selected mode")
    _marks(ax, [f for _, f in modes], [str(i) for i, _ in modes], "C3", "--")
    lines = [h["frequency_hz"] for h in document.get("harmonics", [])]
    _marks(ax, lines, [f"h{i}" for i in range(1, len(lines) + 1)], HARMONIC_COLOUR, "-")
    ax.plot([], [], color="C3", ls="--", label="selected mode (number above)")
    ax.plot([], [], color=HARMONIC_COLOUR, ls="-", label="harmonic, not a mode (h above)")
    ax.set_ylabel("model order (state dimension)")
    ax.set_title(f"SSI-cov, {Path(log).name or f'test {k}'}", fontsize=10, pad=14, y=TITLE_Y)
    ax.legend(loc="upper left", bbox_to_anchor=(1.12, 1.0), fontsize=8, borderaxespad=0)


def plot_ssi_stabilization(arrays: dict[str, np.ndarray], document: dict[str, Any],
                           path: Path) -> Path:
    """The SSI stabilization diagram of each output-only test, harmonics marked apart.

    Parameters
    ----------
    arrays : dict
        ``stabilization.order``, ``.frequency_hz`` [Hz], ``.stable``, ``.test`` and the
        response spectra ``spectrum.<k>.frequency_hz`` [Hz], ``spectrum.<k>.level_db`` [dB].
    document : dict
        The results document (its ``modes``, ``harmonics`` and ``identify.tests``).
    path : Path
        The PNG file written.

    Returns
    -------
    Path
    """
    return per_test_panels(arrays, lambda ax, k, rows: _panel(ax, arrays, document, k, rows),
                           "SSI-cov stabilization diagrams: modes and, apart, the harmonics",
                           path, right_in=3.3)
