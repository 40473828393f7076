"""The SSI stabilization figure of an output-only test: the harmonics marked apart from the
modes (matplotlib Agg), on a synthetic diagram whose poles and lines are known."""

import matplotlib.colors as mcolors
import numpy as np

from hopperid.figures import operational, plots

MODES_HZ = [6.0, 18.0]
LINES_HZ = [7.96, 15.92, 23.87]


def _inputs():
    orders = np.repeat(np.arange(10, 31, 2), 3)
    freq = np.tile([6.0, 18.0, 11.3], orders.size // 3)       # two stable modes, one stray pole
    stable = np.tile([True, True, False], orders.size // 3)
    f = np.linspace(0.0, 40.0, 801)
    level = np.zeros_like(f)
    for line in LINES_HZ:
        level[np.argmin(np.abs(f - line))] = 20.0
    arrays = {"stabilization.order": orders, "stabilization.frequency_hz": freq,
              "stabilization.stable": stable, "stabilization.test": np.zeros(orders.size, int),
              "spectrum.0.frequency_hz": f, "spectrum.0.level_db": level}
    doc = {"identify": {"output_only": True, "tests": [{"log": ["/x/running.mcap"]}]},
           "modes": [{"frequency_hz": m, "tests": ["/x/running.mcap"]} for m in MODES_HZ],
           "harmonics": [{"frequency_hz": h} for h in LINES_HZ]}
    return arrays, doc


def _vertical_lines(ax, colour):
    rgb = mcolors.to_rgb(colour)
    return sorted(line.get_xdata()[0] for line in ax.lines
                  if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1]
                  and mcolors.to_rgb(line.get_color()) == rgb)


def test_harmonics_are_marked_apart_from_the_modes(tmp_path, monkeypatch):
    drawn = {}
    monkeypatch.setattr(plots, "save", lambda fig, path: drawn.setdefault("fig", fig) and path)
    arrays, doc = _inputs()
    operational.plot_ssi_stabilization(arrays, doc, tmp_path / "ssi.png")
    ax = drawn["fig"].axes[0]
    assert _vertical_lines(ax, operational.HARMONIC_COLOUR) == LINES_HZ
    assert _vertical_lines(ax, "C3") == MODES_HZ
    texts = [t.get_text() for t in ax.texts]
    assert texts == ["1", "2", "h1", "h2", "h3"]
    labels = ax.get_legend_handles_labels()[1]
    assert "harmonic, not a mode (h above)" in labels and "stable, of a selected mode" in labels
    chosen = next(line for line in ax.lines if line.get_label() == "stable, of a selected mode")
    np.testing.assert_array_equal(np.unique(chosen.get_xdata()), MODES_HZ)   # the stray pole not


def test_the_figure_is_written(tmp_path):
    arrays, doc = _inputs()
    path = operational.plot_ssi_stabilization(arrays, doc, tmp_path / "ssi.png")
    assert path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 10_000
