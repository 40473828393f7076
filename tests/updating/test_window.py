"""An exponentially windowed impact FRF is predicted at ``s = 1/tau + i omega``.

Oracle: a time-domain simulation of the hopper struck by a short pulse; force and
accelerometer records multiplied by ``exp(-t/tau)`` and divided in the frequency domain.
"""

import numpy as np

from hopperid.model import assemble, build_basis, simulate
from hopperid.model.lagrange import generalized_force
from hopperid.model.sensors import specific_force
from hopperid.updating.problem import FrfTest, build_problem, linear_model, predict

from tests.updating.synthetic import HAMMER_DIRECTION, HAMMER_POINT_M, nominal_model, sensor_map


def test_windowed_impact_frf_matches_the_prediction_at_shifted_s():
    model = nominal_model()
    basis = build_basis(model)
    lm = assemble(model, basis)
    q_in = generalized_force(basis.chain, "hopper", np.array(HAMMER_POINT_M), HAMMER_DIRECTION)
    sensors = sensor_map(model)
    fs, duration, tau = 1000.0, 8.0, 1.0
    t = np.arange(0, duration, 1 / fs)
    pulse = np.where(t < 0.004, 100 * np.sin(np.pi * t / 0.004), 0.0)    # a 4 ms half-sine
    response = simulate(lm, t, pulse[None], q_in[:, None])
    accel = specific_force(sensors, response.q, response.qdd) - sensors.rest_m_s2[:, None]
    window = np.exp(-t / tau)
    f = np.fft.rfftfreq(t.size, 1 / fs)
    h = np.fft.rfft(accel * window, axis=1) / np.fft.rfft(pulse * window)
    lines = (f >= 3) & (f <= 40)
    test = FrfTest("hammer", f[lines], h[:, None, lines], np.ones((18, 1, lines.sum())),
                   q_in[:, None], sensors, decay_rad_s=1 / tau)
    problem = build_problem(model, [test], ["support.c_z"])
    predicted = predict(linear_model(problem, problem.theta0), problem.tests[0])[0]
    measured = problem.tests[0].H
    # the simulation holds the sampled pulse linearly between samples, which filters it by
    # sinc^2(f / fs) against the samples' DFT (0.5 % at 40 Hz)
    hold = np.sinc(problem.tests[0].frequency_hz / fs)[:, None, None] ** 2
    scale = np.abs(measured).max()
    np.testing.assert_allclose(predicted * hold, measured, atol=1e-3 * scale)
    unwindowed = FrfTest("hammer", f[lines], h[:, None, lines], np.ones((18, 1, lines.sum())),
                         q_in[:, None], sensors)
    plain = build_problem(model, [unwindowed], ["support.c_z"])
    wrong = predict(linear_model(plain, plain.theta0), plain.tests[0])[0]
    assert np.abs(wrong * hold - measured).max() > 50 * np.abs(predicted * hold - measured).max()
