"""When the model is wrong: the update says so, names what is missing and does not blame the
sensors; when a sensor is wrong, it names the sensor (issue 23).

The "measured" FRFs come from an independent model written in :mod:`tests.updating.independent`
from the paper's equations (checked against ``hopperid.model`` at Table 1 below), with
model-form errors ``hopperid.model`` does not share: a heavier rod, a fertilizer load off the
mass centre, a panel resonance under one sensor axis. Noise: circular complex Gaussian,
``sigma = 1 % |H| + 2e-4 m/s^2/N`` per part, seeded, and that variance given to the update.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.model import assemble, read_model
from hopperid.model.sensors import specific_force_frf
from hopperid.updating import FrfTest, update_model
from tests.updating import independent as ind
from tests.updating.synthetic import CHANNEL_NAMES, HAMMER_DIRECTION, HAMMER_POINT_M, \
    MODEL_PATH, SENSORS, TRUE_SHARED, blamed_channels, nominal_model, references, sensor_map

GRID = np.arange(2.0, 45.0, 0.1)
FREE = list(TRUE_SHARED)
STIFFNESS = [n for n in FREE if ".c" in n]
ROD_MASS_KG = 0.1068                      # Table 1
LOAD_CENTRE_M = (0.0, 0.0, -0.08)          # 8 cm below the hopper's mass centre
#: The bundled loaded model's fill: inertia per kg of a 0.4 x 0.4 x 0.2 m bed [m^2].
LOAD_PER_KG = np.diag([0.0167, 0.0167, 0.0267])


def truth(**changes) -> ind.Truth:
    """The rig of the tests' true shared parameters, with model-form ``changes``."""
    t = TRUE_SHARED
    return ind.Truth({"c_x": t["support.c_x"], "c_y": t["support.c_y"], "c_z": t["support.c_z"],
                      "rod.c": t["rod.c"]},
                     {"b_x": t["support.b_x"], "b_y": t["support.b_y"], "b_z": t["support.b_z"],
                      "rod.b": t["rod.b"]}, **changes)


def measured(rig: ind.Truth, seed: int, channel_factor=None, model=None) -> list[FrfTest]:
    """The magnet and hammer tests of ``rig``: independent FRFs plus noise, with the
    package's declared sensor maps and references (what a setup file gives)."""
    model = nominal_model() if model is None else model
    rng = np.random.default_rng([23, seed])
    sensors = [(p, body == "rod") for body, p in SENSORS]
    forces = {"magnet": ind.magnet_force(),
              "hammer": ind.point_force(HAMMER_POINT_M, HAMMER_DIRECTION)}
    tests = []
    for name, q in forces.items():
        h = ind.frf(rig, GRID, q, sensors)
        for channel, factor in (channel_factor or {}).items():
            h[CHANNEL_NAMES.index(channel)] *= factor(GRID)
        sigma = 0.01 * np.abs(h) + 2e-4
        noise = sigma * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
        tests.append(FrfTest(name, GRID, h + noise, sigma ** 2, references(model)[name],
                             sensor_map(model), channel_names=CHANNEL_NAMES))
    return tests


def update(tests, free=FREE, model=None):
    return update_model(nominal_model() if model is None else model, tests, free,
                        tolerances=True)


def test_the_independent_model_is_the_paper_s():
    # at Table 1 the two derivations agree (the weights' potential, left out here, is all
    # that differs): the tests' model-form errors are the only difference they add
    nominal = nominal_model()
    table = ind.Truth({"c_x": 35e3, "c_y": 35e3, "c_z": 80e3, "rod.c": 5e3},
                      {"b_x": 98.0, "b_y": 67.0, "b_z": 47.0, "rod.b": 1.0})
    sensors = [(p, body == "rod") for body, p in SENSORS]
    for name, q in (("magnet", ind.magnet_force()),
                    ("hammer", ind.point_force(HAMMER_POINT_M, HAMMER_DIRECTION))):
        np.testing.assert_allclose(q, references(nominal)[name][:, 0], atol=1e-12)
        h = specific_force_frf(assemble(nominal), GRID, references(nominal)[name],
                               sensor_map(nominal))
        assert np.max(np.abs(ind.frf(table, GRID, q, sensors) - h)) < 1e-3 * np.max(np.abs(h))


