"""The report's FRF, stabilization and margin figures (matplotlib Agg, no pyplot).

Every figure is drawn from the results files (the document and its arrays) alone, so that a
report can be redrawn from a results folder. FRFs are magnitudes in dB re 1 (m/s^2)/N with
the phase drawn only where the coherence says the measurement holds, and the coherence
beneath; a channel where the model predicts no response is listed, not drawn.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_coverage", "plot_frf", "plot_frf_grid", "plot_margins", "plot_stabilization", "save"]

#: FRF magnitude axis label.
DB_LABEL = "|H| [dB re 1 (m/s²)/N]"
#: The phase is drawn where the coherence reaches this.
PHASE_COHERENCE = 0.5
#: A channel whose modelled peak is this far below the largest channel's has no modelled
#: response (exact zeros up to round-off, e.g. y channels under an x excitation).
NO_RESPONSE = 1e-6
#: Stable poles within this relative distance of a selected mode are drawn as its poles.
SELECTED_SPREAD = 0.005
#: The note in the small multiples' panel of a channel with no modelled response.
NO_RESPONSE_NOTE = "no modelled\nresponse:\nnot plotted"
#: Channels drawn in full per test: the driving point and the largest responses.
FEATURED = 4

#: zlib level of the PNG files: 1 writes the same pixels faster than Pillow's default 6
#: (files 20-40 % larger).
PNG_COMPRESS_LEVEL = 1

#: Axes titles sit at this height (axes fraction) above their ``pad``: a fixed position, as
#: no axis carries labels on top (matplotlib would measure every tick label to place them).
TITLE_Y = 1.0

#: Colour of the reference (grid) lines (matplotlib's default grid colour).
GRID_COLOR = "#b0b0b0"
#: Magnitude axes carry about this many labelled ticks.
DB_TICKS = 5
#: Phase ticks [deg] and coherence ticks of the featured FRFs.
PHASE_TICKS, COHERENCE_TICKS = (-180, 0, 180), (0, PHASE_COHERENCE, 1)

MODEL_STYLES = (("model_initial", "initial model", "C1", "--"),
                ("model_updated", "updated model", "C2", "-"))


def save(fig: Figure, path: Path) -> Path:
    """Render ``fig`` with the Agg canvas into ``path`` (PNG, 100 dpi, zlib level
    :data:`PNG_COMPRESS_LEVEL`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : Path
        The PNG file written.

    Returns
    -------
    Path
        ``path``.
    """
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=100, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return path


def fixed_margins(fig: Figure, left: float, right: float, top: float, bottom: float,
            **spacing: float) -> dict[str, float]:
    """Subplot parameters for fixed margins given in inches (``left=0.8`` leaves 0.8 in for
    the y labels), for ``fig.subplots_adjust`` or ``add_gridspec``. A fixed layout draws
    the figure once; matplotlib's constrained layout measured every label and tick in
    extra passes (most of the report's drawing time)."""
    width, height = fig.get_size_inches()
    return {"left": left / width, "right": 1 - right / width, "top": 1 - top / height,
            "bottom": bottom / height, **spacing}


def db(h: np.ndarray) -> np.ndarray:
    """``20 log10 |h|`` [dB]; zeros give -inf."""
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.abs(h))


def frf_title(info: dict[str, Any]) -> str:
    """``"chirp test (chirp.mcap, whole-record, input magnet)"``."""
    log = Path(str(info.get("log", ""))).name
    details = ", ".join(x for x in (log, info.get("estimator", ""),
                                    "input " + ", ".join(info.get("inputs", []))) if x)
    return f"{info.get('excitation') or 'FRF'} test ({details})"


def modelled(arrays: dict[str, np.ndarray], key: str) -> np.ndarray:
    """Per channel: whether the model predicts a response (bool, ``[channel]``)."""
    name = next((f"frf.{key}.{s[0]}" for s in reversed(MODEL_STYLES)
                 if f"frf.{key}.{s[0]}" in arrays), None)
    if name is None:
        return np.ones(arrays[f"frf.{key}.H"].shape[0], bool)
    peak = np.abs(arrays[name]).max(axis=(1, 2))
    return peak > NO_RESPONSE * max(float(peak.max()), np.finfo(float).tiny)


def coherence(arrays: dict[str, np.ndarray], key: str) -> np.ndarray:
    """The (multiple) coherence ``[channel, f]`` of an FRF (a per-input array
    ``[channel, input, f]`` gives the largest over its inputs)."""
    gamma2 = np.asarray(arrays[f"frf.{key}.coherence"], float)
    return gamma2.max(axis=1) if gamma2.ndim == 3 else gamma2


def featured_channels(arrays: dict[str, np.ndarray], key: str, driving: Sequence[int]) -> list[int]:
    """The driving point(s) first, then the channels of largest coherent measured response."""
    h, coh = arrays[f"frf.{key}.H"], coherence(arrays, key)
    strength = np.max(np.abs(h).max(axis=1) * (coh >= PHASE_COHERENCE), axis=1)
    strength = np.where(modelled(arrays, key), strength, -1.0)
    chosen = [c for c in driving if strength[c] >= 0]
    chosen += [int(c) for c in np.argsort(-strength) if c not in chosen and strength[c] >= 0]
    return chosen[:FEATURED]


def frequency_axis(ax, frequency_hz: np.ndarray, log: bool, labels: bool = True) -> None:
    """Linear or logarithmic frequency axis; log ticks at 1-2-5 steps, labelled plainly."""
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    if log:
        ax.set_xscale("log")
        lo, hi = float(np.min(frequency_hz)), float(np.max(frequency_hz))
        ticks = [m * 10.0 ** e for e in range(-1, 4) for m in (1, 2, 5) if lo <= m * 10.0 ** e <= hi]
        ax.set_xticks(ticks)
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.tick_params(labelbottom=labels)


def pin_ticks(axis, lo: float, hi: float) -> np.ndarray:
    """The values where ``axis``'s major locator puts ticks within ``[lo, hi]`` (data units),
    pinned on ``axis`` (a ``FixedLocator``: matplotlib then builds no tick outside the view)
    and returned for the reference lines."""
    from matplotlib.ticker import FixedLocator

    values = np.asarray(axis.get_major_locator().tick_values(lo, hi), float)
    values = values[(values >= lo) & (values <= hi)]
    axis.set_major_locator(FixedLocator(values))
    return values


def no_ticks(axis) -> None:
    """No tick objects at all on ``axis`` (major and minor): an inner panel's scale is read
    from its row's or column's outer panel and the :func:`reference_lines`."""
    from matplotlib.ticker import NullLocator

    axis.set_major_locator(NullLocator())
    axis.set_minor_locator(NullLocator())


def reference_lines(ax, x: np.ndarray, y: np.ndarray) -> None:
    """The grid, as two plain lines broken by NaN: vertical at ``x``, horizontal at ``y``
    (data units), across the axes; the look of ``ax.grid(lw=0.3, alpha=0.5)`` without a
    tick per grid line."""
    style = {"color": GRID_COLOR, "lw": 0.3, "alpha": 0.5, "zorder": 0.5,
             "scalex": False, "scaley": False}
    across = np.tile([0.0, 1.0, np.nan], len(x))
    ax.plot(np.repeat(x, 3), across, transform=ax.get_xaxis_transform(), **style)
    across = np.tile([0.0, 1.0, np.nan], len(y))
    ax.plot(across, np.repeat(y, 3), transform=ax.get_yaxis_transform(), **style)


def _phase(h: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Wrapped phase [deg] with breaks (NaN) at the wraps and where ``mask`` is False."""
    deg = np.degrees(np.angle(h))
    jump = np.r_[False, np.abs(np.diff(deg)) > 180]
    deg = np.where(jump, np.nan, deg)
    return deg if mask is None else np.where(mask, deg, np.nan)


def _frf_column(axes, arrays, key, c, i, f) -> None:
    """Magnitude, phase (coherent lines only) and coherence of channel ``c``, input ``i``."""
    mag, ph, co = axes
    h = arrays[f"frf.{key}.H"][c, i]
    gamma2 = coherence(arrays, key)[c]
    coherent = gamma2 >= PHASE_COHERENCE
    mag.plot(f, db(h), color="C0", lw=0.9, label="measured")
    ph.plot(f, _phase(h, coherent), color="C0", lw=0.9)
    for name, label, color, style in MODEL_STYLES:
        if f"frf.{key}.{name}" in arrays:
            model = arrays[f"frf.{key}.{name}"][c, i]
            mag.plot(f, db(model), style, color=color, lw=1.0, label=label)
            ph.plot(f, _phase(model), style, color=color, lw=0.8)
    co.plot(f, gamma2, color="0.3", lw=0.8)
    co.axhline(PHASE_COHERENCE, color="C3", lw=0.6, ls=":")
    finite = db(h)[np.isfinite(db(h))]
    if finite.size:
        mag.set_ylim(np.percentile(finite, 1) - 10, finite.max() + 10)
    ph.set_ylim(-190, 190)
    co.set_ylim(0, 1.05)


def _column_ticks(axes: Sequence, frequency_hz: np.ndarray, log: bool, first: bool) -> None:
    """A featured FRF column's scales: one frequency range [Hz] for its three rows, ticked
    and labelled on the bottom (coherence) row only; the magnitude with about
    :data:`DB_TICKS` ticks; the phase and coherence (one scale in every column) ticked in
    the ``first`` column only; the grid as :func:`reference_lines`."""
    from matplotlib.ticker import MaxNLocator

    lo, hi = float(frequency_hz.min()), float(frequency_hz.max())
    mag, ph, co = axes
    mag.yaxis.set_major_locator(MaxNLocator(DB_TICKS, steps=[1, 2, 2.5, 5, 10]))
    for r, ax in enumerate(axes):
        frequency_axis(ax, frequency_hz, log, labels=r == 2)
        ax.set_xlim(lo, hi)
        if r < 2:
            no_ticks(ax.xaxis)
    co.set_xlabel("frequency [Hz]")
    ticks = pin_ticks(co.xaxis, lo, hi)
    reference_lines(mag, ticks, pin_ticks(mag.yaxis, *mag.get_ylim()))
    for ax, values in ((ph, PHASE_TICKS), (co, COHERENCE_TICKS)):
        if first:
            ax.set_yticks(values)
        else:
            no_ticks(ax.yaxis)
        reference_lines(ax, ticks, np.array(values, float))


def plot_frf(arrays: dict[str, np.ndarray], key: str, info: dict[str, Any], path: Path, *,
             driving: Sequence[int] = (), log_frequency: bool = False) -> Path:
    """The featured channels of one test: magnitude, coherent phase and coherence.

    Parameters
    ----------
    arrays : dict
        ``frf.<key>.frequency_hz`` [Hz], ``.H`` [(m/s^2)/N], ``.coherence`` and the model
        FRFs.
    key : str
        The FRF's key in ``arrays``.
    info : dict
        The document's ``frfs`` entry (channels, inputs, excitation, log, estimator).
    path : Path
        The PNG file written.
    driving : sequence of int
        Driving-point channel indices (drawn first).
    log_frequency : bool
        Logarithmic frequency axis.

    Returns
    -------
    Path
    """
    f = arrays[f"frf.{key}.frequency_hz"]
    n_in = arrays[f"frf.{key}.H"].shape[1]
    channels = info.get("channels") or [f"ch{c}" for c in range(arrays[f"frf.{key}.H"].shape[0])]
    chosen = featured_channels(arrays, key, driving)
    fig = Figure(figsize=(4.2 * len(chosen), 6.2))
    grid = fig.add_gridspec(3, len(chosen), height_ratios=(3, 1.3, 1),
                            **fixed_margins(fig, 0.95, 0.15, 0.6, 0.5, wspace=0.16, hspace=0.12))
    for col, c in enumerate(chosen):
        axes = [fig.add_subplot(grid[r, col]) for r in range(3)]
        _frf_column(axes, arrays, key, c, 0, f)
        _column_ticks(axes, f, log_frequency, first=col == 0)
        role = "driving point" if c in driving else "largest response"
        axes[0].set_title(f"{channels[c]} ({role})", fontsize=10, y=TITLE_Y)
        if col == 0:
            axes[0].set_ylabel(DB_LABEL)
            axes[1].set_ylabel("phase [deg]\n(coherent lines)")
            axes[2].set_ylabel("coherence")
            axes[0].legend(fontsize=8, loc="lower right")
    extra = f"; first input of {n_in}" if n_in > 1 else ""
    fig.suptitle(f"{frf_title(info)}: driving point and largest responses{extra}")
    return save(fig, path)


def plot_frf_grid(arrays: dict[str, np.ndarray], key: str, info: dict[str, Any], path: Path, *,
                  log_frequency: bool = False) -> Path:
    """Small multiples: the magnitude of every channel, measured against the updated model;
    channels with no modelled response are named and left empty.

    Parameters
    ----------
    arrays : dict
        ``frf.<key>.frequency_hz`` [Hz], ``.H`` [(m/s^2)/N] and the model FRFs.
    key : str
        The FRF's key in ``arrays``.
    info : dict
        The document's ``frfs`` entry (channels, inputs, excitation).
    path : Path
        The PNG file written.
    log_frequency : bool
        Log frequency axis.

    Returns
    -------
    Path
    """
    f = arrays[f"frf.{key}.frequency_hz"]
    h = arrays[f"frf.{key}.H"]
    channels = info.get("channels") or [f"ch{c}" for c in range(h.shape[0])]
    has = modelled(arrays, key)
    cols = 6
    rows = -(-h.shape[0] // cols)
    height = 1.75 * rows + 0.8
    fig = Figure(figsize=(2.3 * cols, height))
    grid = fig.add_gridspec(rows, cols, left=0.05, right=0.99, bottom=0.55 / height,
                            top=1 - 0.5 / height, wspace=0.08, hspace=0.28)
    finite = db(h[has])[np.isfinite(db(h[has]))]
    limits = ((float(f.min()), float(f.max())),
              (np.percentile(finite, 1) - 10, finite.max() + 10) if finite.size else (-100, 0))
    model = next((n for n, *_ in reversed(MODEL_STYLES) if f"frf.{key}.{n}" in arrays), None)
    for c in np.flatnonzero(~has):
        _empty_panel(fig, grid[c // cols, c % cols], channels[c])
    panels = {int(c): fig.add_subplot(grid[c // cols, c % cols]) for c in np.flatnonzero(has)}
    lines = _outer_ticks(panels, len(h), cols, f, limits, log_frequency)
    for c, ax in panels.items():
        ax.set_title(channels[c], fontsize=8, pad=2, y=TITLE_Y)
        reference_lines(ax, *lines)
        ax.plot(f, db(h[c, 0]), color="C0", lw=0.6)
        if model:
            ax.plot(f, db(arrays[f"frf.{key}.{model}"][c, 0]), color="C2", lw=0.7)
    fig.suptitle(f"{frf_title(info)}: every channel, {DB_LABEL} "
                 "(blue measured, green updated model)", fontsize=10)
    return save(fig, path)


def _empty_panel(fig: Figure, cell, title: str) -> None:
    """The panel of a channel with no modelled response in the small multiples: its frame,
    title and a note, drawn on the figure at the grid ``cell`` (no axes: nothing to scale)."""
    from matplotlib import rcParams
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import offset_copy

    box = cell.get_position(fig)
    fig.add_artist(Rectangle((box.x0, box.y0), box.width, box.height, fill=False,
                             lw=rcParams["axes.linewidth"], ec=rcParams["axes.edgecolor"],
                             transform=fig.transFigure))
    above = offset_copy(fig.transFigure, fig=fig, y=2, units="points")   # the axes' title pad
    fig.text(box.x0 + box.width / 2, box.y1, title, fontsize=8, ha="center", va="baseline",
             transform=above)
    fig.text(box.x0 + box.width / 2, box.y0 + box.height / 2, NO_RESPONSE_NOTE, fontsize=7,
             color="0.4", ha="center", va="center")


def _outer_ticks(panels: dict, n: int, cols: int, frequency_hz: np.ndarray,
                 limits: tuple[tuple[float, float], tuple[float, float]],
                 log: bool) -> tuple[np.ndarray, np.ndarray]:
    """Small multiples' scales: every panel (``panels``: channel -> axes, of ``n`` channels
    in rows of ``cols``) gets the same ``limits`` (frequency [Hz], dB); labelled ticks only on
    the outer panels (frequency on the lowest panel of each column, dB on the first panel of
    each row), none at all on the inner ones. Returns the tick values (frequency, dB) for
    every panel's reference lines."""
    (f_lo, f_hi), (y_lo, y_hi) = limits
    x = y = np.array([])
    for c, ax in panels.items():
        bottom = not any(below in panels for below in range(c + cols, n, cols))
        left = c == min(k for k in panels if k // cols == c // cols)
        frequency_axis(ax, frequency_hz, log, labels=bottom)
        ax.set_xlim(f_lo, f_hi)
        ax.set_ylim(y_lo, y_hi)
        x = _outer_scale(ax.xaxis, bottom, "frequency [Hz]", f_lo, f_hi, x)
        y = _outer_scale(ax.yaxis, left, "|H| [dB]", y_lo, y_hi, y)
    return x, y


def _outer_scale(axis, outer: bool, label: str, lo: float, hi: float,
                 ticks: np.ndarray) -> np.ndarray:
    """A small-multiples panel's ``axis``: labelled and ticked within ``[lo, hi]`` if
    ``outer`` (its tick values returned), else no tick objects (``ticks`` returned)."""
    if not outer:
        no_ticks(axis)
        return ticks
    axis.set_label_text(label, fontsize=7)
    axis.set_tick_params(labelsize=7)
    return pin_ticks(axis, lo, hi)


def plot_stabilization(arrays: dict[str, np.ndarray], document: dict[str, Any],
                       path: Path) -> Path:
    """One panel per test: poles by order (stable, not stable), the selected modes, and the
    sum of the FRF magnitudes behind them.

    Parameters
    ----------
    arrays : dict
        ``stabilization.order``, ``.frequency_hz`` [Hz], ``.stable``, ``.test`` and the FRFs.
    document : dict
        The results document (its ``frfs`` and ``modes``).
    path : Path
        The PNG file written.

    Returns
    -------
    Path
    """
    info = {str(f.get("key")): f for f in document.get("frfs", [])}
    return per_test_panels(
        arrays, lambda ax, k, rows: _stabilization_panel(ax, arrays, document,
                                                         info.get(str(k), {}), k, rows),
        "stabilization diagrams", path, right_in=2.75)


def per_test_panels(arrays: dict[str, np.ndarray], panel: Callable[[Any, int, np.ndarray], None],
                    title: str, path: Path, right_in: float) -> Path:
    """A stabilization figure of one panel per test (``stabilization.test``; one test when
    absent), stacked on a shared frequency axis; ``panel(ax, test, rows)`` draws a test's
    poles (``rows``: its rows of the ``stabilization.*`` arrays); ``right_in`` [in] is the
    right margin, for the legend."""
    tests = arrays.get("stabilization.test",
                       np.zeros(len(arrays["stabilization.order"]))).astype(int)
    keys = sorted(set(tests.tolist()))
    fig = Figure(figsize=(11, 3.3 * len(keys) + 0.4))
    fig.subplots_adjust(**fixed_margins(fig, 0.65, right_in, 0.75, 0.5, hspace=0.28))
    axes = fig.subplots(len(keys), 1, squeeze=False, sharex=True)[:, 0]
    for ax, k in zip(axes, keys):
        panel(ax, k, tests == k)
    for ax in axes:      # (the x axis is shared: its ticks pinned once)
        pin_ticks(ax.yaxis, *ax.get_ylim())
    pin_ticks(axes[-1].xaxis, *axes[-1].get_xlim())
    axes[-1].set_xlabel("frequency [Hz]")
    fig.suptitle(title)
    return save(fig, path)


def _stabilization_panel(ax, arrays, document, info, k, rows) -> None:
    order = arrays["stabilization.order"][rows]
    freq = arrays["stabilization.frequency_hz"][rows]
    stable = arrays["stabilization.stable"][rows].astype(bool)
    back = ax.twinx()
    if f"frf.{k}.H" in arrays:
        f = arrays[f"frf.{k}.frequency_hz"]
        total = np.abs(arrays[f"frf.{k}.H"]).sum(axis=(0, 1))
        back.fill_between(f, db(total), db(total).min(), color="0.85", zorder=0)
        back.plot(f, db(total), color="0.55", lw=0.8)
        back.set_ylabel("sum of |H| [dB]", color="0.45")
        pin_ticks(back.yaxis, *back.get_ylim())
    ax.set_zorder(back.get_zorder() + 1)
    ax.patch.set_visible(False)
    log = str(info.get("log", ""))
    selected = [(i, m["frequency_hz"]) for i, m in enumerate(document.get("modes", []), start=1)
                if m.get("frequency_hz") is not None and (not log or log in m.get("tests", [log]))]
    near = np.zeros(freq.shape, bool)
    for _, f_mode in selected:
        near |= np.abs(freq / f_mode - 1) < SELECTED_SPREAD
    chosen = stable & near
    ax.plot(freq[~stable], order[~stable], "x", color="0.55", ms=3, mew=0.7, label="not stable")
    ax.plot(freq[stable & ~near], order[stable & ~near], "o", color="C0", ms=3.5, mfc="none",
            mew=0.9, label="stable")
    ax.plot(freq[chosen], order[chosen], "o", color="C3", ms=3.5, mew=0.0,
            label="stable, of a selected mode")
    top = ax.get_xaxis_transform()
    for i, f_mode in selected:
        ax.axvline(f_mode, color="C3", lw=0.8, ls="--", zorder=1)
        ax.text(f_mode, 1.01, f"{i}", transform=top, color="C3", fontsize=8,
                ha="center", va="bottom", clip_on=False)
    ax.plot([], [], color="C3", ls="--", label="selected mode (number above)")
    ax.set_ylabel("model order")
    ax.set_title(frf_title(info) if info else f"test {k}", fontsize=10, pad=14, y=TITLE_Y)
    ax.legend(loc="upper left", bbox_to_anchor=(1.07, 1.0), fontsize=8, borderaxespad=0)


def plot_margins(margins: list[dict], band_hz: tuple[float, float], required_ratio: float,
                 path: Path, which: str = "updated") -> Path:
    """Each model mode's separation from the operating band [%] over its frequency.

    Parameters
    ----------
    margins : list of dict
        The document's margins (``frequency_hz``, ``margin_ratio``, ``side``, ``clear``),
        one per mode.
    band_hz : (float, float)
        The operating band [Hz] (equal ends: one frequency).
    required_ratio : float
        The clearance required on either side, as a fraction of the operating frequency.
    path : Path
        The PNG file written.
    which : str
        Which model the margins are of ("updated" or "nominal"), for the title.

    Returns
    -------
    Path
    """
    lo, hi = band_hz
    fig = Figure(figsize=(9, 3.8))
    fig.subplots_adjust(**fixed_margins(fig, 0.95, 0.15, 0.35, 0.5))
    ax = fig.subplots()
    r = 100 * required_ratio
    ax.axhspan(-r, r, color="C3", alpha=0.12, label=f"required clearance ±{r:g} %")
    ax.axvspan(lo, hi if hi > lo else lo * 1.003, color="C3", alpha=0.6,
               label=f"operating {lo:.2f} Hz" if lo == hi else f"operating {lo:.2f}-{hi:.2f} Hz")
    ax.axhline(0, color="0.3", lw=0.6)
    for k, m in enumerate(margins, start=1):
        f, ratio = m.get("frequency_hz"), m.get("margin_ratio")
        if f is None or ratio is None:
            continue
        signed = 100 * ratio * (-1 if m.get("side") == "below" else 1)
        color = "C2" if m.get("clear") else "C3"
        ax.plot([f, f], [0, signed], color=color, lw=2.5)
        ax.plot(f, signed, "o", color=color)
        ax.annotate(f"mode {m.get('mode', k)}\n{f:.2f} Hz\n{signed:+.1f} %", (f, signed),
                    xytext=(0, 6 if signed >= 0 else -30), textcoords="offset points",
                    ha="center", fontsize=7)
    signed = [100 * m["margin_ratio"] * (-1 if m.get("side") == "below" else 1)
              for m in margins if m.get("margin_ratio") is not None]
    low, high = min([-r, *signed]), max([r, *signed])
    pad = 0.3 * (high - low)
    ax.set_ylim(low - pad, high + pad)
    ax.set_xlabel("natural frequency |λ|/2π [Hz]")
    ax.set_ylabel("separation from the operating\nfrequency [% of it]")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(f"resonance margins of the {which} model (green: clear, red: too close)",
                 y=TITLE_Y)
    return save(fig, path)


def plot_coverage(parameters: dict[str, dict], true: dict[str, float], path: Path) -> Path | None:
    """``(updated - true) / std`` per parameter against +-2 (only parameters the truth sets
    and the update determines).

    Parameters
    ----------
    parameters : dict
        The update's parameters: name -> ``{"value", "std"}`` (SI units).
    true : dict
        The rig's true values by parameter name (SI units).
    path : Path
        The PNG file written.

    Returns
    -------
    Path or None
        None (nothing drawn) if no parameter has both a truth and a std.
    """
    rows = [(n, (p["value"] - true[n]) / p["std"]) for n, p in parameters.items()
            if n in true and p.get("std") and p.get("value") is not None]
    if not rows:
        return None
    fig = Figure(figsize=(8, 2.8))
    fig.subplots_adjust(**fixed_margins(fig, 0.75, 0.15, 0.35, 0.45))
    ax = fig.subplots()
    names, z = zip(*rows)
    ax.axhspan(-2, 2, color="C2", alpha=0.15, label="within 2 std")
    ax.bar(range(len(z)), z, color=["C0" if abs(v) <= 2 else "C3" for v in z])
    ax.set_xticks(range(len(z)), [n.replace("support.", "") for n in names], fontsize=7)
    ax.set_ylabel("(updated - true) / std")
    ax.legend(fontsize=7)
    ax.set_title(f"coverage against the rig's truth: {sum(abs(v) <= 2 for v in z)} of {len(z)} "
                 "within 2 std", y=TITLE_Y)
    return save(fig, path)
