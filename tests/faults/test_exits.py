"""How a command ends when the world intervenes: Ctrl-C, a closed pipe, a full or
read-only disk. One line on stderr, a shell-like exit code, never a traceback."""

from __future__ import annotations

import errno
import os
import subprocess
import sys

import pytest

import hopperid.model.cli as model_cli
from hopperid.cli import main
from hopperid.forked import can_fork, run_jobs
from tests.faults.conftest import DATA, REPO

MODEL = str(DATA / "models" / "scaled_hopper.toml")


def _raising(exc):
    def run(args):
        raise exc
    return run


@pytest.mark.parametrize("exc, code, text", [
    (KeyboardInterrupt(), 130, "hopperid modes: interrupted"),
    (OSError(errno.ENOSPC, "No space left on device", "/full/x.toml"), 2,
     "hopperid modes: error: /full/x.toml: No space left on device"),
    (OSError(errno.EROFS, "Read-only file system", "/ro/x"), 2, "/ro/x: Read-only file system"),
])
def test_an_interrupt_or_a_disk_error_is_one_line(monkeypatch, capsys, exc, code, text):
    monkeypatch.setattr(model_cli, "run_modes", _raising(exc))
    assert main(["modes", MODEL]) == code
    err = capsys.readouterr().err
    assert text in err and "Traceback" not in err and err.count("\n") == 1


def test_a_closed_pipe_ends_quietly():
    """``hopperid ingest LOG --json | head -1``: the reader leaves after one line."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(f"{sys.executable} -m hopperid ingest {DATA / 'logs' / 'hammer.mcap'}"
                          f" {DATA / 'logs' / 'chirp.mcap'} --json | head -c 1",
                          shell=True, cwd=REPO, env=env, capture_output=True, text=True)
    assert proc.stdout == "{" and proc.stderr == ""


@pytest.mark.skipif(not can_fork(), reason="no fork here")
def test_ctrl_c_in_a_forked_job_prints_no_traceback(capfd):
    """Ctrl-C reaches every process of the group: the forked child ends quietly (the
    parent, interrupted too, says so once)."""
    def interrupted():
        if os.getpid() != parent:
            raise KeyboardInterrupt
        return 1
    parent = os.getpid()
    with pytest.raises(RuntimeError, match="died"):
        run_jobs([interrupted, interrupted], [1, 1])
    assert "Traceback" not in capfd.readouterr().err
