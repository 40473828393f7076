"""``hopperid simulate``: the bundled campaign is what its command rebuilds."""

import json

import numpy as np

from hopperid.cli import main
from hopperid.ingest import read_log
from hopperid.rig import read_truth
from tests.rig.conftest import DATA

def _generator():
    """The generator script's module namespace (it is a script, not a package module)."""
    path = DATA / "make_sample_data.py"
    namespace: dict = {"__file__": str(path), "__name__": "make_sample_data"}
    exec(compile(path.read_text(), str(path), "exec"), namespace)
    return namespace


def _one_step(values: np.ndarray) -> np.ndarray:
    """Per channel, the smallest step between the values it holds (its quantization step)."""
    return np.array([np.min(np.diff(np.unique(v))) for v in values])


def assert_same_log(rebuilt, bundled) -> None:
    """The same topics, stamps and channels, every value within one quantization step (a
    value on a rounding boundary may fall either side on another numpy or BLAS build)."""
    assert rebuilt.topics == bundled.topics
    for new, old in zip(rebuilt.streams, bundled.streams):
        assert new.channels == old.channels and np.array_equal(new.stamp_ns, old.stamp_ns)
        step = _one_step(old.values)[:, np.newaxis]
        assert np.all(np.abs(new.values - old.values) <= 1.001 * step), new.topic


def test_bundled_chirp_is_rebuilt(tmp_path, monkeypatch):
    """The bundled chirp log is what its command rebuilds (to the last bit on the
    developer's build; to a quantization step and 1e-12 in the eigenfrequencies on any)."""
    gen = _generator()
    monkeypatch.chdir(DATA.parent)
    args = [a if a != "data/logs/chirp.mcap" else str(tmp_path / "chirp.mcap") for a in gen["RUNS"]["chirp"]]
    assert main(["simulate", *gen["COMMON"], *args]) == 0
    assert_same_log(read_log(tmp_path / "chirp.mcap"), read_log(DATA / "logs" / "chirp.mcap"))
    truth = read_truth(tmp_path / "chirp.mcap")
    bundled = json.loads((DATA / "logs" / "chirp.truth.json").read_text())
    # the truth's eigenvalues agree to rounding (the last digit of an eigen-solve differs
    # between BLAS builds and CPUs)
    np.testing.assert_allclose(truth.frequency_hz, bundled["frequency_hz"], rtol=1e-12)
    assert truth.seed == 1
    assert truth.true_parameters["rod.b"] == 1.5 and truth.nominal_parameters["rod.b"] == 1.0


def test_bad_true_parameter_names_the_valid_ones(tmp_path, capsys):
    code = main(["simulate", str(DATA / "models" / "scaled_hopper.toml"), "--setup", str(DATA / "setup.toml"),
                 "--true", "support.9.c_z=1", "--duration-s", "5", "--rate-hz", "100", "--band", "2,30",
                 "--out", str(tmp_path / "x.mcap")])
    assert code == 2
    assert "unknown parameter 'support.9.c_z'" in capsys.readouterr().err


def test_malformed_assignment_is_refused(tmp_path, capsys):
    code = main(["simulate", str(DATA / "models" / "scaled_hopper.toml"), "--setup",
                 str(DATA / "setup.toml"), "--true", "rod.b", "--out", str(tmp_path / "x.mcap")])
    assert code == 2
    assert "--true expects NAME=VALUE" in capsys.readouterr().err


def test_lab_fault_flags_reach_the_truth(tmp_path):
    out = tmp_path / "faulty.mcap"
    assert main(["simulate", str(DATA / "models" / "scaled_hopper.toml"), "--setup", str(DATA / "setup.toml"),
                 "--duration-s", "15", "--rate-hz", "100", "--band", "2,30", "--position-error-m", "0.003",
                 "--sensitivity-error", "0.015", "--max-delay-s", "0.00025", "--panel", "s3.z:25:0.03",
                 "--fault-seed", "7", "--out", str(out)]) == 0
    faults = read_truth(out).faults
    assert faults["panel"] == {"channel": "s3.z", "frequency_hz": 25.0, "damping_ratio": 0.03}
    assert len(faults["sensitivity"]) == 18 and len(faults["delays_s"]) == 6
    assert 0.005 < max(abs(g - 1) for g in faults["sensitivity"].values()) < 0.1
    assert main(["simulate", str(DATA / "models" / "scaled_hopper.toml"), "--setup", str(DATA / "setup.toml"),
                 "--panel", "s9.z:25", "--out", str(tmp_path / "x.mcap")]) == 2
