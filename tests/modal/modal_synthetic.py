"""A known 7-DOF mass-spring-damper system for the modal tests and the benchmark.

The system imitates the hopper: seven modes at about 5.95, 10.4, 12.6, 14.96, 17.9, 20.3
and 34.6 Hz with damping ratios 1 % to 12 %. The DOFs fall into two uncoupled groups, an
"x-z" group (modes 0, 3, 4, 6) and a "y" group (modes 1, 2, 5). Reference 0 (the
"electromagnet") forces only the x-z group and excites modes 3 and 4 weakly; reference 1
(the "hammer") excites every mode. Truth comes from the quadratic eigenproblem of
``(M, B, C)``, independent of any identification code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

FREQUENCY_HZ = np.array([5.95, 10.4, 12.6, 14.96, 17.9, 20.3, 34.6])
DAMPING_RATIO = np.array([0.015, 0.01, 0.02, 0.11, 0.05, 0.03, 0.12])
XZ_MODES = (0, 3, 4, 6)
Y_MODES = (1, 2, 5)
XZ_DOFS = (0, 2, 4, 6)
Y_DOFS = (1, 3, 5)


@dataclass(frozen=True, eq=False)
class SyntheticFrf:
    frequency_hz: np.ndarray
    H: np.ndarray  # [output, input, frequency], noisy
    H_exact: np.ndarray
    variance: np.ndarray
    poles_rad_s: np.ndarray  # true poles, positive imaginary part, ascending
    shapes: np.ndarray  # true complex shapes at the outputs [output, mode]
    participation: np.ndarray  # modal participation p[mode, input] of the modal forces
    sensor_map: np.ndarray  # outputs = sensor_map @ q


def _orthogonal_blocks(rng: np.random.Generator) -> np.ndarray:
    """Orthogonal 7x7 matrix coupling only DOFs of the same group with modes of the group."""
    Q = np.zeros((7, 7))
    for dofs, modes in ((XZ_DOFS, XZ_MODES), (Y_DOFS, Y_MODES)):
        q, _ = np.linalg.qr(rng.standard_normal((len(dofs), len(dofs))))
        Q[np.ix_(dofs, modes)] = q
    return Q


def system_matrices(seed: int = 1, proportional: bool = False
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(M, B, C, Phi)``: mass, damping, stiffness, mass-normalised undamped shapes."""
    rng = np.random.default_rng(seed)
    masses = np.array([25.0, 25.0, 25.0, 3.0, 2.5, 4.0, 1.5])
    Minv_sqrt = np.diag(1 / np.sqrt(masses))
    Phi = Minv_sqrt @ _orthogonal_blocks(rng)
    M = np.diag(masses)
    omega = 2 * np.pi * FREQUENCY_HZ
    C = M @ Phi @ np.diag(omega**2) @ Phi.T @ M
    B = M @ Phi @ np.diag(2 * DAMPING_RATIO * omega) @ Phi.T @ M
    if not proportional:  # a damper inside each group makes the modes complex
        for a, b in ((0, 2), (1, 3)):
            d = np.zeros(7)
            d[a], d[b] = 1.0, -1.0
            B = B + 40.0 * np.outer(d, d)
    return M, B, C, Phi


def true_modes(M: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poles (positive imaginary part, ascending) and complex shapes in q."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, C), -np.linalg.solve(M, B)]])
    lam, V = scipy.linalg.eig(A)
    keep = lam.imag > 0
    lam, V = lam[keep], V[:n, keep]
    order = np.argsort(np.abs(lam))
    return lam[order], V[:, order]


def make_frf(*, seed: int = 7, n_outputs: int = 18, inputs: tuple[int, ...] = (0, 1),
             participation: np.ndarray | None = None, proportional: bool = False,
             frf_type: str = "accelerance", floor_snr: float = 400.0,
             relative_noise: float = 0.003, df_hz: float = 1 / 60,
             band_hz: tuple[float, float] = (2.0, 45.0)) -> SyntheticFrf:
    """Noisy FRFs ``H[output, input, frequency]`` of the synthetic system.

    The noise is complex Gaussian with per-line standard deviation ``max|H_oi| /
    floor_snr + relative_noise * |H_oi(f)|``; its variance is returned with the FRFs.
    ``participation[mode, reference]`` sets the modal force of each reference.
    """
    M, B, C, Phi = system_matrices(proportional=proportional)
    if participation is None:
        participation = default_participation()[:, list(inputs)]
    forces = M @ Phi @ participation  # Phi^T forces = participation
    rng = np.random.default_rng(seed)
    T = rng.standard_normal((n_outputs, 7))
    f = np.arange(band_hz[0], band_hz[1] + df_hz / 2, df_hz)
    w = 2 * np.pi * f
    X = np.linalg.solve(C[None] - w[:, None, None] ** 2 * M[None] + 1j * w[:, None, None] * B[None],
                        np.broadcast_to(forces, (f.size,) + forces.shape))
    power = {"receptance": 0, "mobility": 1, "accelerance": 2}[frf_type]
    H = np.einsum("oq,fqi->oif", T, X) * (1j * w) ** power
    sigma = np.max(np.abs(H), axis=2, keepdims=True) / floor_snr + relative_noise * np.abs(H)
    noise = sigma * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    lam, V = true_modes(M, B, C)
    return SyntheticFrf(f, H + noise, H, sigma**2, lam, T @ V, participation, T)


def default_participation() -> np.ndarray:
    """``p[mode, reference]``: reference 0 forces the x-z modes, 3 and 4 weakly."""
    p = np.zeros((7, 2))
    p[list(XZ_MODES), 0] = [1.0, 0.06, 0.08, 0.8]
    p[:, 1] = [0.6, 0.8, -0.7, 0.5, 0.6, 0.9, 1.0]
    return p


def true_frequency_hz(data: SyntheticFrf) -> np.ndarray:
    return np.abs(data.poles_rad_s) / (2 * np.pi)


def true_damping_ratio(data: SyntheticFrf) -> np.ndarray:
    return -data.poles_rad_s.real / np.abs(data.poles_rad_s)
