"""Shared fixtures of the rig tests: the bundled setup and model, the true model's FRFs."""

from pathlib import Path

import numpy as np
import pytest

from hopperid.ingest.setup import load_setup
from hopperid.model import assemble, build_chain, read_model, set_parameters
from hopperid.model.sensors import accelerometer_map, specific_force_frf, stack_maps

DATA = Path(__file__).resolve().parents[2] / "data"
#: A worn rig for the tests: differs from the model file.
TRUE = {"support.c_z": 84e3, "rod.b": 1.5}


@pytest.fixture(scope="session")
def setup():
    return load_setup(DATA / "setup.toml")


@pytest.fixture(scope="session")
def model():
    return read_model(DATA / "models" / "scaled_hopper.toml")


def true_accelerometer_frf(model, setup, true_parameters, frequency_hz, inputs):
    """``specific_force_frf`` of the true model at every setup accelerometer channel."""
    true = set_parameters(model, true_parameters)
    chain = build_chain(true)
    sensors = stack_maps([accelerometer_map(chain, s.body, s.position_m, s.axes, true.gravity_m_s2)
                          for s in setup.sensors])
    return specific_force_frf(assemble(true), frequency_hz, inputs, sensors)


def accelerometers(recording):
    """The accelerometer channels of every Imu stream, stacked ``[channel, sample]``."""
    return np.vstack([s.values[:3] for s in recording.streams if s.message_type.endswith("Imu")])
