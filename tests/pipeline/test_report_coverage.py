"""The report's coverage plot: (updated - true) / std per parameter, from the truth sidecar
beside a virtual-rig log; nothing for lab data."""

import json

from hopperid.figures.plots import plot_coverage
from hopperid.figures.report import true_parameters


def test_coverage_plot_from_the_truth_sidecar(tmp_path):
    log = tmp_path / "sweep.mcap"
    log.write_bytes(b"")
    (tmp_path / "sweep.truth.json").write_text(json.dumps({"true_parameters": {"rod.c": 4800.0}}))
    doc = {"inputs": {"logs": [{"path": str(log)}]}}
    true = true_parameters(doc)
    assert true == {"rod.c": 4800.0}
    params = {"rod.c": {"value": 4810.0, "std": 4.0}, "rod.b": {"value": 1.5, "std": 0.01}}
    path = plot_coverage(params, true, tmp_path / "coverage.png")
    assert path is not None and path.stat().st_size > 1000
    assert plot_coverage(params, {}, tmp_path / "none.png") is None
    assert true_parameters({"inputs": {"logs": [{"path": str(tmp_path / "lab.mcap")}]}}) == {}
