"""Analytic invariants of the hopper model: matrix properties, FRFs, time responses."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hopperid.model import (assemble, build_chain, coordinate_outputs, excitation_vector, frf,
                            harmonic_response, point_outputs, read_model, simulate,
                            to_statespace)
from hopperid.model.modes import PAPER_OPERATING_HZ

MODEL = Path(__file__).parents[2] / "data" / "models" / "scaled_hopper.toml"


@pytest.fixture(scope="module")
def hopper():
    model = read_model(MODEL)
    return model, assemble(model), build_chain(model)


def test_mass_and_stiffness_symmetric_positive_definite(hopper):
    _, lm, _ = hopper
    for mat in (lm.M, lm.C):
        np.testing.assert_allclose(mat, mat.T, atol=1e-12 * np.abs(mat).max())
        assert np.linalg.eigvalsh(mat).min() > 0


def test_damping_symmetric_positive_semidefinite(hopper):
    _, lm, _ = hopper
    np.testing.assert_allclose(lm.B, lm.B.T)
    assert np.linalg.eigvalsh(lm.B).min() >= -1e-9 * np.abs(lm.B).max()


def test_magnet_generalized_force_is_on_x2_alone(hopper):
    # the paper's eq. 20: Q = [0 0 0 0 0 0 Q_F]
    model, _, chain = hopper
    np.testing.assert_allclose(excitation_vector(model, chain, "magnet"), np.eye(7)[6],
                               atol=1e-15)


def test_mass_matrix_holds_total_mass_in_translation(hopper):
    model, lm, _ = hopper
    total = sum(b.mass_kg for b in model.bodies)
    np.testing.assert_allclose(np.diag(lm.M)[:3], total)


def test_modal_superposition_equals_direct_solve(hopper):
    model, lm, chain = hopper
    f = np.linspace(0.0, 60.0, 1201)
    inputs = np.column_stack([excitation_vector(model, chain, "magnet"),
                              chain and point_outputs(chain, "hopper", [0.1, 0.2, 0.3]).T[:, 1]])
    outputs = np.vstack([point_outputs(chain, "hopper", [0.11, 0.26, -0.153]),
                         coordinate_outputs(lm)])
    for kind in ("receptance", "mobility", "accelerance"):
        direct = frf(lm, f, inputs, outputs, kind=kind, method="direct")
        modal = frf(lm, f, inputs, outputs, kind=kind, method="modal")
        scale = np.abs(direct).max()
        np.testing.assert_allclose(modal, direct, atol=1e-9 * scale)


def test_receptance_is_reciprocal(hopper):
    _, lm, _ = hopper
    h = frf(lm, np.array([3.0, 7.96, 15.0]), np.eye(7))
    np.testing.assert_allclose(h, np.transpose(h, (1, 0, 2)), atol=1e-12 * np.abs(h).max())


def test_forced_steady_state_at_operating_frequency_matches_frf(hopper):
    model, lm, chain = hopper
    fs, f0 = 2000.0, PAPER_OPERATING_HZ
    t = np.arange(0, 30.0, 1 / fs)
    q_in = excitation_vector(model, chain, "magnet")
    force = 50.0 * np.sin(2 * np.pi * f0 * t)[None]  # the paper's F = 50 sin(50 t)
    response = simulate(lm, t, force, q_in)
    h = frf(lm, [f0], q_in, method="direct")[:, 0, 0]
    tail = t > 25.0  # the slowest mode (5.95 Hz, 1.6 %) decays by e^-14 by then
    basis = np.column_stack([np.sin(2 * np.pi * f0 * t[tail]), np.cos(2 * np.pi * f0 * t[tail])])
    coef = np.linalg.lstsq(basis, response.q[:, tail].T, rcond=None)[0]
    amplitude = np.hypot(coef[0], coef[1])
    big = np.abs(h) > 1e-3 * np.abs(h).max()
    # a first-order hold passes a sampled sine with gain sinc^2(f h) ~ 1 - (omega h)^2 / 12
    hold_error = (2 * np.pi * f0 / fs) ** 2 / 12  # 5.2e-5 at 2 kHz
    np.testing.assert_allclose(amplitude[big], 50 * np.abs(h[big]), rtol=2 * hold_error)
    steady = harmonic_response(lm, f0, 50 * q_in, t[tail])
    np.testing.assert_allclose(response.q[:, tail], steady,
                               atol=2 * hold_error * np.abs(steady).max())


def test_time_response_agrees_with_an_ode_solver(hopper):
    _, lm, _ = hopper
    fs = 1000.0
    t = np.arange(0, 1.5, 1 / fs)
    q_in = np.eye(7)[:, [0, 6]]
    force = np.vstack([30 * np.sin(2 * np.pi * 4 * t), 10 * np.cos(2 * np.pi * 21 * t)])
    q0 = np.array([1e-3, -2e-3, 5e-4, 1e-3, -1e-3, 2e-3, 1e-3])
    qd0 = np.array([0.01, 0, -0.02, 0, 0.03, 0, 0.05])
    response = simulate(lm, t, force, q_in, q0, qd0)
    m_inv = np.linalg.inv(lm.M)

    def rhs(time, x):
        u = np.array([30 * np.sin(2 * np.pi * 4 * time), 10 * np.cos(2 * np.pi * 21 * time)])
        return np.concatenate([x[7:], m_inv @ (q_in @ u - lm.B @ x[7:] - lm.C @ x[:7])])

    ode = solve_ivp(rhs, (0, t[-1]), np.concatenate([q0, qd0]), t_eval=t, rtol=1e-10,
                    atol=1e-13, method="DOP853")
    # first-order hold of a sampled sine: error O((omega h)^2 / 12) of the force amplitude
    np.testing.assert_allclose(response.q, ode.y[:7], atol=2e-3 * np.abs(ode.y[:7]).max())
    free = simulate(lm, t, q0=q0, qd0=qd0)
    ode_free = solve_ivp(lambda s, x: np.concatenate(
        [x[7:], m_inv @ (-lm.B @ x[7:] - lm.C @ x[:7])]), (0, t[-1]), np.concatenate([q0, qd0]),
        t_eval=t, rtol=1e-11, atol=1e-14, method="DOP853")
    np.testing.assert_allclose(free.q, ode_free.y[:7], atol=1e-7 * np.abs(q0).max())
    np.testing.assert_allclose(free.qd, ode_free.y[7:], atol=1e-6 * np.abs(qd0).max())


def test_statespace_export_has_names_and_matches_frf(hopper):
    model, lm, chain = hopper
    q_in = excitation_vector(model, chain, "magnet")
    outputs = {"s1_x": point_outputs(chain, "hopper", [0.11, 0.26, -0.153], ["x"])[0]}
    sys = to_statespace(lm, {"magnet": q_in}, outputs, kind="accelerance")
    assert sys.input_labels == ["magnet"] and sys.output_labels == ["s1_x"]
    f = np.array([5.0, 14.0, 34.0])
    expected = frf(lm, f, q_in, outputs["s1_x"][None], kind="accelerance")[0, 0]
    np.testing.assert_allclose(sys(2j * np.pi * f), expected, rtol=1e-9)


def test_accelerometer_reads_gravity_at_rest_and_tilt_under_rotation(hopper):
    from hopperid.model.sensors import accelerometer_map, specific_force, specific_force_frf

    _, lm, chain = hopper
    sensor = accelerometer_map(chain, "hopper", [0.0, 0.0, 0.0], ["x", "-y", "z"])
    q = np.zeros((7, 1))
    np.testing.assert_allclose(specific_force(sensor, q, q)[:, 0], [0.0, 0.0, 9.81])
    # a static pitch theta_y tilts the x axis toward the ground: f_x = -g theta_y
    q[4, 0] = 0.01
    np.testing.assert_allclose(specific_force(sensor, q, np.zeros_like(q))[:, 0],
                               [-9.81 * 0.01, 0.0, 9.81])
    q[:] = 0.0
    q[3, 0] = 0.02  # roll theta_x: f_y = +g theta_x, read on a flipped -y axis
    np.testing.assert_allclose(specific_force(sensor, q, np.zeros_like(q))[1, 0], -9.81 * 0.02)
    # frequency domain: accelerance plus the tilt term times receptance
    f = np.array([6.0, 20.0])
    h = specific_force_frf(lm, f, np.eye(7)[:, [0]], sensor)
    rec = frf(lm, f, np.eye(7)[:, [0]])
    expected_x = -(2 * np.pi * f) ** 2 * rec[0, 0] - 9.81 * rec[4, 0]
    np.testing.assert_allclose(h[0, 0], expected_x)


def test_coordinates_say_what_they_move(hopper):
    """The structure the update's explanation reads (no parsing of names): the hopper's
    free joint gives three translations and three rotations, the rod's prismatic joint one
    translation along x, in the chain's order."""
    from hopperid.model.kinematics import model_coordinates

    model, lm, chain = hopper
    coords = model_coordinates(model)
    assert tuple(c.name for c in coords) == chain.coordinates == lm.coordinates
    assert [(c.body, c.joint, c.rotation, c.axis) for c in coords] == (
        [("hopper", "free", False, a) for a in "xyz"]
        + [("hopper", "free", True, a) for a in "xyz"] + [("rod", "prismatic", False, "x")])


def test_frf_kinds_are_powers_of_i_omega():
    """convert_frf: mobility = i omega receptance, accelerance = -omega^2 receptance, and
    back (an SDOF 1 / (k - omega^2 m + i omega c))."""
    from hopperid.model.response import convert_frf

    f = np.array([0.5, 2.0, 7.0])
    w = 2 * np.pi * f
    h = 1.0 / (100.0 - w ** 2 * 2.0 + 1j * w * 0.3)
    np.testing.assert_allclose(convert_frf(h, f, "receptance", "mobility"), 1j * w * h)
    np.testing.assert_allclose(convert_frf(h, f, "receptance", "accelerance"), -w ** 2 * h)
    np.testing.assert_allclose(convert_frf(-w ** 2 * h, f, "accelerance", "mobility"), 1j * w * h)
    with pytest.raises(ValueError, match="kind='velocity' must be one of receptance"):
        convert_frf(h, f, "velocity", "receptance")
