"""The real stages on the bundled sample data: results document, arrays and review.

Oracles: the truth sidecars the virtual rig wrote next to the bundled logs (true
parameters and modes), and the pipeline's own results.json for the review recording.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from hopperid.pipeline.results import read_results, write_results
from hopperid.pipeline.settings import load_pipeline, resolve_logs
from hopperid.pipeline.stages import process_test

ROOT = Path(__file__).parents[2]
PIPELINE = ROOT / "pipelines" / "scaled_hopper.toml"


@pytest.fixture(scope="module")
def bundled(tmp_path_factory):
    settings = load_pipeline(PIPELINE)
    result = process_test(settings, list(resolve_logs(settings)))
    out = tmp_path_factory.mktemp("bundled")
    write_results(result, out)
    return settings, result, out


def truth(name):
    return json.loads((ROOT / "data" / "logs" / f"{name}.truth.json").read_text())


def test_modes_match_the_rigs_truth(bundled):
    _, result, _ = bundled
    t = truth("hammer")
    modes = result.document["modes"]
    assert len(modes) == 7                       # sweep + hammer: every mode, nothing spurious
    for m in modes:
        k = m["model_mode"]
        assert abs(m["frequency_hz"] / t["frequency_hz"][k] - 1) < 0.002
        assert abs(m["damping_ratio"] / t["damping_ratio"][k] - 1) < 0.03


def test_updated_parameters_match_the_rigs_truth(bundled):
    _, result, _ = bundled
    t = truth("chirp")
    true = {**t["nominal_parameters"], **t["true_parameters"]}
    params = result.document["update"]["parameters"]
    for name, p in params.items():
        expected = true.get(name)
        if expected is None:        # a parameter the rig left at its model-file value
            expected = p["initial"]
        tol = 0.003 if ".c" in name else 0.03
        assert abs(p["value"] / expected - 1) < tol, (name, p["value"], expected)


def test_results_files_round_trip(bundled):
    _, result, out = bundled
    again = read_results(out)
    assert again.document["modes"] == json.loads(json.dumps(result.document["modes"]))
    for key, value in result.arrays.items():
        np.testing.assert_array_equal(again.arrays[key], value)


def test_review_recording_holds_what_the_results_say(bundled, tmp_path):
    from hopperid.review import write_review
    from tests.review.readback import column, read_entities

    _, result, _ = bundled
    path = write_review(result.review_inputs, tmp_path / "review.rrd")
    ents = read_entities(path)
    doc = result.document
    # one FRF per channel and excitation, for every test
    pairs = {"/".join(k.split("/")[1:3]) for k in ents if k.startswith("frf/")}
    expected = sum(len(f["channels"]) * len(f["inputs"]) for f in doc["frfs"])
    assert len(pairs) == expected
    # one animation per mode (model and measured)
    model_modes = {k.split("/")[1] for k in ents if k.startswith("modes/") and "/model" in k}
    assert len(model_modes) == len(doc["model_modes"]["before"])
    # the modal table shows the identified values
    row = column(ents["modal/table"], "TextDocument:text")[0]
    table = row[0] if isinstance(row, list) else row
    from hopperid.review.numbers import with_uncertainty
    for m in doc["modes"]:   # rounded to its std
        assert f"| {with_uncertainty(m['frequency_hz'], m['frequency_std_hz'] or float('nan'))[0]} |" in table
    # one step per update iteration
    update = result.review_inputs.update
    assert update.iterations == len(doc["update"]["iterations"])
    np.testing.assert_allclose(update.cost, [it["cost"] for it in doc["update"]["iterations"]])
