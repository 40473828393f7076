"""Issue 25: universal files of time histories (58 ASCII and 58b) identified output-only.

The files are written with pyuff from the virtual rig's operating test (the worn rig, the
four upper-corner accelerometers as nodes 1..4); the oracle is the rig's truth. Real files
of other front ends (``../shared/reference/uff-samples/``) are read when present.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.exchange.functions import time_histories
from hopperid.exchange.read import Dof, read_uff
from hopperid.exchange.write import time_datasets, write_uff
from tests.acceptance.rig_logs import SETUP_FILE, operational_channels, write_operational_uff

SAMPLES = Path(__file__).resolve().parents[3] / "shared" / "reference" / "uff-samples"
LINES_HZ = np.array([1, 2, 3]) * 50 / (2 * np.pi)


@pytest.fixture(scope="module")
def channels():
    return operational_channels(seed=41, duration_s=90.0, rate_hz=1000.0)


@pytest.fixture(scope="module")
def written(channels, tmp_path_factory):
    """``binary -> the universal file`` of the channels, each written once."""
    folder, files = tmp_path_factory.mktemp("uff"), {}

    def write(binary: bool) -> Path:
        if binary not in files:
            path = folder / f"running_{'bin' if binary else 'ascii'}.uff"
            files[binary] = write_operational_uff(path, channels, binary=binary)
        return files[binary]
    return write


@pytest.fixture(scope="module", params=[True, False], ids=["58b", "58-ascii"])
def uff_file(request, written):
    return written(request.param)


#: The identifications of the ASCII file are under ``-m slow``: both formats read back the
#: same histories (test_time_histories_read_back_in_si), which is all they share.
@pytest.fixture(scope="module", params=[True, pytest.param(False, marks=pytest.mark.slow)],
                ids=["58b", "58-ascii"])
def identified_file(request, written):
    return written(request.param)


def _identify(args: list[str], capsys) -> dict:
    code = main(["identify", *args, "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_time_histories_read_back_in_si(uff_file, channels):
    t, values, dofs, _ = channels
    history = time_histories(read_uff(uff_file).functions)
    assert history.channels == tuple(dofs) and set(history.units) == {"m/s^2"}
    np.testing.assert_allclose(history.time_s, t, atol=1e-9)
    np.testing.assert_allclose(history.values, values, rtol=1e-6, atol=1e-6)


def test_identify_uff_output_only_lines_apart(identified_file, channels, capsys):
    truth = channels[3]
    doc = _identify([str(identified_file), "--output-only", "--band", "2,45"], capsys)
    assert doc["output_only"] and doc["sample_rate_hz"] == pytest.approx(1000.0)
    lines = np.array([h["frequency_hz"] for h in doc["harmonics"]])
    np.testing.assert_allclose(lines, LINES_HZ, rtol=2e-4)
    f = np.array([m["frequency_hz"] for m in doc["modes"]])
    assert not np.any(np.abs(f[:, None] / LINES_HZ - 1) < 0.003)
    true_f = np.array(truth.frequency_hz)
    for k in (0, 1, 4):                       # the lightly damped hopper modes (1.7-4.5 %)
        assert np.min(np.abs(f / true_f[k] - 1)) < 0.01, (k, f)


def test_identify_uff_with_setup_pairs_with_the_model(identified_file, capsys):
    doc = _identify([str(identified_file), "--band", "2,45", "--setup", str(SETUP_FILE)], capsys)
    paired = [m for m in doc["modes"] if m["model_mode"] is not None]
    assert len(paired) >= 5 and all(m["mac"] > 0.8 for m in paired)
    assert {m["model_mode"] for m in paired} >= {1, 2, 5}


def test_duplicate_channel_labels_are_warned(tmp_path):
    t = np.arange(100) * 0.01
    path = write_uff(tmp_path / "dup.uff", time_datasets(t, np.ones((2, 100)),
                                                         [Dof(1, 3), Dof(1, 3)]))
    with pytest.warns(UserWarning, match=r"channel 1\+Z again"):
        history = time_histories(read_uff(path).functions)
    assert history.values.shape == (2, 100)


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="no ../shared/reference/uff-samples")
def test_real_files_of_other_front_ends(capsys):
    doc = _identify([str(SAMPLES / "Sample_UFF58b_bin.uff"), "--output-only",
                     "--band", "100,5000"], capsys)
    assert doc["samples"] == 79292 and doc["modes"] and doc["units"] == ["Pa"]
    geometry = read_uff(SAMPLES / "TestLab 161 164 18 15 82.uff")     # 151 164 18 15 82
    assert geometry.skipped == {18: 1} and geometry.notes == ()


def test_unused_dataset_types_are_skipped_with_a_note(tmp_path, capsys):
    """A Testlab-style 1858 (FRF qualifiers) beside the time histories: noted, not refused."""
    t = np.arange(4000) / 200.0
    rng = np.random.default_rng(7)
    path = write_uff(tmp_path / "q.uff", time_datasets(t, rng.standard_normal((2, t.size)),
                                                       [Dof(1, 3), Dof(2, 3)], binary=False))
    with open(path, "a", encoding="ascii") as f:
        f.write("    -1\n  1858\n         1         1         0\n    -1\n")
    with pytest.warns(UserWarning, match=r"skipped 1 dataset\(s\) .*type 1858"):
        found = read_uff(path)
    assert len(found.functions) == 2 and found.skipped == {1858: 1}
    code = main(["identify", str(path), "--output-only", "--band", "2,40", "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "type 1858" in json.loads(out.out)["notes"][0]


def test_ingest_reports_the_time_histories(identified_file, capsys):
    uff_file = identified_file
    assert main(["ingest", str(uff_file), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (stream,) = doc["streams"]
    assert stream["topic"] == f"uff:{uff_file.name}" and stream["samples"] == 90_000
    assert stream["sample_rate_hz"] == pytest.approx(1000.0) and stream["gaps"] == 0
    assert main(["ingest", str(uff_file)]) == 0
    assert "uff/58 time history" in capsys.readouterr().out


def test_time_histories_not_of_acceleration_are_refused_with_a_setup(tmp_path, capsys):
    """Issue 28: with --setup the file nodes are the setup's accelerometers; displacements
    in mm were paired with the model as accelerations (exit 0). Without a setup any
    quantity is identified at the file DOFs (a microphone's Pa: the real-files test)."""
    t = np.arange(4000) / 200.0
    rng = np.random.default_rng(7)
    sets = time_datasets(t, rng.standard_normal((3, t.size)), [Dof(1, 1), Dof(1, 2), Dof(1, 3)])
    path = write_uff(tmp_path / "mm.uff", [{**d, "ordinate_spec_data_type": 8,
                                            "ordinate_axis_units_lab": "mm"} for d in sets])
    assert main(["identify", str(path), "--band", "2,40", "--setup", str(SETUP_FILE)]) == 2
    err = capsys.readouterr().err
    assert (f"{path}: dataset 0: channel 1+X is in m (from 'mm'), not an acceleration (3 "
            "such channel(s)): with --setup the channels are the setup's accelerometers") in err
    assert _identify([str(path), "--output-only", "--band", "2,40"], capsys)["units"] == ["m"] * 3
