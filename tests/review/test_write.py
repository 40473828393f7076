"""The review recording read back equals its inputs (synthetic review from the paper's model)."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.errors import SignalError
from hopperid.review import FrfReview, ReviewInputs, StreamTrace, write_review
from hopperid.review.frfs import magnitude_db, phase_deg
from hopperid.review.paths import FRF_CURVES, channel_path, mode_path, pair_path, slug, stream_path
from tests.review.readback import column, index, read_entities, tensor
from tests.review.synthetic import review


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    inputs = review(seed=1)
    path = write_review(inputs, tmp_path_factory.mktemp("review") / "sub" / "review.rrd")
    return inputs, read_entities(path)


def test_every_channel_is_one_series_on_the_time_timeline(written):
    inputs, ents = written
    for trace in inputs.streams:
        for c, ch in enumerate(trace.channels):
            b = ents[channel_path(trace.log, trace.topic, ch)]
            np.testing.assert_array_equal(index(b, "time"), np.rint(trace.time_s * 1e9).astype(np.int64))
            np.testing.assert_array_equal(np.concatenate(column(b, "Scalars:scalars")), trace.values[c])


def test_gaps_and_clipping_are_marked_where_they_are(written):
    inputs, ents = written
    imu = inputs.streams[0]
    clipped = ents[channel_path(imu.log, imu.topic, imu.channels[0]) + "_clipped"]
    assert len(index(clipped, "time")) == imu.clipped_index[0].size > 0
    np.testing.assert_allclose(index(clipped, "time") * 1e-9, imu.time_s[imu.clipped_index[0]], atol=1e-9)
    events = ents[f"{stream_path(imu.log, imu.topic)}/events"]
    assert index(events, "time") * 1e-9 == pytest.approx(imu.time_s[imu.gap_index - 1])
    assert "20 samples missing" in column(events, "TextLog:text")[0][0]
    assert f"{channel_path(imu.log, imu.topic, imu.channels[0]).rsplit('/', 1)[0]}/gaps" in ents
    force = inputs.streams[1]
    assert not any(k.startswith(stream_path(force.log, force.topic) + "/events") for k in ents)


def test_one_frf_per_channel_and_excitation_with_every_curve(written):
    inputs, ents = written
    frf = inputs.frfs[0]
    pairs = {k.split("/")[1] + "/" + k.split("/")[2] for k in ents if k.startswith("frf/")}
    assert len(pairs) == len(frf.outputs) * len(frf.inputs)
    for o, out in enumerate(frf.outputs):
        base = pair_path(out, frf.inputs[0])
        for name, h in zip(FRF_CURVES, (frf.measured, frf.model_initial, frf.model_updated)):
            bar = column(ents[f"{base}/magnitude/{name}"], "BarChart:values")
            np.testing.assert_allclose(tensor(bar[0]), magnitude_db(h[o, 0]))
            np.testing.assert_allclose(tensor(column(ents[f"{base}/phase/{name}"], "BarChart:values")[0]),
                                       phase_deg(h[o, 0]))
        x = tensor(column(ents[f"{base}/magnitude/measured"], "BarChart:abscissa")[0])
        np.testing.assert_array_equal(x, frf.frequency_hz)   # the axis is the frequency in Hz
        np.testing.assert_allclose(tensor(column(ents[f"{base}/coherence"], "BarChart:values")[0]), frf.coherence[o, 0])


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


def test_one_step_per_update_iteration(written):
    inputs, ents = written
    update, frf = inputs.update, inputs.frfs[0]
    rows = ents[f"update/frf/{pair_path(frf.outputs[2], frf.inputs[0]).removeprefix('frf/')}/model"]
    np.testing.assert_array_equal(index(rows, "iteration"), np.arange(update.iterations))
    for it, bar in enumerate(column(rows, "BarChart:values")):
        np.testing.assert_allclose(tensor(bar), magnitude_db(update.model_frf[0][it, 2, 0]))
    np.testing.assert_allclose(tensor(column(ents["update/cost"], "BarChart:values")[0]), update.cost)
    rel = tensor(column(ents[f"update/parameters/{slug(update.parameter_names[0])}"], "BarChart:values")[0])
    np.testing.assert_allclose(rel, update.parameters[:, 0] / update.parameters[0, 0])
    assert rel[-1] == pytest.approx(1 / 0.7)


def test_modal_table_and_mac(written):
    inputs, ents = written
    np.testing.assert_allclose(tensor(column(ents["modal/mac"], "Tensor:data")[0]), inputs.modal.mac)
    text = column(ents["modal/table"], "TextDocument:text")[0][0]
    assert text.count("\n| ") == inputs.modal.frequency_hz.size + 1
    assert f"{inputs.modal.frequency_hz[0]:.3f}" in text


def test_stabilization_points_are_every_pole(written):
    inputs, ents = written
    stab = inputs.stabilization
    n_stable = sum(int(s.sum()) for s in stab.stable)
    n_all = sum(s.size for s in stab.stable)
    stable = column(ents["stabilization/stable"], "Points2D:positions")[0]
    unstable = column(ents["stabilization/unstable"], "Points2D:positions")[0]
    assert (len(stable), len(unstable)) == (n_stable, n_all - n_stable)
    lines = column(ents["stabilization/selected"], "LineStrips2D:strips")[0]
    assert [s[0][0] for s in lines] == pytest.approx(stab.selected_hz)   # x is the frequency in Hz


def test_default_blueprint_opens_on_the_time_timeline(tmp_path):
    import rerun as rr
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


def test_malformed_inputs_are_refused():
    with pytest.raises(SignalError, match="values .* != 2 channels x 3 samples"):
        StreamTrace(log="l", topic="t", time_s=np.arange(3.0), channels=("a", "b"), units=("", ""),
                    values=np.zeros((2, 4)), gap_index=[], gap_missing=[], clipped_index=([], []))
    with pytest.raises(SignalError, match="coherence"):
        FrfReview(frequency_hz=np.arange(4.0), measured=np.zeros((1, 1, 4)), coherence=np.zeros((1, 1, 3)),
                  outputs=("o",), inputs=("i",))
