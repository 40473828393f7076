"""Synthetic "measured" FRFs from a true model with known parameters and seeded noise.

Built as the rig measures: six triaxial accelerometers (five on the hopper, one on the
rod), the magnet reference on a 1/60 Hz grid over 2-45 Hz and an oblique hammer reference;
complex circular noise of a per-line standard deviation ``rel |H| + floor`` in each of the
real and imaginary parts, and that variance given to the update (as an H1 estimate would).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from hopperid.model import assemble, build_basis, excitation_vector, generalized_force, \
    read_model, set_parameters
from hopperid.model.sensors import accelerometer_map, specific_force_frf, stack_maps
from hopperid.updating.problem import FrfTest

MODEL_PATH = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"

SENSORS = (("hopper", (0.11, 0.26, -0.153)), ("hopper", (0.11, -0.26, -0.153)),
           ("hopper", (-0.11, 0.26, -0.153)), ("hopper", (-0.11, -0.26, -0.153)),
           ("hopper", (0.0, -0.30, 0.10)), ("rod", (0.7383, 0.0, 0.2669)))
HAMMER_POINT_M = (0.10, 0.20, 0.30)
HAMMER_DIRECTION = np.array([0.55, 0.45, -0.70]) / np.linalg.norm([0.55, 0.45, -0.70])

#: The true parameters of the acceptance tests (not the nominal ones).
TRUE_SHARED = {"support.c_x": 33e3, "support.c_y": 36.5e3, "support.c_z": 84e3,
               "support.b_x": 105.0, "support.b_y": 62.0, "support.b_z": 50.0,
               "rod.c": 4.8e3, "rod.b": 1.5}


#: The channels of :func:`sensor_map`, sensor by sensor, x y z (gains and delays are per channel).
CHANNEL_NAMES = tuple(f"{s}.{a}" for s in ("s1", "s2", "s3", "s4", "s5", "rod") for a in "xyz")


def named(test: FrfTest) -> FrfTest:
    """``test`` with its channels named (:data:`CHANNEL_NAMES`)."""
    return replace(test, channel_names=CHANNEL_NAMES)


def nominal_model():
    """The paper's Table 1 model (the starting point of every update)."""
    return read_model(MODEL_PATH)


def sensor_map(model):
    """The 18-channel map of the six triaxial accelerometers."""
    chain = build_basis(model).chain
    return stack_maps([accelerometer_map(chain, body, pos) for body, pos in SENSORS])


def references(model) -> dict[str, np.ndarray]:
    """Generalized-force vectors of the magnet and the hammer, each shape (n, 1)."""
    chain = build_basis(model).chain
    hammer = generalized_force(chain, "hopper", np.array(HAMMER_POINT_M), HAMMER_DIRECTION)
    return {"magnet": excitation_vector(model, chain, "magnet")[:, None],
            "hammer": hammer[:, None]}


def measured(true_model, reference: str, rng: np.random.Generator,
             frequency_hz: np.ndarray | None = None, rel: float = 0.02,
             floor: float = 2e-4) -> FrfTest:
    """One test's noisy FRFs of ``true_model`` (18 channels, one reference)."""
    f = np.arange(2.0, 45.0, 1.0 / 60.0) if frequency_hz is None else frequency_hz
    q = references(true_model)[reference]
    sensors = sensor_map(true_model)
    h = specific_force_frf(assemble(true_model), f, q, sensors)
    sigma = rel * np.abs(h) + floor
    noise = sigma * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    return FrfTest(reference, f, h + noise, sigma ** 2, q, sensors)


def true_model(overrides: dict[str, float] | None = None):
    """The nominal model with the true shared parameters (and ``overrides``) set."""
    return set_parameters(set_parameters(nominal_model(), TRUE_SHARED), overrides or {})


def blamed_channels(result) -> list[str]:
    """The channels an :class:`~hopperid.updating.UpdateResult` blames on their sensors:
    flagged, or left out as a sensor fault."""
    return [*result.flagged_channels, *(e.channel for e in result.exclusions if e.sensor_fault)]
