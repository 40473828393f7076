"""Fixtures: small pipeline projects on disk that the real stages run on, kept fast.

- :func:`write_project`: the bundled setup and model (copied beside the pipeline file) and
  the bundled hammer log (by its path in data/, so its decoded form is cached once); the
  update frees the three support stiffnesses only (the costly part of a run is the update).
- :func:`write_campaign`: one folder per test, each with a hammer log of the virtual rig
  whose supports are scaled by a known factor (simulated once with a fixed seed and kept
  in the rig-log cache, as the acceptance logs: ``tests/acceptance/rig_logs.py``).
- :func:`stages_once`: the real ``process_test``, computed once per distinct input (the
  pipeline's own cache key: log, setup and model contents and paths, settings, source).
  The fixtures write projects at fixed paths of the session, so the tests that share
  inputs share one computation; each test still gets fresh files.
"""

from __future__ import annotations

import copy
import shutil
from pathlib import Path

import pytest

from hopperid.pipeline.cache import cache_key
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings
from hopperid.pipeline.stages import process_test as real_process_test

REPO = Path(__file__).parents[2]
BUNDLED = REPO / "pipelines" / "scaled_hopper.toml"
DATA = REPO / "data"
HAMMER = DATA / "logs" / "hammer.mcap"
CHIRP = DATA / "logs" / "chirp.mcap"
#: Support stiffness factors of the campaign's tests (test002's log is broken on purpose).
SCALES = (1.0, 0.92, 0.84, 0.76, 0.68, 0.6)
BROKEN = 2

_RESULTS: dict[str, TestResult] = {}


def stages_once(settings: PipelineSettings, logs: list[Path]) -> TestResult:
    """:func:`hopperid.pipeline.stages.process_test`, once per cache key (a copy each call)."""
    key = cache_key(settings, logs)
    if key not in _RESULTS:
        _RESULTS[key] = real_process_test(settings, logs)
    return copy.deepcopy(_RESULTS[key])


@pytest.fixture(scope="session")
def bundled_run(tmp_path_factory):
    """``run`` of pipelines/scaled_hopper.toml with the real stages (no plots), once."""
    from hopperid.pipeline.run import run

    return run(BUNDLED, tmp_path_factory.mktemp("bundled") / "results", plots=False)


PIPELINE = """
[pipeline]
name = "test_hopper"
setup = "setup.toml"
logs = ["{log}"]
out = "results"
[frf]
band_hz = [2.0, 45.0]
[update]
free = ["support.c_x", "support.c_y", "support.c_z"]
[margins]
operating_hz = 7.957747
required_ratio = 0.15
[review]
enabled = {review}
"""


def model_text() -> str:
    """The bundled model file's text."""
    return (DATA / "models" / "scaled_hopper.toml").read_text(encoding="utf-8")


def write_project(root: Path, extra: str = "", review: bool = False, log: Path = HAMMER) -> Path:
    """Write setup.toml, model.toml and pipeline.toml (one test: ``log``) under ``root``."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "model.toml").write_text(model_text(), encoding="utf-8")
    setup = (DATA / "setup.toml").read_text(encoding="utf-8")
    (root / "setup.toml").write_text(setup.replace('"models/scaled_hopper.toml"', '"model.toml"'),
                                     encoding="utf-8")
    path = root / "pipeline.toml"
    path.write_text(PIPELINE.format(review=str(review).lower(), log=log.as_posix()) + extra,
                    encoding="utf-8")
    return path


def fresh(base: Path, name: str) -> Path:
    """An empty folder ``base/name`` (emptied if a test before left it)."""
    folder = base / name
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    return folder


@pytest.fixture(scope="session")
def rig_campaign(tmp_path_factory):
    """The virtual rig's logs, simulated on first use (``Campaign.log(name)``)."""
    from tests.acceptance.rig_logs import Campaign

    return Campaign(tmp_path_factory.mktemp("rig"))


def campaign_log(rig, scale: float, seed: int) -> Path:
    """A 50 s hammer test of the worn rig with its support stiffnesses times ``scale``."""
    from hopperid.rig.simulate import RigOptions
    from tests.acceptance.rig_logs import LOGS, TRUE, LogSpec

    true = {**TRUE, **{k: scale * TRUE[k] for k in ("support.c_x", "support.c_y", "support.c_z")}}
    name = f"campaign_hammer_{scale:g}_{seed}"
    LOGS.setdefault(name, LogSpec("hammer", seed, true, duration_s=50.0,
                                  options=RigOptions(oversample=2)))
    return rig.log(name)


def write_campaign(root: Path, rig, scales=SCALES, broken: int | None = BROKEN) -> Path:
    """A project whose campaign has one folder per scale (``broken``: that test's log is
    junk; every log is junk when ``rig`` is None: a campaign's layout, not its data)."""
    path = write_project(root, extra='[campaign]\ntests = "campaign/*/"\nlogs = ["*.mcap"]\n')
    for i, s in enumerate(scales):
        folder = root / "campaign" / f"test{i:03d}"
        folder.mkdir(parents=True, exist_ok=True)
        log = folder / "hammer.mcap"
        if i == broken or rig is None:
            log.write_bytes(b"\x00\x01 not a log")
        else:
            shutil.copyfile(campaign_log(rig, s, 100 + i), log)
    return path


def fixed_project(tmp_path_factory) -> Path:
    """A fresh project, always at the same path (so that runs on it share one computation)."""
    return write_project(fresh(tmp_path_factory.getbasetemp(), "project"))


@pytest.fixture
def project(tmp_path_factory) -> Path:
    """:func:`fixed_project`, written afresh for the test."""
    return fixed_project(tmp_path_factory)


@pytest.fixture(scope="session")
def plotted(tmp_path_factory):
    """The project run without plots, then again with them (one computation, one drawing),
    into a folder outside the project: ``(first, second)`` outcomes."""
    from hopperid.pipeline.run import run

    path = fixed_project(tmp_path_factory)
    out = fresh(tmp_path_factory.getbasetemp(), "plotted")
    return run(path, out, process=stages_once, plots=False), run(path, out, process=stages_once)


@pytest.fixture
def campaign_layout(tmp_path) -> Path:
    """A campaign project's folders and files (:data:`SCALES`) without the rig's logs."""
    return write_campaign(tmp_path / "layout", None)


@pytest.fixture
def campaign_project(tmp_path_factory, rig_campaign) -> Path:
    """A fresh campaign project (:data:`SCALES`, test002 broken), always at the same path."""
    root = tmp_path_factory.getbasetemp() / "campaign_project"
    if not (root / "campaign").is_dir():           # the logs are kept: only inputs
        write_campaign(fresh(root.parent, root.name), rig_campaign)
    for child in root.iterdir():
        if child.name not in ("campaign", "pipeline.toml", "setup.toml", "model.toml"):
            shutil.rmtree(child) if child.is_dir() else child.unlink()
    return write_project(root, extra='[campaign]\ntests = "campaign/*/"\nlogs = ["*.mcap"]\n')
