"""Bad input to identify and update: a clear message (an exception, or exit code 2 and
stderr text from the CLI), and no made-up modes.

Oracle for "no made-up modes": the rig's truth (every reported mode is within 1 % of a true
mode). Logs: :mod:`tests.acceptance.rig_logs`.
"""

from __future__ import annotations

import dataclasses
import warnings

import pytest

from hopperid.cli import main
from hopperid.errors import IdentificationError, ParameterError, StreamError, UpdateError
from hopperid.ingest import read_log, write_log
from hopperid.experiment.identify import identify_logs
from hopperid.experiment.update import update_from_identification
from tests.acceptance.rig_logs import identify, nominal_mode_of, true_modes


def run_cli(capsys, *argv) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


def assert_modes_are_true(identification, truth_modes) -> None:
    for m in identification.modes:
        k = truth_modes.nearest(m.frequency_hz, truth_modes.in_plane)
        assert abs(m.frequency_hz / truth_modes.frequency_hz[k] - 1) <= 0.01, \
            f"made-up mode at {m.frequency_hz:.3f} Hz"


@pytest.fixture(scope="module")
def forceless_log(campaign, tmp_path_factory):
    """The sweep log without its excitation stream (/rig/force)."""
    recording = read_log(campaign.log("sweep"))
    kept = tuple(s for s in recording.streams if s.topic != "/rig/force")
    path = tmp_path_factory.mktemp("bad") / "no_force.mcap"
    write_log(dataclasses.replace(recording, streams=kept), path, format="ros2")
    return path


# ------------------------------------------------------------------ identify

def test_log_without_excitation_stream(campaign, forceless_log):
    with pytest.raises(StreamError, match=r"no excitation stream in .*no_force\.mcap.*magnet \(/rig/force\)"):
        identify_logs([forceless_log], campaign.setups["bundled"], campaign.model)


def test_cli_log_without_excitation_stream(campaign, forceless_log, capsys):
    """Issue 25: the command no longer refuses a log without a force stream; it identifies
    it output-only and says so (the FRF-based identify_logs above still refuses)."""
    code, err = run_cli(capsys, "identify", forceless_log, "--setup", campaign.setup_path("bundled"))
    assert code == 0, err
    assert "note: no excitation stream (magnet (/rig/force), hammer (/rig/hammer))" in err
    assert "identified output-only" in err


def test_band_without_excitation_energy(campaign, capsys):
    code, err = run_cli(capsys, "identify", campaign.log("sweep"), "--setup",
                        campaign.setup_path("bundled"), "--band", "60,80")
    assert code == 2
    assert "no excitation energy" in err and "inside frequency_range_hz=(60.0, 80.0)" in err


def test_narrow_sweep_identified_outside_its_band(campaign):
    with pytest.raises(IdentificationError, match=r"no excitation energy .* inside frequency_range_hz=\(20"):
        identify_logs([campaign.log("narrow_sweep")], campaign.setups["bundled"], campaign.model,
                      band_hz=(20.0, 45.0))


def test_low_coherence_is_reported_and_invents_nothing(campaign):
    identification = identify(campaign, ["noisy_sweep"], setup="noisy")
    assert any("coherence below 0.5" in w for w in identification.warnings)
    assert_modes_are_true(identification, true_modes(campaign.model, campaign.truth("noisy_sweep")))


@pytest.fixture(scope="module")
def one_sensor_identification(campaign):
    return identify(campaign, ["sweep"], setup="one_sensor")


def test_one_sensor_cannot_map_shapes_and_says_so(one_sensor_identification, campaign):
    identification = one_sensor_identification
    assert any("mode shapes not mapped onto the model" in w and "resolve none" in w
               for w in identification.warnings)
    assert all(m.shape is None and m.model_mode is None for m in identification.modes)
    assert_modes_are_true(identification, true_modes(campaign.model, campaign.truth("sweep")))


def test_one_sensor_does_not_call_identified_modes_unidentified(one_sensor_identification, campaign):
    truth_modes = true_modes(campaign.model, campaign.truth("sweep"))
    reasons = {n["model_mode"]: n["reason"] for n in one_sensor_identification.not_observed}
    for m in one_sensor_identification.modes:
        nominal = nominal_mode_of(campaign.model, truth_modes.shapes, truth_modes.nearest(m.frequency_hz))
        assert "not identified" not in reasons.get(nominal, ""), (m.frequency_hz, reasons[nominal])


# ------------------------------------------------------------------ update

def test_unknown_parameter_lists_the_valid_names(campaign, sweep_identification):
    with pytest.raises(ParameterError, match=r"unknown parameter 'support\.c_q'.*valid names: support\.c_x, "):
        update_from_identification(sweep_identification, campaign.model, ["support.c_q"])


def test_cli_unknown_parameter(campaign, capsys, tmp_path):
    code, err = run_cli(capsys, "update", campaign.log("sweep"), "--setup", campaign.setup_path("bundled"),
                        "--free", "support.c_x,rod.k", "--out", tmp_path / "updated.toml")
    assert code == 2
    assert "unknown parameter 'rod.k'" in err and "valid names:" in err and "rod.c" in err
    assert not (tmp_path / "updated.toml").exists()


def test_update_band_outside_the_data(campaign, sweep_identification):
    with pytest.raises(UpdateError, match=r"band 60-90 Hz is outside the data \(2-45 Hz\)"):
        update_from_identification(sweep_identification, campaign.model, ["support.c_x"],
                                   band_hz=(60.0, 90.0))


def test_bounds_not_holding_the_start(campaign, sweep_identification):
    free = [{"name": "support.c_x", "lower": 40e3, "upper": 50e3}]
    with pytest.raises(ParameterError, match=r"bounds \[40000, 50000\] must be positive and hold "
                                             r"the starting value 35000"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            update_from_identification(sweep_identification, campaign.model, free)
