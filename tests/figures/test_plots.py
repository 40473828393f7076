"""The report's figures on a small synthetic FRF: chosen channels, no-response channels,
coherent phase, log-frequency axis (matplotlib Agg)."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from hopperid.figures import plots as figures


GAINS = np.array([[1.0, 0.2], [0.05, 0.01], [0.0, 0.0], [0.3, 1.0]])  # channel 2: none


def _arrays(gains=GAINS):
    f = np.linspace(2.0, 45.0, 400)
    w, wr = 2 * np.pi * f, 2 * np.pi * np.array([6.0, 20.0])
    modal = 1.0 / (wr[:, None] ** 2 - w ** 2 + 0.1j * wr[:, None] * w)      # (2, f)
    h = -(w ** 2) * (gains @ modal)[:, None, :]
    rng = np.random.default_rng(0)
    noisy = h + 1e-3 * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    coherence = np.where(np.abs(h[:, 0]) > 1e-2, 0.99, 0.2)
    return {"frf.0.frequency_hz": f, "frf.0.H": noisy, "frf.0.coherence": coherence,
            "frf.0.model_updated": h}


INFO = {"key": "0", "log": "/x/chirp.mcap", "channels": ["a.x", "a.y", "b.y", "b.z"],
        "inputs": ["magnet"], "excitation": "chirp", "estimator": "whole-record"}


def test_channels_without_modelled_response_are_left_out_and_the_driving_point_leads():
    arrays = _arrays()
    assert list(figures.modelled(arrays, "0")) == [True, True, False, True]
    chosen = figures.featured_channels(arrays, "0", driving=[1])
    assert chosen[0] == 1 and 2 not in chosen and set(chosen) == {0, 1, 3}


def test_phase_is_drawn_only_where_coherent():
    h = np.exp(1j * np.linspace(0, 6 * np.pi, 50))
    mask = np.arange(50) < 25
    phase = figures._phase(h, mask)
    assert np.all(np.isnan(phase[25:])) and np.isfinite(phase[:25]).sum() >= 20
    assert np.nanmax(np.abs(np.diff(phase))) < 180     # broken at the wraps, no vertical lines


def test_figures_render_titled_by_test(tmp_path):
    arrays = _arrays()
    assert figures.frf_title(INFO).startswith("chirp test (chirp.mcap")
    for log in (False, True):
        out = figures.plot_frf(arrays, "0", INFO, tmp_path / f"f{log}.png", driving=[0],
                               log_frequency=log)
        grid = figures.plot_frf_grid(arrays, "0", INFO, tmp_path / f"g{log}.png",
                                     log_frequency=log)
        for path in (out, grid):
            assert path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 10_000


@pytest.fixture
def drawn(monkeypatch):
    """The figures the plot functions would save, drawn (their tick labels set)."""
    figs = []

    def keep(fig, path):
        FigureCanvasAgg(fig).draw()
        figs.append(fig)
        return path

    monkeypatch.setattr(figures, "save", keep)
    return figs


def _labels(ax, which):
    ticks = ax.get_xticklabels() if which == "x" else ax.get_yticklabels()
    return [t.get_text() for t in ticks if t.get_text()]


def _ticks(ax, which):
    axis = ax.xaxis if which == "x" else ax.yaxis
    return len(axis.get_majorticklocs()) + len(axis.get_minorticklocs())


@pytest.mark.parametrize("log", [False, True])
def test_small_multiples_tick_only_the_outer_panels_on_one_scale(drawn, tmp_path, log):
    # 8 channels on 6 columns, channel 2 with no modelled response: the lowest panel of
    # columns 0-1 is in row 2, of 3-5 in row 1; column 2 has none (nothing to scale)
    arrays = _arrays(np.vstack([GAINS, GAINS[[0, 3, 1, 3]]]))
    info = {**INFO, "channels": [f"c{k}" for k in range(8)]}
    figures.plot_frf_grid(arrays, "0", info, tmp_path / "g.png", log_frequency=log)
    fig = drawn[0]
    drawn_channels = [0, 1, 3, 4, 5, 6, 7]
    axes = dict(zip(drawn_channels, fig.axes, strict=True))
    assert [ax.get_title() for ax in axes.values()] == [f"c{k}" for k in drawn_channels]
    for c, ax in axes.items():
        bottom, left = c >= 3, c in (0, 6)
        assert (_ticks(ax, "x") > 0) == bottom and (_ticks(ax, "y") > 0) == left
        assert bool(_labels(ax, "x")) == bottom and bool(_labels(ax, "y")) == left
        assert (ax.get_xlabel() != "") == bottom and (ax.get_ylabel() != "") == left
        assert ax.get_xlim() == axes[0].get_xlim() and ax.get_ylim() == axes[0].get_ylim()
        # measured and model curves over the 2 grid lines
        assert len(ax.lines) == 4 and not ax.texts
    # the inner panels' grid: plain lines at the outer panels' tick values
    (lo, hi), (y_lo, y_hi) = axes[0].get_xlim(), axes[0].get_ylim()
    np.testing.assert_allclose(axes[1].lines[0].get_xdata()[::3],
                               [t for t in axes[7].get_xticks() if lo <= t <= hi])
    np.testing.assert_allclose(axes[4].lines[1].get_ydata()[::3],
                               [t for t in axes[0].get_yticks() if y_lo <= t <= y_hi])
    # the channel with no modelled response: named over an empty frame, with the note
    texts = [t.get_text() for t in fig.texts]
    assert "c2" in texts and figures.NO_RESPONSE_NOTE in texts
    (frame,) = fig.artists
    cell = fig.axes[1].get_position()          # c1, the panel left of c2, same row
    assert frame.get_y() == pytest.approx(cell.y0)
    assert frame.get_height() == pytest.approx(cell.height)
    assert frame.get_x() > cell.x1 and frame.get_width() == pytest.approx(cell.width)


def test_featured_columns_tick_the_frequency_once_and_keep_every_curve(drawn, tmp_path):
    figures.plot_frf(_arrays(), "0", INFO, tmp_path / "f.png", driving=[0])
    axes = drawn[0].axes
    assert len(axes) == 9                       # 3 featured channels (one has no response)
    for col in range(3):
        mag, ph, co = axes[3 * col: 3 * col + 3]
        assert _ticks(mag, "x") == _ticks(ph, "x") == 0 and _labels(co, "x")
        assert mag.get_xlim() == ph.get_xlim() == co.get_xlim()
        assert 3 <= len(_labels(mag, "y")) <= 7
        # phase and coherence: one scale in every column, labelled in the first one
        if col == 0:
            assert _labels(ph, "y") == ["−180", "0", "180"] and list(co.get_yticks()) == [0, 0.5, 1]
        else:
            assert _ticks(ph, "y") == _ticks(co, "y") == 0
        assert ph.get_ylim() == axes[1].get_ylim() and co.get_ylim() == axes[2].get_ylim()
        np.testing.assert_allclose(co.lines[-1].get_ydata()[::3], [0, 0.5, 1])  # its grid
        # measured and updated model in magnitude and phase, the coherence and its threshold,
        # each over its 2 grid lines
        assert [len(ax.lines) for ax in (mag, ph, co)] == [4, 4, 4]
    legend = axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["measured", "updated model"]
    assert all(ax.get_legend() is None for ax in axes[1:])
