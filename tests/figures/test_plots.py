"""The report's figures on a small synthetic FRF: chosen channels, no-response channels,
coherent phase, log-frequency axis (matplotlib Agg)."""

import numpy as np

from hopperid.figures import plots as figures


def _arrays():
    f = np.linspace(2.0, 45.0, 400)
    w, wr = 2 * np.pi * f, 2 * np.pi * np.array([6.0, 20.0])
    modal = 1.0 / (wr[:, None] ** 2 - w ** 2 + 0.1j * wr[:, None] * w)      # (2, f)
    gains = np.array([[1.0, 0.2], [0.05, 0.01], [0.0, 0.0], [0.3, 1.0]])  # channel 2: none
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
