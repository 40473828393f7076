"""Model-aware coherence check: silent where the structure does not respond, loud on a
real fault (a sensor that records noise where the model expects a response)."""

from pathlib import Path

import numpy as np
import pytest

from hopperid.ingest import load_setup, read_log
from hopperid.model import assemble, build_basis, read_model
from hopperid.measurement.frfs import test_frf as estimate_for_test
from hopperid.measurement.measurement import measurement_from_recording
from hopperid.experiment.quality import coherence_warnings, screened_findings
from hopperid.findings import COHERENCE_WHERE_EXPECTED, LOW_COHERENCE, NOTE, Finding

ROOT = Path(__file__).parents[2]


@pytest.fixture(scope="module")
def chirp():
    setup, model = load_setup(ROOT / "data" / "setup.toml"), read_model(
        ROOT / "data" / "models" / "scaled_hopper.toml")
    basis = build_basis(model)
    m = measurement_from_recording(read_log(ROOT / "data" / "logs" / "chirp.mcap"), setup,
                                   model, basis.chain, "interpolate")
    return m, assemble(model, basis)


def _estimate(m):
    with pytest.warns(UserWarning, match="coherence below"):    # the model-blind warning
        return estimate_for_test(m, (2.0, 45.0), "chirp")[1]


def test_no_warning_where_the_model_expects_no_response(chirp):
    m, lm = chirp
    estimate = _estimate(m)
    # y channels (unexcited by the x magnet) and the lines below the first mode have a low
    # coherence by nature: nothing to do, no warning
    assert (estimate.coherence[m.channel_names.index("s1.y")] < 0.5).mean() > 0.5
    assert coherence_warnings(m, estimate, lm) == []
    notes = [Finding(LOW_COHERENCE, "17 channels (s1.x, ...): coherence below 0.5 on 161 "
                     "lines, at 2 Hz", source="chirp.mcap"),
             Finding(NOTE, "something else")]
    assert screened_findings(notes, m, estimate, lm) == (notes[1],)


def test_a_sensor_recording_noise_where_the_structure_responds_warns(chirp):
    m, lm = chirp
    k = m.channel_names.index("s3.z")
    outputs = m.outputs.copy()
    rng = np.random.default_rng(3)
    outputs[k] = np.std(outputs[k]) * rng.standard_normal(outputs.shape[1])  # loose cable
    from dataclasses import replace

    broken = replace(m, outputs=outputs)
    warnings = coherence_warnings(broken, _estimate(broken), lm)
    assert len(warnings) == 1, warnings
    text = warnings[0]
    assert "s3.z (" in text and "s3.x" not in text and "check the sensor's mounting" in text
    screened = screened_findings([], broken, _estimate(broken), lm)
    assert [(f.kind, f.text) for f in screened] == [(COHERENCE_WHERE_EXPECTED, text)]
