"""The review recording read back equals its inputs (synthetic review from the paper's model)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import rerun as rr

from hopperid.errors import SignalError
from hopperid.review import FrfReview, ReviewInputs, StreamTrace, load_inputs, save_inputs, write_review
from hopperid.review.frfs import (COLOURS, SHOWN, coherence_plot, grid_cells, grid_plot, largest_cells,
                                  largest_plot, magnitude_db, no_response_note, responding, shown_outputs)
from hopperid.review.modal import SELECTED, stabilization_plot
from hopperid.review.paths import FRF_CURVES, grid_path, largest_path, log_path, mode_path, slug, stream_path
from hopperid.review.plot2d import envelope_index
from hopperid.review.signals import (AXIS_COLOURS, CLIP_COLOUR, GAP_COLOUR, dynamic_offset, strip_cells,
                                     strip_plot)
from hopperid.review.update import (CONVERGING_OUTPUTS, CONVERGING_PATH, converging_cells, converging_plot,
                                    cost_plot, ratio_plot)
from tests.review.readback import column, index, read_entities, tensor
from tests.review.synthetic import review


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    inputs = review(seed=1)
    path = write_review(inputs, tmp_path_factory.mktemp("review") / "sub" / "review.rrd")
    return inputs, read_entities(path)


def strip(ents: dict, inputs, k: int, c: int):
    """(the strip chart, scene points of channel ``c``) of stream ``k``: its curve is the
    strips of the channel's colour inside the plot's box."""
    traces = [t for t in inputs.streams if t.log == inputs.streams[k].log]
    trace = inputs.streams[k]
    cell = [n for n, (j, members) in enumerate(strip_cells(traces)) if traces[j] is trace and c in members][0]
    plot = strip_plot(traces, cell)
    colour = rgba(AXIS_COLOURS.get(trace.channels[c].rsplit(".", 1)[1], (0, 0, 0)))
    drawn = [p for p, col in curves_of(ents, log_path(trace.log)) if col == colour and inside(p, plot)]
    return plot, np.vstack(drawn)


def test_every_channel_is_its_min_max_envelope_in_its_strip_chart(written):
    inputs, ents = written
    assert {k for k in ents if k.startswith("signals/")} <= {"signals/test/frame", "signals/test/data",
                                                            "signals/test/marks", "signals/test/rig_imu_s1/events"}
    for k, trace in enumerate(inputs.streams):
        for c in range(len(trace.channels)):
            plot, pts = strip(ents, inputs, k, c)
            t, v = plot.data(pts)
            v = v + dynamic_offset(trace.values[c])
            at = np.searchsorted(trace.time_s, t - 1e-6 * np.ptp(trace.time_s))   # scene points are float32
            near = np.minimum(at, trace.time_s.size - 1)
            assert np.allclose(trace.time_s[near], t, atol=2e-5 * np.ptp(trace.time_s))   # every point is a sample
            np.testing.assert_allclose(v, trace.values[c, near], atol=2e-5 * np.ptp(trace.values[c]) + 1e-9)
            assert v.max() == pytest.approx(trace.values[c].max(), abs=1e-4 * np.ptp(trace.values[c]))
            assert v.min() == pytest.approx(trace.values[c].min(), abs=1e-4 * np.ptp(trace.values[c]))
    force = inputs.streams[1]
    assert strip(ents, inputs, 1, 0)[1].shape[0] <= 2 * 400 + 4 < force.time_s.size     # decimated


def test_envelope_keeps_every_bucket_extreme():
    rng = np.random.default_rng(0)
    x = np.sin(np.linspace(0, 400 * np.pi, 50_000)) * np.linspace(1, 2, 50_000) + 0.01 * rng.standard_normal(50_000)
    keep = envelope_index(x, 500)
    assert keep.size <= 1002 and np.all(np.diff(keep) > 0)
    for bucket in np.array_split(np.arange(x.size), 500)[::37]:   # linspace edges ~ array_split
        inside = keep[(keep >= bucket[0]) & (keep <= bucket[-1])]
        assert x[inside].max() >= x[bucket].max() - 1e-12 or x[inside].min() <= x[bucket].min() + 1e-12
    assert x[keep].max() == x.max() and x[keep].min() == x.min()
    np.testing.assert_array_equal(envelope_index(x[:900], 500), np.arange(900))


def test_gravity_is_removed_and_named_colours_differ(written):
    inputs, ents = written
    imu = inputs.streams[0]
    labels = column(ents[f"{log_path(imu.log)}/frame"], "Points2D:labels")[0]
    assert any(t.startswith("z - 9.8") and t.endswith(" (mean)") for t in labels)
    assert "x" in labels and "linear_acceleration [m/s^2]" in labels and not any(t.startswith("x -") for t in labels)
    plot, z = strip(ents, inputs, 0, 2)
    assert abs(np.mean(plot.data(z)[1])) < 0.05
    assert len({c for _, c in curves_of(ents, log_path(imu.log)) if inside(_, plot)}) == 3


def test_gaps_and_clipping_are_marked_where_they_are(written):
    inputs, ents = written
    imu = inputs.streams[0]
    traces = [t for t in inputs.streams if t.log == imu.log]
    plot = strip_plot(traces, 0)
    marks = np.array(column(ents[f"{log_path(imu.log)}/marks"], "Points2D:positions")[0])
    colours = np.array(column(ents[f"{log_path(imu.log)}/marks"], "Points2D:colors")[0])
    clipped = marks[colours == rgba(CLIP_COLOUR)]
    t, v = plot.data(clipped)
    assert len(t) == imu.clipped_index[0].size > 0
    np.testing.assert_allclose(t, imu.time_s[imu.clipped_index[0]], atol=1e-4)
    np.testing.assert_allclose(v, imu.values[0, imu.clipped_index[0]], atol=1e-4)
    gaps = marks[colours == rgba(GAP_COLOUR)]
    np.testing.assert_allclose(plot.data(gaps)[0], imu.time_s[imu.gap_index - 1], atol=1e-4)
    assert np.allclose(plot.data(gaps)[1], plot.y_range[1])        # on the top edge
    events = ents[f"{stream_path(imu.log, imu.topic)}/events"]
    assert index(events, "time") * 1e-9 == pytest.approx(imu.time_s[imu.gap_index - 1])
    assert "20 samples missing" in column(events, "TextLog:text")[0][0]
    force = inputs.streams[1]
    assert not any(k.startswith(stream_path(force.log, force.topic) + "/events") for k in ents)


def curves_of(ents: dict, path: str) -> list[tuple[np.ndarray, int]]:
    """(scene points, colour) of every strip of a plot's data entity."""
    strips = column(ents[f"{path}/data"], "LineStrips2D:strips")[0]
    colours = column(ents[f"{path}/data"], "LineStrips2D:colors")[0]
    return [(np.array(s), c) for s, c in zip(strips, colours)]


