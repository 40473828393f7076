"""``hopperid review DIR`` from the results files alone: no cache, no pipeline import, no
overwriting, and ``--serve-web`` that prints its URL and ends its server."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

import pytest

from hopperid.review import INPUTS_FILE, save_inputs
from tests.review.readback import read_entities
from tests.review.synthetic import review

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory) -> Path:
    """A result folder as `hopperid run` leaves it, without any cache."""
    out = tmp_path_factory.mktemp("result")
    save_inputs(review(seed=6, iterations=3), out / INPUTS_FILE)
    (out / "results.json").write_text(json.dumps({"pipeline": {}, "inputs": [], "modes": [], "verdict": ""}))
    (out / "review.rrd").write_bytes(b"the run's recording")
    return out


def hopperid(*args: str, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "hopperid", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT, **kw)


def test_review_dir_reads_the_results_files_and_never_the_pipeline(result_dir):
    code = ("import sys; from hopperid.cli import main; rc = main(['review', sys.argv[1]]); "
            "bad = sorted(m for m in sys.modules if m.startswith('hopperid.pipeline')); "
            "print('PIPELINE', bad); sys.exit(rc)")
    done = subprocess.run([sys.executable, "-c", code, str(result_dir)], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "PIPELINE []" in done.stdout
    assert not (result_dir / ".cache").exists()
    assert (result_dir / "review.rrd").read_bytes() == b"the run's recording"    # not overwritten
    ents = read_entities(result_dir / "review-1.rrd")
    assert "modal/table" in ents and any(k.startswith("signals/") for k in ents)


def test_each_review_is_a_new_file_and_save_refuses_to_overwrite(result_dir, tmp_path):
    from hopperid.review.cli import new_file

    first = new_file(result_dir, "review")
    first.write_bytes(b"x")
    second = new_file(result_dir, "review")
    assert second != first and second.parent == result_dir and second.name.startswith("review-")
    done = hopperid("review", str(result_dir), "--save", str(result_dir / "review.rrd"))
    assert done.returncode == 2 and "exists; pass --force" in done.stderr
    assert (result_dir / "review.rrd").read_bytes() == b"the run's recording"


def test_a_folder_without_review_inputs_is_a_clear_error(tmp_path):
    (tmp_path / "results.json").write_text("{}")
    done = hopperid("review", str(tmp_path))
    assert done.returncode == 2
    assert f"no {INPUTS_FILE} here" in done.stderr and str(tmp_path) in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("rerun") is None, reason="rerun CLI not on PATH")
def test_serve_web_prints_the_url_and_ends_its_server(result_dir):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "hopperid", "review", str(result_dir), "--serve-web"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    try:
        line = proc.stdout.readline().strip()
        assert line.startswith("http://127.0.0.1:") and " " not in line, line
        web = urllib.parse.urlsplit(line).port
        grpc = urllib.parse.urlsplit(urllib.parse.unquote(line.split("url=")[1])).port
        assert _listening(web) and _listening(grpc)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    end = time.monotonic() + 10
    while (_listening(web) or _listening(grpc)) and time.monotonic() < end:
        time.sleep(0.2)
    assert not _listening(web) and not _listening(grpc), "the rerun server outlived hopperid review"
