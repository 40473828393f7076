"""The rig's operating test (issue 25): the machine running, accelerometers only.

Oracles: the drive's own definition (lines at 1, 2, 3 x the model file's 50 rad/s, no
force stream), the kurtosis of a sine (1.5) in the rod channel's band around each line,
and the flow's force being Gaussian (the response away from the lines: kurtosis 3).
"""

import numpy as np
import pytest

from hopperid.modal.harmonics import bandpassed_kurtosis
from hopperid.rig.simulate import RigOptions, simulate_test


@pytest.fixture(scope="module")
def operating(model, setup):
    return simulate_test(model, setup, "operating", duration_s=60.0, rate_hz=200.0, seed=3)


def test_accelerometers_only_and_the_lines_of_the_drive(operating, setup):
    recording, truth = operating
    assert set(recording.topics) == {s.topic for s in setup.sensors}
    np.testing.assert_allclose(truth.excitation["harmonics_hz"], np.array([1, 2, 3]) * 50 / (2 * np.pi))
    assert truth.excitation["flow_band_hz"] == (2.0, 80.0)
    rod = next(s for s in recording.streams if s.topic == "/rig/imu/rod")
    x = rod.values[[rod.channels.index("linear_acceleration.x")]]
    for f in truth.excitation["harmonics_hz"]:
        assert bandpassed_kurtosis(x - x.mean(), 200.0, f, 0.05)[0] < 1.8
    assert bandpassed_kurtosis(x - x.mean(), 200.0, 45.0, 10.0)[0] == pytest.approx(3.0, abs=0.45)


def test_operating_frequency_option_and_its_check(model, setup):
    _, truth = simulate_test(model, setup, "operating", duration_s=5.0, rate_hz=200.0,
                             options=RigOptions(operating_hz=9.0))
    assert truth.excitation["operating_hz"] == 9.0
    with pytest.raises(ValueError, match="operating_hz=-1"):
        simulate_test(model, setup, "operating", duration_s=5.0, rate_hz=200.0,
                      options=RigOptions(operating_hz=-1.0))


def test_simulate_command_writes_an_operating_log(tmp_path, capsys):
    from hopperid.cli import main
    from hopperid.ingest import read_log
    from hopperid.rig import read_truth
    from tests.rig.conftest import DATA

    out = tmp_path / "running.mcap"
    assert main(["simulate", str(DATA / "models" / "scaled_hopper.toml"), "--setup",
                 str(DATA / "setup.toml"), "--test", "operating", "--duration-s", "5",
                 "--rate-hz", "100", "--band", "2,30", "--operating-hz", "9",
                 "--out", str(out)]) == 0
    assert "operating test, 5 s at 100 Hz" in capsys.readouterr().out
    truth = read_truth(out)
    assert truth.excitation["operating_hz"] == 9.0
    assert "/rig/force" not in read_log(out).topics