def rgba(colour: tuple[int, ...]) -> int:
    r, g, b = colour[:3]
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


def inside(points: np.ndarray, plot) -> bool:
    """Whether scene ``points`` lie in ``plot``'s box."""
    (x0, y0), (w, h) = plot.origin, (plot.width, plot.height)
    return bool(np.all((points[:, 0] >= x0 - 1e-9) & (points[:, 0] <= x0 + w + 1e-9)
                       & (points[:, 1] <= y0 + 1e-9) & (points[:, 1] >= y0 - h - 1e-9)))


def assert_curves(frf, o: int, drawn: list, plot) -> None:
    """Every curve of output ``o`` in ``plot`` is its dB over Hz (none where the model has no
    response, nothing below the axis)."""
    for name, h in zip(FRF_CURVES, (frf.measured, frf.model_initial, frf.model_updated)):
        found = [p for p, c in drawn if c == rgba(COLOURS[name]) and inside(p, plot)]
        if name != "measured" and not responding(frf, h)[o, 0]:
            assert not found      # no model curve where the model has no response
            continue
        f, db = plot.data(np.vstack(found))
        want = magnitude_db(h[o, 0])
        np.testing.assert_allclose(db, np.minimum(np.interp(f, frf.frequency_hz, want), plot.y_range[1]),
                                   atol=1e-3)   # dB over Hz; nothing drawn below the axis
        shown = frf.frequency_hz[want >= plot.y_range[0]]
        tol = 1e-5 * np.ptp(frf.frequency_hz)      # scene points are float32
        assert f.min() == pytest.approx(shown.min(), abs=tol) and f.max() == pytest.approx(shown.max(), abs=tol)


