"""Issue 25 acceptance: output-only identification of the running hopper on the virtual rig.

The rig's operating test (``hopperid simulate --test operating``: the magnet's lines at
7.96, 15.92 and 23.88 Hz, the flow's random force at the outlet, accelerometers only, no
force stream) of the worn rig :data:`~tests.acceptance.rig_logs.TRUE`, identified by
``hopperid identify LOG --setup S --json`` (output-only automatically: the log has no
excitation stream). Oracle: the rig's truth (the true model's modes).

- slow: 300 s at 200 Hz, at least 6 of the 7 modes with f within 0.5 % and damping within
  20 %, the three lines under ``harmonics``, none as a mode, no spurious mode;
- default suite: 120 s, the lines apart and the lightly damped modes within 1 %;
- slow: the same 300 s log as a pipeline test (``hopperid run``, item 5): the same bar in
  results.json, the update by the modal fit (the free stiffnesses within 4 std of the rig's).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hopperid.cli import main
from tests.acceptance.rig_logs import TRUE, true_modes

LINES_HZ = np.array([1, 2, 3]) * 50 / (2 * np.pi)


_DOCUMENTS: dict[str, dict] = {}


def _identified(campaign, name: str, capsys) -> dict:
    """``hopperid identify LOG --setup S --json`` of a campaign log (once per session)."""
    if name in _DOCUMENTS:
        return _DOCUMENTS[name]
    log = campaign.log(name)
    code = main(["identify", str(log), "--setup", str(campaign.setup_path("bundled")), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "identified output-only" in out.err
    return _DOCUMENTS.setdefault(name, json.loads(out.out))


def _matched(doc: dict, truth) -> list[tuple[int, float, float]]:
    """(true mode, relative f error, relative damping error) of each identified mode."""
    out = []
    for mode in doc["modes"]:
        k = truth.nearest(mode["frequency_hz"])
        out.append((k, mode["frequency_hz"] / truth.frequency_hz[k] - 1,
                    mode["damping_ratio"] / truth.damping_ratio[k] - 1))
    return out


def _lines_apart(doc: dict) -> None:
    found = np.array([h["frequency_hz"] for h in doc["harmonics"]])
    assert found.size == 3, doc["harmonics"]
    np.testing.assert_allclose(found, LINES_HZ, rtol=1e-4)
    assert [h["multiple"] for h in doc["harmonics"]] == [1, 2, 3]
    modes = np.array([m["frequency_hz"] for m in doc["modes"]])
    assert not np.any(np.abs(modes[:, None] / LINES_HZ[None, :] - 1) < 0.003), modes


def test_short_operating_log_lines_apart_and_light_modes(campaign, capsys):
    doc = _identified(campaign, "short_operating", capsys)
    truth = true_modes(campaign.model, campaign.truth("short_operating"))
    _lines_apart(doc)
    assert doc["output_only"] and "undetermined" in doc["mass_scale"]
    matched = _matched(doc, truth)
    light = {k: df for k, df, _ in matched if truth.damping_ratio[k] < 0.07}
    assert {0, 1, 4, 6} <= set(light), matched          # 1.5 %, 4.9 %, 3.3 %, 2.2 % damped
    assert all(abs(df) < 0.01 for df in light.values()), light
    assert all(m["mac"] is None or m["mac"] > 0.9 for m in doc["modes"])


@pytest.mark.slow
def test_operating_log_acceptance(campaign, capsys):
    doc = _identified(campaign, "operating", capsys)
    truth = true_modes(campaign.model, campaign.truth("operating"))
    _lines_apart(doc)
    matched = _matched(doc, truth)
    good = {k for k, df, dz in matched if abs(df) < 0.005 and abs(dz) < 0.2}
    assert len(good) >= 6, matched
    assert len({k for k, _, _ in matched}) == len(matched), matched     # no spurious mode
    assert all(abs(df) < 0.03 for _, df, _ in matched), matched


def test_update_from_the_operational_modes(campaign, capsys, tmp_path):
    """``hopperid update --from-modes``: the worn rig's stiffnesses from the output-only
    modes of the short log, within 4 std of the truth; the mass scale undetermined."""
    doc = _identified(campaign, "short_operating", capsys)
    results = tmp_path / "results.json"
    results.write_text(json.dumps(doc), encoding="utf-8")
    free = ["support.c_x", "support.c_y", "support.c_z", "rod.c"]
    code = main(["update", "--from-modes", str(results), "--setup",
                 str(campaign.setup_path("bundled")), "--free", ",".join(free),
                 "--out", str(tmp_path / "updated.toml"), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    fit = json.loads(out.out)
    assert "mass scale is not determined" in fit["undetermined"][0]
    for name in free:
        p = fit["parameters"][name]
        assert p["determined"] and abs(p["value"] - TRUE[name]) < 4 * p["std"], (name, p)
    assert (tmp_path / "updated.toml").exists()


def test_logs_with_and_without_a_force_stream_are_not_mixed(campaign, capsys):
    code = main(["identify", str(campaign.log("sweep")), str(campaign.log("short_operating")),
                 "--setup", str(campaign.setup_path("bundled"))])
    err = capsys.readouterr().err
    assert code == 2
    assert "short_operating.mcap hold no excitation stream" in err and "--output-only" in err


@pytest.mark.slow
def test_operating_log_acceptance_through_the_pipeline(campaign, tmp_path):
    """``hopperid run`` of a pipeline file whose one log is the 300 s operating test."""
    from hopperid.pipeline.run import run

    setup = campaign.setup_path("bundled")
    free = ["support.c_x", "support.c_y", "support.c_z", "rod.c"]
    path = tmp_path / "pipeline.toml"
    path.write_text(f"""[pipeline]\nname = "running"\nsetup = "{setup.as_posix()}"
logs = ["{campaign.log('operating').as_posix()}"]\nout = "results"
[update]\nfree = {json.dumps(free)}\n[review]\nenabled = false\n""", encoding="utf-8")
    outcome = run(path, plots=False, use_cache=False)
    doc = outcome.result.document
    assert doc["identify"]["output_only"] and outcome.warnings == ()
    _lines_apart(doc)
    matched = _matched(doc, true_modes(campaign.model, campaign.truth("operating")))
    assert len({k for k, df, dz in matched if abs(df) < 0.005 and abs(dz) < 0.2}) >= 6, matched
    assert len({k for k, _, _ in matched}) == len(matched), matched     # no spurious mode
    for name in free:
        p = doc["update"]["parameters"][name]
        assert abs(p["value"] - TRUE[name]) < 4 * p["std"], (name, p)
