"""Output folders in between states: a half-moved set is never reviewed as one; a run's
start-up leaves the staging files of another run still going alone."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hopperid.cli import main
from hopperid.pipeline import outputs
from hopperid.review import INPUTS_FILE, save_inputs
from hopperid.review import cli as review_cli
from tests.review.synthetic import review


@pytest.fixture
def result_dir(tmp_path):
    out = tmp_path / "result"
    out.mkdir()
    save_inputs(review(seed=6, iterations=3), out / INPUTS_FILE)
    (out / "results.json").write_text(json.dumps({"pipeline": {}, "inputs": [], "modes": [],
                                                  "verdict": ""}))
    return out


def _marker(folder, state, files=("results.json", INPUTS_FILE)):
    (folder / outputs.OUTPUTS_MARKER).write_text(json.dumps(
        {"state": state, "files": {f: f for f in files}, "sha256": {}}))


@pytest.mark.parametrize("state", ["moving", "", None])
def test_review_refuses_a_half_moved_folder(result_dir, capsys, state):
    _marker(result_dir, state)
    assert main(["review", str(result_dir), "--save", str(result_dir / "r.rrd")]) == 2
    err = capsys.readouterr().err
    assert "not one complete set" in err and f"state {state!r}" in err
    assert not (result_dir / "r.rrd").exists()


def test_review_refuses_a_complete_set_with_a_file_missing(result_dir, capsys):
    _marker(result_dir, "complete", ("results.json", INPUTS_FILE, "report.md"))
    assert main(["review", str(result_dir), "--save", str(result_dir / "r.rrd")]) == 2
    assert "report.md of the run's set missing" in capsys.readouterr().err


def test_review_takes_a_complete_set(result_dir):
    _marker(result_dir, "complete")
    assert main(["review", str(result_dir), "--save", str(result_dir / "r.rrd")]) == 0


def test_the_review_names_the_pipelines_marker():
    assert review_cli.OUTPUTS_MARKER == outputs.OUTPUTS_MARKER


def test_start_up_leaves_a_running_runs_staging_alone(tmp_path):
    """Two runs into one folder: the other's start-up deleted every staging folder."""
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        ours = tmp_path / f"{outputs.STAGING_PREFIX}{alive.pid}-0123456789ab"
        dead = tmp_path / f"{outputs.STAGING_PREFIX}999999999-0123456789ab"
        old = tmp_path / f"{outputs.STAGING_PREFIX}0123456789ab"        # before pids
        marker = tmp_path / f"{outputs.STAGING_PREFIX}marker-{alive.pid}.tmp"
        for d in (ours, dead, old):
            d.mkdir()
        marker.write_text("{}")
        outputs.remove_leftovers(tmp_path)
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted([ours.name, marker.name])
    finally:
        alive.kill()
        alive.wait()
    outputs.remove_leftovers(tmp_path)
    assert list(tmp_path.iterdir()) == []