def titles_of(ents: dict, path: str) -> list[str]:
    """Every text of a plot scene's frame entity."""
    return column(ents[f"{path}/frame"], "Points2D:labels")[0]


def apart(boxes: list) -> bool:
    """Whether no two plot boxes overlap (with room for their ticks and titles)."""
    return all(abs(a.origin[0] - b.origin[0]) >= 1.2 * a.width or abs(a.origin[1] - b.origin[1]) >= 1.5 * a.height
               for k, a in enumerate(boxes) for b in boxes[:k])


def test_largest_responses_are_line_plots_in_one_scene_with_every_curve(written):
    inputs, ents = written
    frf = inputs.frfs[0]
    assert not [k for k in ents if k.startswith("frf/") and k.count("/") > 2]     # one scene: frame and data
    peaks = magnitude_db(frf.measured).max(axis=(1, 2))
    largest = np.argsort(-peaks)[:SHOWN]
    assert shown_outputs(frf) == list(largest) and SHOWN < len(frf.outputs)
    assert largest_cells(frf) == [(o, 0) for o in largest]
    path, titles = largest_path(frf.inputs), titles_of(ents, largest_path(frf.inputs))
    drawn = curves_of(ents, path)
    boxes = []
    for cell, (o, i) in enumerate(largest_cells(frf)):
        assert f"{frf.outputs[o]} / {frf.inputs[i]}" in titles
        plot = largest_plot(frf, o, i, cell)
        assert_curves(frf, o, drawn, plot)
        coherence = coherence_plot(frf, plot)
        coh = [p for p, c in drawn if c == rgba(COLOURS["coherence"]) and inside(p, coherence)]
        np.testing.assert_allclose(coherence.data(np.vstack(coh))[1],
                                   np.interp(coherence.data(np.vstack(coh))[0], frf.frequency_hz, frf.coherence[o, i]),
                                   atol=1e-3)
        boxes += [plot, coherence]
    assert apart(boxes[::2]) and all(c.origin[1] - c.height > p.origin[1] for p, c in zip(boxes[::2], boxes[1::2]))
    assert sum(t.startswith("frequency [Hz]") for t in titles) == SHOWN      # under each coherence only


def test_grid_draws_every_pair_with_every_curve(written):
    inputs, ents = written
    frf = inputs.frfs[0]
    drawn = curves_of(ents, grid_path(frf.inputs))
    titles = column(ents[f"{grid_path(frf.inputs)}/frame"], "Points2D:labels")[0]
    for cell, (o, i) in enumerate(grid_cells(frf)):   # a model that does not respond is named in the title
        assert f"{frf.outputs[o]} / {frf.inputs[i]}{no_response_note(frf, o, i)}" in titles
        assert_curves(frf, o, drawn, grid_plot(frf, o, i, cell))
    assert apart([grid_plot(frf, o, i, c) for c, (o, i) in enumerate(grid_cells(frf))])      # cells apart


def test_frf_of_an_unexcited_channel_has_no_model_curve():
    base = review(seed=1)
    frf = base.frfs[0]
    model = frf.model_updated.copy()
    model[1] = 1e-12 * model[1]      # the model does not excite output 1
    frf = dataclasses.replace(frf, model_updated=model, model_initial=None)
    assert not responding(frf, model)[1, 0] and responding(frf, model)[0, 0]


