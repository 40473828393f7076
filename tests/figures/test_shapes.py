"""The mode views: the orthographic projection against matplotlib's own 3D projection and
a hand computation, and the views drawn on plain 2D axes (matplotlib Agg)."""

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import proj3d

from hopperid.figures import shapes
from hopperid.figures.plots import save
from hopperid.model import assemble, modal_analysis, read_model

MODEL = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"
POINTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.3, -0.7, 0.2],
                   [-0.5, 0.4, 0.9]], float)


@pytest.mark.parametrize("elev, azim", [(22, -58), (0, 0), (60, 135), (-30, 10)])
def test_projection_is_matplotlibs_orthographic_3d_view_up_to_scale_and_offset(elev, azim):
    fig = Figure()
    ax = fig.add_subplot(projection="3d", proj_type="ortho")
    for setter in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        setter(-1, 1)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    x, y, _ = proj3d.proj_transform(*POINTS.T, ax.get_proj())
    ours = shapes.project(POINTS, elev, azim)
    # matplotlib's screen = s * ours + offset (one scale for both axes: equal aspect)
    design = np.column_stack([ours.ravel(), np.tile([1, 0], len(POINTS)),
                              np.tile([0, 1], len(POINTS))])
    theirs = np.column_stack([x, y]).ravel()
    fit, *_ = np.linalg.lstsq(design, theirs, rcond=None)
    assert fit[0] > 0
    np.testing.assert_allclose(design @ fit, theirs, atol=1e-12)


def test_projection_by_hand():
    # camera on -y (azim -90), level: x to the right, z up, y into the screen
    np.testing.assert_allclose(shapes.project(np.eye(3), 0, -90), [[1, 0], [0, 0], [0, 1]],
                               atol=1e-15)
    # from above (elev 90, azim -90): x right, y up
    np.testing.assert_allclose(shapes.project(np.eye(3), 90, -90), [[1, 0], [0, 1], [0, 0]],
                               atol=1e-15)
    # lengths along the screen are kept, the depth is dropped
    e, a = np.radians(22), np.radians(-58)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    np.testing.assert_allclose(shapes.project(5 * eye[None], 22, -58), [[0, 0]], atol=1e-14)
    v = np.cross(eye, [0.3, 0.1, 0.7])
    assert np.linalg.norm(shapes.project(v[None], 22, -58)) == pytest.approx(np.linalg.norm(v))


@pytest.fixture(scope="module")
def rig():
    model = read_model(MODEL)
    return model, shapes.wireframe(model), modal_analysis(assemble(model))


def _view(rig, shape, corner=(0.0, 0.0)):
    model, frame, _ = rig
    ax = Figure().add_subplot()
    shapes._draw(ax, model, frame, shape, "a view", "C2", np.array(corner))
    return ax


def test_a_mode_view_is_the_rig_at_rest_and_moved_on_a_plain_axes_with_no_ticks(rig):
    model, frame, modes = rig
    ax = _view(rig, modes.shapes[:, 0])
    grey = [line for line in ax.lines if line.get_color() == "0.72"]
    moved = [line for line in ax.lines if line.get_color() == "C2"]
    assert len(grey) == len(moved) == 3          # box, rod, supports; at rest and moved
    assert "a view" in {t.get_text() for t in ax.texts}
    lo, size = shapes.view_cell(frame)
    edges = np.array(shapes._EDGES)
    np.testing.assert_allclose(grey[0].get_xydata(), shapes.project(np.stack(
        [frame.points[edges[:, 0]], frame.points[edges[:, 1]], np.full((12, 3), np.nan)],
        axis=1).reshape(-1, 3), 22, -58) - lo)           # the cell's corner at (0, 0)
    shift = np.concatenate([np.linalg.norm(m.get_xydata() - g.get_xydata(), axis=1)
                            for g, m in zip(grey, moved)])
    # the moved rig is the shape scaled to PEAK_M at most (a projection shortens; the
    # scale is linearized at a small probe: 1 % allowed)
    assert 0.2 * shapes.PEAK_M < np.nanmax(shift) <= 1.01 * shapes.PEAK_M
    # every drawn point inside the view's cell, at any place
    other = _view(rig, modes.shapes[:, 3], corner=(3.0, -2.0))
    for view, corner in ((ax, (0, 0)), (other, (3.0, -2.0))):
        xy = np.vstack([line.get_xydata() for line in view.lines])
        xy = xy[np.isfinite(xy[:, 0])] - corner
        assert np.all(xy >= -1e-12) and np.all(xy <= size + 1e-12)
    assert {t.get_text() for t in ax.texts} == {"x", "y", "z", "a view"}      # the triad


def test_the_views_cells_tile_one_axes_with_one_scale(rig):
    _, frame, _ = rig
    ax = Figure().add_subplot()
    corners = shapes._layout(ax, frame, 3, 4)
    _, size = shapes.view_cell(frame)
    assert corners.shape == (3, 4, 2) and not ax.axison and ax.get_aspect() == 1.0
    np.testing.assert_allclose(np.diff(corners[0, :, 0]), size[0] * 1.04)
    np.testing.assert_allclose(np.diff(corners[:, 0, 1]), -size[1] * 1.12)
    for k, limits in enumerate((ax.get_xlim(), ax.get_ylim())):
        assert limits[0] <= corners[..., k].min() and limits[1] >= corners[..., k].max() + size[k]


def test_an_unmeasured_view_says_so_over_the_rig_at_rest(rig):
    ax = _view(rig, None)
    assert "not measured" in {t.get_text() for t in ax.texts}
    assert not [line for line in ax.lines if line.get_color() == "C2"]


def test_plot_shapes_writes_the_figure_of_paired_and_unmeasured_modes(rig, tmp_path,
                                                                      monkeypatch):
    model, _, modes = rig
    shape = [dict(zip(modes.coordinates, modes.shapes[:, k].tolist())) for k in range(2)]
    doc = {"model_modes": {"after": [{"frequency_hz": 6.0, "shape": shape[0]},
                                     {"frequency_hz": 10.0, "shape": shape[1]}]},
           "modes": [{"frequency_hz": 6.1, "updated_model_mode": 1, "mac": 0.99,
                      "shape": shape[0]},
                     {"frequency_hz": 10.2, "updated_model_mode": 2}]}
    figs = []
    monkeypatch.setattr(shapes, "save", lambda fig, path: figs.append(fig) or path)
    shapes.plot_shapes(doc, model, tmp_path / "m.png")
    (ax,) = figs[0].axes                        # one plain axes holds every view
    texts = [t.get_text() for t in ax.texts]
    assert "mode 1: updated model mode 1, 6.00 Hz" in texts and "not measured" in texts
    assert "measured 6.10 Hz, MAC 0.990" in texts and "measured 10.20 Hz" in texts
    assert [texts.count(axis) for axis in "xyz"] == [1, 1, 1]     # named in a row's first view
    assert sum(line.get_color() == "0.72" for line in ax.lines) == 4 * 3   # 4 views at rest
    assert sum(line.get_color() in ("C0", "C2") for line in ax.lines) == 3 * 3
    path = save(figs[0], tmp_path / "m.png")
    assert path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 10_000
