"""A full or read-only disk: the cache is an aid (a warning, never an error); a command
whose output cannot be written says so in one line and leaves no partial file; simulate's
outputs and options are checked before the work."""

from __future__ import annotations

import errno
import os
import warnings

import pytest

import hopperid.pipeline.cache as cache
import hopperid.experiment.update_cli as update_cli
import hopperid.rig.cli as rig_cli
from hopperid.cli import main
from hopperid.pipeline.run import run
from tests.faults.conftest import DATA
from tests.pipeline.conftest import fixed_project, stages_once

#: The pipeline tests' worker (tests/conftest.py): they share its memo of the stages.
pytestmark = pytest.mark.xdist_group("pipeline")

MODEL = str(DATA / "models" / "scaled_hopper.toml")
SETUP = str(DATA / "setup.toml")
HAMMER = str(DATA / "logs" / "hammer.mcap")
FULL = OSError(errno.ENOSPC, "No space left on device")


def _half_then_full(real):
    """A writer that writes a little of its file, then finds the disk full."""
    def write(obj, path, *args, **kwargs):
        with open(path, "wb") as fh:
            fh.write(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    return write


def test_a_cache_that_cannot_be_written_is_a_warning(tmp_path, tmp_path_factory, monkeypatch):
    def full(*args, **kwargs):
        raise FULL
    monkeypatch.setattr(cache.pickle, "dump", full)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outcome = run(fixed_project(tmp_path_factory), tmp_path / "out", process=stages_once,
                      plots=False)
    assert (tmp_path / "out" / "results.json").exists()
    assert any("result not cached: cannot write" in w for w in outcome.warnings)
    assert any("No space left on device" in str(w.message) for w in caught)
    assert not list((tmp_path / "out" / ".cache").glob(".*.tmp"))


def test_simulate_on_a_full_disk_leaves_no_partial_log(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(rig_cli, "write_log", _half_then_full(rig_cli.write_log))
    out = tmp_path / "x.mcap"
    assert main(["simulate", MODEL, "--setup", SETUP, "--test", "hammer", "--duration-s", "20",
                 "--rate-hz", "200", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    assert os.listdir(tmp_path) == []


def test_update_on_a_full_disk_leaves_no_partial_model(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(update_cli, "write_updated_model", _half_then_full(None))
    out = tmp_path / "u.toml"
    assert main(["update", HAMMER, "--setup", SETUP, "--free", "support.c_z",
                 "--out", str(out)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_update_refuses_an_output_folder_that_does_not_exist_before_the_work(capsys):
    assert main(["update", HAMMER, "--setup", SETUP, "--free", "support.c_z",
                 "--out", "/nonexistent/u.toml"]) == 2
    assert "the folder /nonexistent does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("extra, message", [
    (["--rate-hz", "1e9"], "simulation steps; at most"),
    (["--hammer-direction", "0,0,0", "--test", "hammer"], "must be a finite, non-zero vector"),
    (["--clock-offset", "/rig/nope=0.1"], "clock offset on '/rig/nope': the chirp test logs no"),
    (["--test", "hammer", "--drop-topic", "/rig/force", "--drop-fraction", "0.01"],
     "drop topic on '/rig/force': the hammer test logs no such topic"),
    (["--out", "DIR"], "--out is a folder; give a log file name"),
    (["--out", "DIR/missing/x.mcap"], "does not exist"),
])
def test_simulate_refuses_what_it_cannot_do_before_the_work(tmp_path, capsys, extra, message):
    extra = [e.replace("DIR", str(tmp_path)) for e in extra]
    argv = ["simulate", MODEL, "--setup", SETUP, "--duration-s", "20", "--rate-hz", "200",
            "--out", str(tmp_path / "x.mcap"), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert os.listdir(tmp_path) == []
