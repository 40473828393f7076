"""Kill ``hopperid run`` (SIGKILL) at random moments, then re-run: one consistent set.

Two pipelines share one output folder; pipeline B is killed at a random moment, then A is
run to completion. The folder must then hold exactly A's outputs, each with the hash its
marker records, and nothing of B's (the bug of issue 12: B killed just after results.json
was rewritten, A's re-run trusted the mixed folder). The runs use the real stages on the
bundled hammer log (``tests/pipeline/conftest.py``).
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hopperid.pipeline.cache import file_sha256
from hopperid.pipeline.outputs import OUTPUTS_MARKER
from tests.pipeline.conftest import fixed_project, fresh, stages_once, write_project

#: The pipeline tests' worker (tests/conftest.py): they share its memo of the stages.
pytestmark = pytest.mark.xdist_group("pipeline")

ROOT = Path(__file__).resolve().parents[2]


def _start(pipeline: Path, out: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-m", "hopperid", "run", str(pipeline), "--out",
                             str(out), "--quiet"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _projects(root: Path) -> tuple[Path, Path]:
    a = write_project(fresh(root, "a"))
    b = write_project(fresh(root, "b"))
    b.write_text(b.read_text().replace('name = "test_hopper"', 'name = "other_hopper"'))
    return a, b


def assert_one_consistent_set(out: Path, name: str) -> None:
    """The marker is complete, every file has its hash, no other output, the right run."""
    marker = json.loads((out / OUTPUTS_MARKER).read_text())
    assert marker["state"] == "complete"
    for rel, digest in marker["sha256"].items():
        assert file_sha256(out / rel) == digest, rel
    present = {p.name for p in out.iterdir()} - {OUTPUTS_MARKER, ".cache"}
    assert present == set(marker["files"].values())
    document = json.loads((out / "results.json").read_text())
    assert document["pipeline"]["name"] == name
    assert f"{name}" in (out / "report.md").read_text()


def _kill_then_rerun(tmp_path: Path, seed: int, full_s: float) -> None:
    a, b = _projects(tmp_path / f"k{seed}")
    out = tmp_path / f"k{seed}" / "out"
    assert _start(a, out).wait() == 0
    proc = _start(b, out)
    time.sleep(random.Random(seed).uniform(0.0, full_s))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rerun = _start(a, out)
    assert rerun.wait() == 0, rerun.stderr.read().decode()
    assert_one_consistent_set(out, "test_hopper")


@pytest.fixture(scope="module")
def full_run_s(tmp_path_factory) -> float:
    """How long one run takes here (the kill moments are drawn within it)."""
    a, _ = _projects(tmp_path_factory.mktemp("timing"))
    start = time.perf_counter()
    assert _start(a, a.parent / "out").wait() == 0
    return time.perf_counter() - start


class Killed(BaseException):
    """Stands for SIGKILL inside the process (not caught by ``except Exception``)."""


@pytest.mark.slow
def test_interrupted_at_every_file_operation_then_rerun(tmp_path, tmp_path_factory, monkeypatch):
    """Stop pipeline B at its k-th ``os.replace`` (cache entry, results files, staged files
    moved into place, marker), for every k, then re-run A."""
    import hopperid.pipeline.outputs as outputs
    from hopperid.pipeline.run import run

    process_test = stages_once
    a = fixed_project(tmp_path_factory)     # the pipeline tests' project: computed once
    b = _projects(tmp_path_factory.getbasetemp() / "kill")[1]
    out = tmp_path / "out"
    run(a, out, process=process_test, plots=False)
    real_replace = os.replace
    k = 0
    while True:
        calls = [0]

        def replace(src, dst, _k=k):
            calls[0] += 1
            if calls[0] > _k:
                raise Killed
            real_replace(src, dst)

        monkeypatch.setattr(outputs.os, "replace", replace)
        try:
            run(b, out, process=process_test, plots=False)
            finished = True
        except Killed:
            finished = False
        monkeypatch.setattr(outputs.os, "replace", real_replace)
        run(a, out, process=process_test, plots=False)
        assert_one_consistent_set(out, "test_hopper")
        if finished:
            break
        k += 1
    assert k > 5      # the set has many files: every step between them was tried


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1))
def test_killed_run_then_rerun_leaves_one_consistent_set(tmp_path, full_run_s, seed):
    _kill_then_rerun(tmp_path, seed, full_run_s)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 21))
def test_killed_run_many_moments(tmp_path, full_run_s, seed):
    _kill_then_rerun(tmp_path, seed, full_run_s)
