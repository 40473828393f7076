"""Mode frequencies against the main varied parameters, with the operating band shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hopperid.design.problem import design_space, mode_set
from hopperid.design.propose import Design
from hopperid.design.response import free_vibration
from hopperid.model import Model, set_parameters
from hopperid.model.criterion import SETTLE_FRACTION

#: Parameters drawn (the most influential on the frequencies) and points per sweep.
MAX_PANELS = 6
SWEEP_POINTS = 41


def main_parameters(d: Design, count: int = MAX_PANELS, share: float = 0.05) -> list[int]:
    """Indices of the varied parameters that move the frequencies most (sum |df/dln v|),
    at most ``count``, each at least ``share`` of the strongest."""
    weight = np.abs(d.sensitivity.frequency_hz).sum(axis=0)
    order = [j for j in np.argsort(weight)[::-1][:count] if weight[j] >= share * weight.max()]
    return sorted(int(j) for j in order)


def sweep(d: Design, model: Model, j: int, points: int = SWEEP_POINTS
          ) -> tuple[np.ndarray, np.ndarray]:
    """Values of parameter ``j`` across its bounds (others at the proposal) [SI] and the
    sorted natural frequencies there [Hz], shape (points,), (points, n_modes)."""
    space = design_space(model, d.names, dict(zip(d.names, zip(d.lower, d.upper))))
    grid = np.geomspace(d.lower[j], d.upper[j], points)
    values = np.repeat(d.proposal[None, :], points, axis=0)
    values[:, j] = grid
    return grid, mode_set(*space.matrices(values)).frequency_hz


def _panel(ax, d: Design, model: Model, j: int) -> None:
    c = d.criteria
    grid, freq = sweep(d, model, j)
    ratio = grid / d.initial[j]
    ax.axhspan(c.below_hz, c.above_hz, color="tab:orange", alpha=0.25, lw=0,
               label=f"clearance {100 * c.clearance:g} %")
    ax.axhspan(c.band_hz[0], max(c.band_hz[1], c.band_hz[0] * 1.002), color="tab:red",
               alpha=0.45, lw=0, label="operating band")
    for k in range(freq.shape[1]):
        ax.plot(ratio, freq[:, k], color="tab:blue", lw=1.2)
    ax.axvline(1.0, color="0.4", ls="--", lw=1, label="model")
    ax.axvline(d.proposal[j] / d.initial[j], color="k", lw=1.2, label="proposal")
    ax.set_xscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    ticks = [t for t in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0)
             if ratio[0] * 0.999 <= t <= ratio[-1] * 1.001]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(f"{d.names[j]} / model value")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_ylim(0, 1.1 * freq.max())
    ax.grid(True, which="both", alpha=0.3)


def decay_cases(d: Design) -> list[tuple[str, Model]]:
    """The proposal at its lightest and heaviest operating condition (the grid's first and
    last points), or at the model's own when designed for one condition."""
    if d.operating is None:
        return [("proposal", d.model)]
    grid = d.operating.grid.conditions
    label = lambda c: ", ".join(f"{n} = {v:g}" for n, v in c)   # noqa: E731
    return [(label(c), set_parameters(d.model, dict(c))) for c in (grid[0], grid[-1])]


def _decay_panel(ax, d: Design, title: str, model: Model) -> None:
    settle = d.criteria.settle_s
    fv = free_vibration(model, max(2.0, 2 * settle) if settle else 2.0)
    if fv is None:
        ax.set_visible(False)
        return
    peaks = np.max(np.abs(fv.response), axis=1)
    for k, c in enumerate(fv.coordinates):
        peak = peaks[k]
        if peak > 1e-9 * peaks.max():     # coordinates the magnet does not move are left out
            ax.plot(fv.time_s, fv.response[k] / peak, lw=0.9, label=c)
    ax.axhspan(-SETTLE_FRACTION, SETTLE_FRACTION, color="tab:green", alpha=0.25, lw=0,
               label="5 %")
    if settle:
        ax.axvline(settle, color="k", ls="--", lw=1, label=f"settle {settle:g} s")
    ax.set_xlabel("time after a 1 N s impulse of the magnet [s]")
    ax.set_ylabel("response / its peak")
    ax.set_title(f"free vibration, {title}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=6, ncol=2)


def plot_design(d: Design, model: Model, path: str | Path) -> Path:
    """Save the mode frequencies against the main varied parameters and the free vibration
    of the proposal after an impulse of the magnet at its lightest and heaviest operating
    condition (the paper's Figs. 5-7), as a PNG.

    Parameters
    ----------
    d : Design
    model : Model
        The model the design started from.
    path : str or Path
        Image file to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = main_parameters(d)
    cases = decay_cases(d)
    cols = max(min(3, len(panels)), len(cases))
    rows = -(-len(panels) // cols) + 1
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, j in zip(axes.flat, panels):
        _panel(ax, d, model, j)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    for ax, (title, case) in zip(axes[-1], cases):
        ax.set_visible(True)
        _decay_panel(ax, d, title, case)
    axes.flat[0].legend(loc="upper left", fontsize=7)
    lo, hi = d.criteria.band_hz
    verdict = "feasible" if d.feasible else "NOT feasible"
    fig.suptitle(f"Mode frequencies across the bounds (others at the proposal); operating "
                 f"{lo:g}-{hi:g} Hz, {verdict}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
