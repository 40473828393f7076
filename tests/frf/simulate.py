"""Known linear systems for the FRF tests: exact discrete simulation and exact FRFs.

A mass-spring-damper ``M q'' + B q' + C q = P u`` is discretised exactly for inputs that
are linear between samples (first-order hold, ``scipy.signal.cont2discrete``), so the
simulated samples are the continuous system's response to the linearly interpolated
input. The truth an estimate is compared with is the FRF of that discrete system,
``C_d (z I - A_d)^-1 B_d + D_d`` at ``z = exp(i omega / fs)``, which shares the
continuous system's poles ``exp(lambda / fs)``; :meth:`System.frf_continuous` is the
continuous receptance ``(C - omega^2 M + i omega B)^-1 P``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal


@dataclass(frozen=True)
class System:
    """A mass-spring-damper with displacement outputs at every DOF."""

    mass_kg: np.ndarray  # [dof, dof]
    damping_n_s_m: np.ndarray  # [dof, dof]
    stiffness_n_m: np.ndarray  # [dof, dof]
    load: np.ndarray  # [dof, input]

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.mass_kg.shape[0]
        m_inv = np.linalg.inv(self.mass_kg)
        a = np.block(
            [
                [np.zeros((n, n)), np.eye(n)],
                [-m_inv @ self.stiffness_n_m, -m_inv @ self.damping_n_s_m],
            ]
        )
        b = np.vstack([np.zeros_like(self.load), m_inv @ self.load])
        c = np.hstack([np.eye(n), np.zeros((n, n))])
        return a, b, c, np.zeros((n, self.load.shape[1]))

    def discrete(self, sample_rate_hz: float):
        return scipy.signal.cont2discrete(self.state_space(), 1.0 / sample_rate_hz, method="foh")[
            :4
        ]

    def simulate(self, inputs: np.ndarray, sample_rate_hz: float) -> np.ndarray:
        """Displacements ``[dof, sample]`` [m] for ``inputs[input, sample]`` [N], from rest."""
        a, b, c, d = self.discrete(sample_rate_hz)
        u = np.atleast_2d(inputs)
        # x[k+1] = A x[k] + B u[k] as one linear filter per state: lfilter on the modal form
        eigenvalues, vectors = np.linalg.eig(a)
        modal_in = np.linalg.solve(vectors, b) @ u  # [state, sample]
        states = np.empty_like(modal_in)
        for k, lam in enumerate(eigenvalues):
            states[k] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam], modal_in[k])
        return np.real(c @ vectors @ states + d @ u)

    def frf_discrete(self, frequency_hz: np.ndarray, sample_rate_hz: float) -> np.ndarray:
        """Exact FRF ``H[output, input, frequency]`` [m/N] of the simulated samples."""
        a, b, c, d = self.discrete(sample_rate_hz)
        z = np.exp(2j * np.pi * np.asarray(frequency_hz) / sample_rate_hz)
        eye = np.eye(a.shape[0])
        return np.stack([c @ np.linalg.solve(zk * eye - a, b) + d for zk in z], axis=-1)

    def frf_continuous(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Receptance ``(C - omega^2 M + i omega B)^-1 P`` [m/N], ``[output, input, f]``."""
        omega = 2 * np.pi * np.asarray(frequency_hz)
        return np.stack(
            [
                np.linalg.solve(
                    self.stiffness_n_m - w**2 * self.mass_kg + 1j * w * self.damping_n_s_m,
                    self.load,
                )
                for w in omega
            ],
            axis=-1,
        )

    def poles(self) -> np.ndarray:
        """Continuous poles with positive imaginary part [rad/s], ascending frequency."""
        lam = np.linalg.eigvals(self.state_space()[0])
        lam = lam[lam.imag > 0]
        return lam[np.argsort(np.abs(lam))]


def sdof(
    natural_frequency_hz: float = 6.0, damping_ratio: float = 0.01, mass_kg: float = 1.0
) -> System:
    """One mass on a spring and dashpot, force input, displacement output."""
    omega = 2 * np.pi * natural_frequency_hz
    return System(
        np.array([[mass_kg]]),
        np.array([[2 * damping_ratio * omega * mass_kg]]),
        np.array([[omega**2 * mass_kg]]),
        np.array([[1.0]]),
    )


def three_dof(n_inputs: int = 1, alpha_1_s: float = 0.2, beta_s: float = 4e-4) -> System:
    """A chain of three 1 kg masses (springs 4e3, 6e3, 5e3, 3e3 N/m to ground at both
    ends), damping ``alpha M + beta K``; force at mass 0 (and at mass 2 for two inputs).
    Modes about 7.4, 15.0, 21.4 Hz; damping ratios 1.1-2.8 % by default."""
    k = np.array([4e3, 6e3, 5e3, 3e3])
    stiffness = np.diag(k[:-1] + k[1:]) - np.diag(k[1:-1], 1) - np.diag(k[1:-1], -1)
    mass = np.eye(3)
    damping = alpha_1_s * mass + beta_s * stiffness
    load = np.zeros((3, n_inputs))
    load[0, 0] = 1.0
    if n_inputs == 2:
        load[2, 1] = 1.0
    return System(mass, damping, stiffness, load)


def half_power_damping(frequency_hz: np.ndarray, magnitude: np.ndarray) -> tuple[float, float]:
    """``(peak frequency [Hz], damping ratio [-])`` from the half-power bandwidth of a
    single peak, the crossings of ``peak / sqrt(2)`` interpolated linearly."""
    k = int(np.argmax(magnitude))
    level = magnitude[k] / np.sqrt(2.0)
    left = k - int(np.argmax(magnitude[k::-1] < level))
    right = k + int(np.argmax(magnitude[k:] < level))
    f1 = np.interp(
        level, [magnitude[left], magnitude[left + 1]], [frequency_hz[left], frequency_hz[left + 1]]
    )
    f2 = np.interp(
        level,
        [magnitude[right], magnitude[right - 1]],
        [frequency_hz[right], frequency_hz[right - 1]],
    )
    peak = parabolic_peak(frequency_hz, magnitude)
    return peak, (f2**2 - f1**2) / (4.0 * peak**2)


def parabolic_peak(frequency_hz: np.ndarray, magnitude: np.ndarray) -> float:
    """Frequency [Hz] of the vertex of the parabola through the largest line and its
    neighbours (equal line spacing)."""
    k = int(np.argmax(magnitude))
    a, b, c = magnitude[k - 1 : k + 2]
    step = frequency_hz[k + 1] - frequency_hz[k]
    return float(frequency_hz[k] + 0.5 * step * (a - c) / (a - 2 * b + c))


def sdof_pole_fit(frequency_hz: np.ndarray, receptance: np.ndarray) -> complex:
    """Pole [rad/s] of ``b0 / (s^2 + a1 s + a0)`` fitted to the lines by linear least
    squares (Levy): ``H (s^2 + a1 s + a0) = b0`` with real ``a1, a0`` and complex ``b0``."""
    s = 2j * np.pi * np.asarray(frequency_hz)
    h = np.asarray(receptance)
    # unknowns [a1, a0, Re b0, Im b0]; equations split into real and imaginary parts
    design = np.stack([h * s, h, -np.ones_like(h), -1j * np.ones_like(h)], axis=1)
    rhs = -h * s**2
    lhs = np.vstack([design.real, design.imag])
    a1, a0, _, _ = np.linalg.lstsq(lhs, np.concatenate([rhs.real, rhs.imag]), rcond=None)[0]
    roots = np.roots([1.0, a1, a0])
    return complex(roots[np.argmax(roots.imag)])
