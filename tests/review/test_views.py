"""What the review's views hold: the mode views seen alike, legends clear of the data, the
FRF phase, a coherence of 1 inside its box (synthetic review from the paper's model)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import rerun.blueprint as rrb

from hopperid.review import write_review
from hopperid.review.blueprint import review_blueprint, tab_names
from hopperid.review import frfs
from hopperid.review.frfs import COLOURS, LABELS, coherence_plot, largest_cells, largest_plot
from hopperid.review.geometry import GHOST_ROOT
from hopperid.review.modal import stabilization_plot
from hopperid.review.paths import largest_path, mode_path
from tests.review.readback import column, read_entities
from tests.review.synthetic import review
from tests.review.test_write import curves_of, inside, rgba


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    inputs = review(seed=1)
    path = write_review(inputs, tmp_path_factory.mktemp("views") / "review.rrd")
    return inputs, read_entities(path)


def _vec(batch) -> list[float]:
    return [float(v) for v in batch.as_arrow_array().to_pylist()[0]]


def test_each_shape_set_of_a_mode_has_its_own_view_with_the_same_camera(written):
    """A perspective view of two rigs side by side sees them from two directions (a box at
    rest looks sheared): each set is drawn in the rig's place and shown in its own view,
    the views side by side with one eye, so that equal geometry looks equal."""
    inputs, ents = written
    modes = review_blueprint(inputs).root_container.contents[tab_names(inputs).index("Modes")]
    for k in range(inputs.shapes[0].frequency_hz.size):
        tab = modes.contents[k]
        assert isinstance(tab, rrb.Horizontal)
        sets = [s for s in inputs.shapes if k < s.frequency_hz.size]
        assert [v.origin for v in tab.contents] == [mode_path(k, s.label) for s in sets]
        eyes = [v.properties["EyeControls3D"] for v in tab.contents]
        assert all(isinstance(v, rrb.Spatial3DView) for v in tab.contents)
        assert all(f"/{GHOST_ROOT}/**" in str(v.contents) for v in tab.contents)   # each over the rig at rest
        for e in eyes[1:]:
            assert _vec(e.position) == _vec(eyes[0].position)
            assert _vec(e.look_target) == _vec(eyes[0].look_target)
    assert len(modes.contents[0].contents) == 2 == len(inputs.shapes)
    # drawn in one place: no set and no ghost is moved aside
    shifted = [p for p, rows in ents.items() if p.startswith("modes/") and p.count("/") <= 2
               and any(t is not None and np.any(t) for t in column(rows, "Transform3D:translation"))]
    assert shifted == []


def legend_marks(ents: dict, path: str, names: list[str]) -> np.ndarray:
    """Scene points of the legend: its labels and its swatch lines (frame strips of width 2.5)."""
    frame = ents[f"{path}/frame"]
    texts, points = column(frame, "Points2D:labels")[0], column(frame, "Points2D:positions")[0]
    marks = [p for t, p in zip(texts, points) if t in names]
    assert len(marks) >= len(names), f"legend names {names} not all in {path}"
    strips = column(frame, "LineStrips2D:strips")[0]
    radii = column(frame, "LineStrips2D:radii")[0]
    marks += [p for s, r in zip(strips, radii) if r == pytest.approx(-1.25) for p in s]
    return np.array(marks)


def outside(points: np.ndarray, plot) -> np.ndarray:
    """Whether each scene point lies outside ``plot``'s box."""
    return np.array([not inside(np.asarray(p, float)[None], plot) for p in points])


def test_frf_legend_is_outside_every_box(written):
    inputs, ents = written
    frf = inputs.frfs[0]
    names = [LABELS[n] for n in ("measured", "model_initial", "model_updated")] + ["coherence"]
    marks = legend_marks(ents, largest_path(frf.inputs), names)
    for cell, (o, i) in enumerate(largest_cells(frf)):
        magnitude = largest_plot(frf, o, i, cell)
        for plot in (magnitude, frfs.phase_plot(frf, magnitude), coherence_plot(frf, magnitude)):
            assert outside(marks, plot).all(), "the legend lies over a plot's data"


def test_stabilization_legend_is_outside_the_poles_box(written):
    inputs, ents = written
    marks = legend_marks(ents, "stabilization", ["stable pole", "unstable pole", "selected mode"])
    plot = stabilization_plot(inputs.stabilization)
    assert outside(marks, plot).all(), "the legend lies over the poles"


def test_frf_phase_is_drawn_in_degrees_for_every_curve(written):
    inputs, ents = written
    frf = inputs.frfs[0]
    drawn = curves_of(ents, largest_path(frf.inputs))
    for cell, (o, i) in enumerate(largest_cells(frf)):
        plot = frfs.phase_plot(frf, largest_plot(frf, o, i, cell))
        assert plot.y_range == (-180.0, 180.0) and plot.y_label == "phase [deg]"
        for name, h in (("measured", frf.measured), ("model_updated", frf.model_updated)):
            runs = [p for p, c in drawn if c == rgba(COLOURS[name]) and inside(p, plot)]
            assert runs, f"no {name} phase drawn for {frf.outputs[o]}"
            f, deg = plot.data(np.vstack(runs))
            want = np.angle(np.interp(f, frf.frequency_hz, h[o, i].real)
                            + 1j * np.interp(f, frf.frequency_hz, h[o, i].imag), deg=True)
            # the same angle (degrees), whichever side of a wrap
            np.testing.assert_allclose(np.exp(1j * np.radians(deg)), np.exp(1j * np.radians(want)), atol=0.02)
            for run in runs:   # no line crosses the plot at a wrap
                assert np.all(np.abs(np.diff(plot.data(run)[1])) < 180.0)


def test_a_coherence_of_one_is_drawn_inside_the_box(tmp_path):
    base = review(seed=1)
    frf = dataclasses.replace(base.frfs[0], coherence=np.ones_like(base.frfs[0].coherence))
    inputs = dataclasses.replace(base, frfs=(frf,), streams=(), update=None)
    ents = read_entities(write_review(inputs, tmp_path / "r.rrd"))
    o, i = largest_cells(frf)[0]
    plot = coherence_plot(frf, largest_plot(frf, o, i, 0))
    assert plot.y_range[0] == 0.0 and 1.0 < plot.y_range[1] <= 1.1
    coh = [p for p, c in curves_of(ents, largest_path(frf.inputs)) if c == rgba(COLOURS["coherence"]) and inside(p, plot)]
    top = plot.origin[1] - plot.height            # the box's upper edge (scene y points down)
    clear = np.vstack(coh)[:, 1] - top
    assert clear.min() > 0.02 * plot.height, "a coherence of 1 is drawn on the frame"
