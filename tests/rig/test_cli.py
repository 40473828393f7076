"""``hopperid simulate``: the bundled campaign is what its command rebuilds, byte for byte."""

import json

import pytest

from hopperid.cli import main
from hopperid.rig import read_truth
from tests.rig.conftest import DATA

def _generator():
    """The generator script's module namespace (it is a script, not a package module)."""
    path = DATA / "make_sample_data.py"
    namespace: dict = {"__file__": str(path), "__name__": "make_sample_data"}
    exec(compile(path.read_text(), str(path), "exec"), namespace)
    return namespace


def test_bundled_chirp_is_rebuilt_byte_identical(tmp_path, monkeypatch):
    gen = _generator()
    monkeypatch.chdir(DATA.parent)
    args = [a if a != "data/logs/chirp.mcap" else str(tmp_path / "chirp.mcap") for a in gen["RUNS"]["chirp"]]
    assert main(["simulate", *gen["COMMON"], *args]) == 0
    assert (tmp_path / "chirp.mcap").read_bytes() == (DATA / "logs" / "chirp.mcap").read_bytes()
    truth = read_truth(tmp_path / "chirp.mcap")
    bundled = json.loads((DATA / "logs" / "chirp.truth.json").read_text())
    # the log's bytes are exact; the truth's eigenvalues agree to rounding (the last digit
    # of an eigen-solve differs between BLAS builds and CPUs)
    assert truth.frequency_hz == pytest.approx(tuple(bundled["frequency_hz"]), rel=1e-13, abs=0)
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