@pytest.fixture(scope="module")
def heavy_rod():
    return update(measured(truth(rod_mass_factor=1.12), 1))


def _projected_gain(j: np.ndarray, r: np.ndarray, k: int) -> float:
    """The first-order drop of freeing column ``k``, from the tall Jacobian: the column's
    part off the others' span by least squares (the reference of ``first_order_gains``)."""
    others = np.delete(j, k, axis=1)
    proj = j[:, k] - others @ np.linalg.lstsq(others, j[:, k], rcond=None)[0]
    return float((proj @ r) ** 2 / (proj @ proj))


def test_the_screen_s_gains_are_the_projected_columns_of_the_tall_jacobian():
    # columns of norms 1e-4 to 1e6 (as ln p, gains and delays), two identical (supports
    # the tests cannot tell apart) and one candidate in the others' span (no drop)
    from hopperid.updating.diagnosis import first_order_gains

    rng = np.random.default_rng(27)
    j = rng.standard_normal((4000, 9)) @ np.diag(10.0 ** np.linspace(-4, 6, 9))
    j[:, 4] = j[:, 3]
    j[:, 8] = j[:, 0] - 2e3 * j[:, 5]
    r = rng.standard_normal(4000) + 0.3 * j[:, 6] / np.linalg.norm(j[:, 6]) * 60
    columns = np.array([1, 6, 7, 8])
    gains = first_order_gains(j.T @ j, j.T @ r, columns)
    for gain, k in zip(gains[:3], columns[:3]):
        others = np.delete(j, [c for c in columns if c != k], axis=1)
        at = int(np.flatnonzero(np.all(others == j[:, [k]], axis=0))[0])
        assert gain == pytest.approx(_projected_gain(others, r, at), rel=1e-9), k
    assert gains[1] > 100 > max(gains[0], gains[2])
    assert gains[3] == 0.0


def test_a_heavier_rod_is_named_not_a_sensor(heavy_rod):
    r = heavy_rod
    assert r.status == "model-incomplete", r.verdict
    assert not blamed_channels(r), r.verdict
    best = r.diagnosis.missing[0]
    assert best.name == "rod.m" and best.value == pytest.approx(1.12 * ROD_MASS_KG, rel=0.02)
    assert "rod.m" in r.verdict and "MODEL INCOMPLETE" in r.verdict


def test_a_heavier_rod_widens_the_std_to_the_error(heavy_rod):
    # rod.c bends 10 % to fit the rod mode with the wrong mass: its std must say so
    e = heavy_rod.parameters["rod.c"]
    assert abs(e.value - TRUE_SHARED["rod.c"]) <= 2 * e.std, e


def test_rod_mass_free_finds_it():
    r = update(measured(truth(rod_mass_factor=1.12), 2), FREE + ["rod.m"])
    m = r.parameters["rod.m"]
    assert m.value == pytest.approx(1.12 * ROD_MASS_KG, rel=0.02)
    assert abs(m.value - 1.12 * ROD_MASS_KG) <= 3 * m.std
    for n in STIFFNESS:
        assert r.parameters[n].value == pytest.approx(TRUE_SHARED[n], rel=0.01), n
    assert r.status == "reconciled" and not blamed_channels(r), r.verdict