def test_one_animation_per_mode_and_shape_set(written):
    inputs, ents = written
    for shapes in inputs.shapes:
        for k in range(shapes.frequency_hz.size):
            for b, body in enumerate(inputs.geometry.body_names):
                rows = ents[f"{mode_path(k, shapes.label)}/{slug(body)}"]
                np.testing.assert_array_equal(index(rows, "mode_phase"), np.arange(shapes.frames))
                mats = np.array([r[0] for r in column(rows, "Transform3D:mat3x3")])   # column-major
                t = shapes.transforms[k, :, b]
                np.testing.assert_allclose(mats, t[:, :3, :3].transpose(0, 2, 1).reshape(-1, 9), atol=1e-12)
                trans = np.array([r[0] for r in column(rows, "Transform3D:translation")])
                np.testing.assert_allclose(trans, t[:, :3, 3], atol=1e-12)
    model_modes = {k.split("/")[1] for k in ents if k.startswith("modes/") and k.split("/")[2] == "model"}
    assert len(model_modes) == inputs.shapes[0].frequency_hz.size == 7


def test_animations_move_the_hopper_by_the_shape(written):
    inputs, _ = written
    model = inputs.shapes[0]
    quarter = model.frames // 4   # phase pi/2: Re(scale * shape * 1j) = 0 for real shapes; frame 0 peaks
    peak = model.transforms[:, 0, 0, :3, 3] - inputs.geometry.rest_transforms[0, :3, 3]
    np.testing.assert_allclose(peak, (model.scale * model.shapes[:3].real).T, atol=1e-12)
    np.testing.assert_allclose(model.transforms[:, quarter, 0], inputs.geometry.rest_transforms[0][None].repeat(7, 0),
                               atol=1e-12)


def test_update_lines_log_cost_and_table(written):
    inputs, ents = written
    update = inputs.update
    (pts, _), = curves_of(ents, "update/cost")
    k, cost = cost_plot(update).data(pts)
    np.testing.assert_allclose(k, np.arange(update.iterations))
    np.testing.assert_allclose(cost, update.cost, rtol=1e-5)      # log axis: read back through 10**y
    (ratio_pts, _), = curves_of(ents, "update/parameters")
    np.testing.assert_allclose(ratio_plot(update).data(ratio_pts)[1], update.parameters[:, 0] / update.parameters[0, 0],
                               rtol=1e-5)
    table = column(ents["update/table"], "TextDocument:text")[0][0]
    assert "| support.c_z | N/m |" in table and "+42.86" in table     # 0.7 k -> k: +42.86 %
    cells = converging_cells(inputs.frfs)       # every test's largest responses, one scene
    assert len(cells) == sum(min(CONVERGING_OUTPUTS, len(f.outputs)) * len(f.inputs) for f in inputs.frfs)
    assert not [k for k in ents if k.startswith(CONVERGING_PATH + "/") and k.count("/") > 2]
    drawn = curves_of(ents, CONVERGING_PATH)
    boxes = [converging_plot(inputs.frfs, c) for c in range(len(cells))]
    assert apart(boxes)
    for (t, o, i), plot in zip(cells, boxes):
        assert f"{inputs.frfs[t].outputs[o]} / {inputs.frfs[t].inputs[i]}: model at each iteration" in \
            titles_of(ents, CONVERGING_PATH)
        per_plot = [p for p, _ in drawn if inside(p, plot)]
        assert len(per_plot) >= update.iterations + 1      # every iteration's model and the measured
        measured = np.vstack([p for p, c in drawn if c == rgba(COLOURS["measured"]) and inside(p, plot)])
        f, db = plot.data(measured)
        want = np.interp(f, inputs.frfs[t].frequency_hz, magnitude_db(inputs.frfs[t].measured[o, i]))
        np.testing.assert_allclose(db, np.minimum(want, plot.y_range[1]), atol=1e-3)


def test_modal_table_and_mac(written):
    inputs, ents = written
    np.testing.assert_allclose(tensor(column(ents["modal/mac/matrix"], "Tensor:data")[0]), inputs.modal.mac)
    text = column(ents["modal/table"], "TextDocument:text")[0][0]
    modes, mac = text.split("## MAC")
    assert modes.count("\n| ") == inputs.modal.frequency_hz.size + 1
    rows = [r.split(" | ")[1:] for r in mac.splitlines() if r.startswith("| ") and r[2].isdigit()]
    shown = np.array([[float(v.strip(" |*")) for v in r] for r in rows])   # the Overview's MAC, text only
    np.testing.assert_allclose(shown, inputs.modal.mac, atol=0.005)
    # rounded to its std's first significant digit, as in every other output
    assert f"| 1 | {inputs.modal.frequency_hz[0]:.2f} | 0.01 |" in text
    labels = column(ents["modal/mac/labels"], "Points2D:labels")[0]
    assert [f"{v:.2f}" for v in inputs.modal.mac.ravel()] == labels[: inputs.modal.mac.size]


