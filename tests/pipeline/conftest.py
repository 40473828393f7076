"""Fixtures: a small pipeline project on disk (setup, model, fake logs, pipeline file), and
the bundled pipeline run once with the real stages."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.pipeline.standin import write_fake_log

BUNDLED = Path(__file__).parents[2] / "pipelines" / "scaled_hopper.toml"


@pytest.fixture(scope="session")
def bundled_run(tmp_path_factory):
    """``run`` of pipelines/scaled_hopper.toml with the real stages (no plots), once."""
    from hopperid.pipeline.run import run

    return run(BUNDLED, tmp_path_factory.mktemp("bundled") / "results", plots=False)

PIPELINE = """
[pipeline]
name = "test_hopper"
setup = "setup.toml"
logs = ["logs/sweep.json", "logs/hammer.json"]
out = "results"
[frf]
band_hz = [2.0, 45.0]
[margins]
operating_hz = 7.957747
required_ratio = 0.15
[review]
enabled = {review}
"""


def write_project(root: Path, extra: str = "", review: bool = False) -> Path:
    """Write setup.toml, model.toml, two fake logs and pipeline.toml under ``root``."""
    (root / "logs").mkdir(parents=True, exist_ok=True)
    (root / "model.toml").write_text("[model]\nname = 'stand-in'\n")
    (root / "setup.toml").write_text('[rig]\nmodel = "model.toml"\n')
    write_fake_log(root / "logs" / "sweep.json", 1.0, 1)
    write_fake_log(root / "logs" / "hammer.json", 1.0, 2)
    path = root / "pipeline.toml"
    path.write_text(PIPELINE.format(review=str(review).lower()) + extra)
    return path


def write_campaign(root: Path, scales: list[float], broken: int | None = None,
                   work: int = 0) -> Path:
    """A project whose campaign has one folder per scale (``broken``: that test's log is junk)."""
    path = write_project(root, extra='[campaign]\ntests = "campaign/*/"\nlogs = ["*.json"]\n')
    for i, s in enumerate(scales):
        folder = root / "campaign" / f"test{i:03d}"
        folder.mkdir(parents=True, exist_ok=True)
        log = write_fake_log(folder / "sweep.json", s, i, work)
        if i == broken:
            log.write_bytes(b"\x00\x01 not a log")
    return path


@pytest.fixture
def project(tmp_path: Path) -> Path:
    return write_project(tmp_path)