def test_a_wrong_sensitivity_and_a_flipped_sign_are_the_sensors():
    # the converse: the model is right, two sensors are not
    r = update(measured(truth(), 3, {"s2.y": lambda f: 0.5, "s4.z": lambda f: -1.0}))
    kinds = {e.channel: e.kind for e in r.exclusions}
    assert kinds == {"s2.y": "sensor-gain", "s4.z": "sensor-sign"}, r.verdict
    assert set(r.flagged_channels) == {"s2.y", "s4.z"}
    assert "sign flipped" in next(e.reason for e in r.exclusions if e.channel == "s4.z")
    for n in STIFFNESS:
        assert r.parameters[n].value == pytest.approx(TRUE_SHARED[n], rel=0.01), n
    assert not r.diagnosis.incomplete


@pytest.mark.slow
def test_a_panel_resonance_is_named_by_channel_and_frequency():
    r = update(measured(truth(), 4, {"s3.x": lambda f: ind.panel(f, 27.0, 0.02)}))
    assert not blamed_channels(r), r.verdict
    panel = [e for e in r.exclusions if e.channel == "s3.x"]
    assert panel and all(e.kind == "local-resonance" for e in panel), r.verdict
    assert abs(panel[0].peak_hz - 27.0) < 0.5 and "s3.x: a resonance near 27" in r.verdict
    for n in STIFFNESS:
        assert r.parameters[n].value == pytest.approx(TRUE_SHARED[n], rel=0.01), n


@pytest.mark.slow
@pytest.mark.parametrize("load_kg", [3.0, 10.0])
def test_a_load_the_model_lacks_is_named(load_kg):
    r = update(measured(truth(loads=((load_kg, LOAD_CENTRE_M, LOAD_PER_KG),)), 5))
    assert r.status != "reconciled", r.verdict
    assert not blamed_channels(r), r.verdict
    assert r.diagnosis.candidates[0].name == "hopper.m", r.diagnosis.candidates
    assert "hopper.m" in r.verdict


@pytest.mark.slow
def test_a_load_as_a_fill_body_is_weighed():
    loaded = read_model(MODEL_PATH.with_name("scaled_hopper_loaded.toml"))
    rig = truth(loads=((8.0, LOAD_CENTRE_M, LOAD_PER_KG),))
    r = update(measured(rig, 6, model=loaded), FREE + ["fill.m"], model=loaded)
    m = r.parameters["fill.m"]
    assert m.value == pytest.approx(8.0, rel=0.02) and abs(m.value - 8.0) <= 3 * m.std, m
    for n in STIFFNESS:
        assert r.parameters[n].value == pytest.approx(TRUE_SHARED[n], rel=0.01), n
    assert not blamed_channels(r), r.verdict


@pytest.mark.slow
def test_stds_cover_the_truth_when_the_model_is_wrong():
    # across seeds and model-form errors (a heavier rod; loads of 3-10 kg the model lacks),
    # with the nominal model: every reported std against the truth
    z = []
    for seed in range(4):
        for rig in (truth(rod_mass_factor=1.12),
                    truth(loads=((3.0 + 2.3 * seed, LOAD_CENTRE_M, LOAD_PER_KG),))):
            r = update(measured(rig, 100 + seed))
            assert r.status != "reconciled", r.verdict
            z += [(r.parameters[n].value - TRUE_SHARED[n]) / r.parameters[n].std for n in FREE]
    z = np.abs(z)
    assert np.mean(z <= 2) >= 0.9 and np.max(z) < 4, np.round(z, 2)


@pytest.mark.slow
def test_a_mass_centre_offset_is_the_model_s():
    # the hopper's true mass centre 3 cm below Table 1's: no parameter of the model moves
    # it, so the update must say the model is incomplete, blame no sensor, and widen the
    # stds to the errors it makes
    r = update(measured(truth(hopper_centre_m=(0.0, 0.0, -0.03)), 7))
    assert r.status == "model-incomplete" and not blamed_channels(r), r.verdict
    for n in FREE:
        assert abs(r.parameters[n].value - TRUE_SHARED[n]) <= 2 * r.parameters[n].std, n