def test_stabilization_points_are_every_pole(written):
    inputs, ents = written
    stab = inputs.stabilization
    n_stable = sum(int(s.sum()) for s in stab.stable)
    n_all = sum(s.size for s in stab.stable)
    stable = column(ents["stabilization/stable"], "Points2D:positions")[0]
    unstable = column(ents["stabilization/unstable"], "Points2D:positions")[0]
    assert (len(stable), len(unstable)) == (n_stable, n_all - n_stable)
    plot = stabilization_plot(stab)
    f, order = plot.data(np.array(stable))
    assert set(np.round(order).astype(int)) <= set(stab.orders)
    selected = [np.array(p) for p, c in curves_of(ents, "stabilization") if c == rgba(SELECTED)]
    assert [plot.data(p)[0][0] for p in selected] == pytest.approx(stab.selected_hz)   # x is the frequency in Hz
    labels = column(ents["stabilization/frame"], "Points2D:labels")[0]
    assert "stable pole" in labels and "model order" in labels and "frequency [Hz]" in labels


def test_default_blueprint_opens_on_the_time_timeline(tmp_path):
    path = write_review(review(seed=2), tmp_path / "r.rrd")
    reader = rr.chunk.RrdReader(path)
    blueprints = list(reader.blueprints())
    assert len(blueprints) == 1, "no default blueprint saved"
    panel = [row for c in reader.store(store=blueprints[0]).stream() if str(c.entity_path) == "/time_panel"
             for row in c.to_record_batch().to_pylist()]
    assert ["time"] in [row.get("TimePanelBlueprint:timeline") for row in panel]


def test_raw_logs_only_review(tmp_path):
    inputs = ReviewInputs(streams=review(seed=3).streams)
    ents = read_entities(write_review(inputs, tmp_path / "raw.rrd"))
    assert not any(k.startswith(("frf/", "modes/", "update/")) for k in ents)
    assert sum(k.startswith("signals/") for k in ents) >= 4


def test_summary_first_signals_last(tmp_path):
    path = write_review(review(seed=2), tmp_path / "r.rrd")
    order = [str(c.entity_path).lstrip("/").split("/")[0] for c in rr.chunk.RrdReader(path).stream()]   # file order
    order = [k for k in order if not k.startswith("__")]
    last_summary = max(i for i, k in enumerate(order) if k in ("overview", "modal", "geometry"))
    first_signal = order.index("signals")
    assert last_summary < order.index("frf") < first_signal
    assert all(k == "signals" for k in order[first_signal:])


def test_inputs_round_trip_through_the_results_file(tmp_path):
    inputs = review(seed=5)
    back = load_inputs(save_inputs(inputs, tmp_path / "review-inputs.npz"))
    np.testing.assert_array_equal(back.streams[0].values, inputs.streams[0].values)   # raw, not decimated
    np.testing.assert_array_equal(back.shapes[1].transforms, inputs.shapes[1].transforms)
    assert back.update.parameter_names == inputs.update.parameter_names
    assert back.geometry.sensor_names == inputs.geometry.sensor_names
    with np.load(tmp_path / "review-inputs.npz", allow_pickle=False) as npz:   # nothing pickled
        assert all(npz[k].dtype != object for k in npz.files)


def test_malformed_inputs_are_refused():
    with pytest.raises(SignalError, match="values .* != 2 channels x 3 samples"):
        StreamTrace(log="l", topic="t", time_s=np.arange(3.0), channels=("a", "b"), units=("", ""),
                    values=np.zeros((2, 4)), gap_index=[], gap_missing=[], clipped_index=([], []))
    with pytest.raises(SignalError, match="coherence"):
        FrfReview(frequency_hz=np.arange(4.0), measured=np.zeros((1, 1, 4)), coherence=np.zeros((1, 1, 3)),
                  outputs=("o",), inputs=("i",))
