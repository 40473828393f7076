"""Lab faults of the virtual rig against closed forms: a sensitivity error scales a channel,
a DAQ delay is a linear phase, a panel resonance is the base-excited SDOF's transmissibility,
a mounting offset is the rigid-body kinematics at the true position."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.model import build_chain
from hopperid.model.kinematics import point_jacobian
from hopperid.rig.sensors import LabFaults, PanelResonance, random_lab_faults
from hopperid.rig.simulate import RigOptions, simulate_test
from hopperid.rig.truth import read_truth, write_truth
from tests.rig.conftest import TRUE

RATE = 200.0


def _run(model, setup, faults=LabFaults()):
    return simulate_test(model, setup, "chirp", duration_s=20.0, rate_hz=RATE, seed=3,
                         true_parameters=TRUE, options=RigOptions(ideal=True, faults=faults))


@pytest.fixture(scope="module")
def clean(model, setup):
    return _run(model, setup)[0]


def _channel(recording, topic, k):
    values = next(s for s in recording.streams if s.topic == topic).values[k]
    return values - values[0]


def _ratio(faulty, clean, band=(5.0, 40.0)):
    f = np.fft.rfftfreq(faulty.size, 1 / RATE)
    keep = (f > band[0]) & (f < band[1])
    return f[keep], np.fft.rfft(faulty)[keep] / np.fft.rfft(clean)[keep]


def test_sensitivity_scales_the_channel(model, setup, clean):
    faulty = _run(model, setup, LabFaults(sensitivity={"s2.y": 1.02}))[0]
    a, b = _channel(faulty, "/rig/imu/s2", 1), _channel(clean, "/rig/imu/s2", 1)
    assert np.allclose(a, 1.02 * b, atol=1e-9 * np.abs(b).max())
    assert np.array_equal(_channel(faulty, "/rig/imu/s2", 0), _channel(clean, "/rig/imu/s2", 0))


def test_a_sensor_mounted_backwards_reads_with_its_sign_flipped(model, setup, clean):
    faulty = _run(model, setup, LabFaults(sensitivity={"s4.z": -1.0}))[0]
    a, b = _channel(faulty, "/rig/imu/s4", 2), _channel(clean, "/rig/imu/s4", 2)
    assert np.allclose(a, -b, atol=1e-9 * np.abs(b).max())
    with pytest.raises(ValueError, match="finite and non-zero"):
        LabFaults(sensitivity={"s4.z": 0.0})


def test_delay_is_a_linear_phase(model, setup, clean):
    delay = 0.2e-3
    faulty = _run(model, setup, LabFaults(delays_s={"s1": delay}))[0]
    f, ratio = _ratio(_channel(faulty, "/rig/imu/s1", 0), _channel(clean, "/rig/imu/s1", 0))
    expected = np.exp(-2j * np.pi * f * delay)
    assert np.median(np.abs(ratio - expected)) < 1e-3


def test_panel_is_the_base_excited_sdof(model, setup, clean):
    panel = PanelResonance("s3.z", 30.0, 0.03)
    faulty = _run(model, setup, LabFaults(panel=panel))[0]
    f, ratio = _ratio(_channel(faulty, "/rig/imu/s3", 2), _channel(clean, "/rig/imu/s3", 2))
    w, s = 2 * np.pi * panel.frequency_hz, 2j * np.pi * f
    expected = (2 * 0.03 * w * s + w * w) / (s * s + 2 * 0.03 * w * s + w * w)
    assert np.median(np.abs(ratio / expected - 1)) < 0.01
    assert np.max(np.abs(ratio)) > 10          # the resonance is in the data
    assert np.array_equal(_channel(faulty, "/rig/imu/s3", 1), _channel(clean, "/rig/imu/s3", 1))


def test_mounting_offset_moves_the_sensor(model, setup, clean):
    offset = (0.003, -0.002, 0.004)
    moved = [s for s in setup.sensors if s.name == "s4"][0]
    faulty = _run(model, setup, LabFaults(position_offsets_m={"s4": offset}))[0]
    chain = build_chain(model)
    delta = (point_jacobian(chain, "hopper", np.add(moved.position_m, offset))
             - point_jacobian(chain, "hopper", np.array(moved.position_m)))
    assert np.abs(delta).max() > 1e-3          # the offset matters through the rotations
    diff = _channel(faulty, "/rig/imu/s4", 0) - _channel(clean, "/rig/imu/s4", 0)
    assert np.abs(diff).max() > 1e-4 * np.abs(_channel(clean, "/rig/imu/s4", 0)).max()


def test_faults_recorded_in_the_truth(model, setup, tmp_path):
    faults = random_lab_faults({"s1": 3, "s2": 3}, seed=4, panel=PanelResonance("s1.z", 41.0))
    _, truth = _run(model, setup, faults)
    path = tmp_path / "log.mcap"
    write_truth(truth, path)
    back = read_truth(path).faults
    assert back["sensitivity"] == faults.sensitivity
    assert back["delays_s"] == faults.delays_s
    assert [tuple(v) for v in back["position_offsets_m"].values()] == list(faults.position_offsets_m.values())
    assert back["panel"] == {"channel": "s1.z", "frequency_hz": 41.0, "damping_ratio": 0.02}
    assert all(0 <= d <= 0.25e-3 for d in faults.delays_s.values())
