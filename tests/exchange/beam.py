"""A free-free steel beam hit by a roving hammer, as a lab measures it (another structure).

Euler-Bernoulli bending modes (closed form, ``beta_n L`` roots of ``cos cosh = 1``) at
about 53, 147, 288, 476, 711, 993, 1322 and 1698 Hz, damping 0.1-0.6 %, two suspension
modes at 3 and 6 Hz and the rigid-body mass line; 0.5 Hz lines to 2 kHz, accelerance at
one fixed accelerometer from ``n_points`` hammer points, noise like an H1 estimate: a floor
from the response channel's noise and a relative error that grows where coherence drops.
Truth is the closed form, not a fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BETA_L = np.array([4.730041, 7.853205, 10.995608, 14.137165, 17.278760, 20.420352,
                   23.561945, 26.703538])
DAMPING = np.array([0.004, 0.002, 0.0015, 0.001, 0.0012, 0.002, 0.004, 0.006])


@dataclass(frozen=True, eq=False)
class Beam:
    frequency_hz: np.ndarray
    H: np.ndarray                 # [1 response, n_points references, f] accelerance
    natural_hz: np.ndarray
    damping_ratio: np.ndarray
    points_m: np.ndarray


def _shape(beta: float, x: np.ndarray, length: float) -> np.ndarray:
    b = beta / length
    sigma = (np.cosh(beta) - np.cos(beta)) / (np.sinh(beta) - np.sin(beta))
    return np.cosh(b * x) + np.cos(b * x) - sigma * (np.sinh(b * x) + np.sin(b * x))


def make_beam(*, n_points: int = 15, seed: int = 1, noise: float = 0.02, df_hz: float = 0.5,
              f_max_hz: float = 2000.0, length_m: float = 1.0) -> Beam:
    E, rho, b, h = 2.1e11, 7850.0, 0.03, 0.01
    area, inertia = b * h, b * h**3 / 12
    mass = rho * area * length_m
    natural = BETA_L**2 / (2 * np.pi * length_m**2) * np.sqrt(E * inertia / (rho * area))
    points = np.linspace(0.02, length_m - 0.02, n_points)
    sensor = np.array([0.37 * length_m])
    f = np.arange(0.0, f_max_hz + df_hz / 2, df_hz)
    s = 2j * np.pi * f
    # elastic modes, mass-normalised (int phi^2 rho A dx = mass for these shapes)
    H = np.zeros((1, n_points, f.size), complex)
    for beta, fn, z in zip(BETA_L, natural, DAMPING):
        w = 2 * np.pi * fn
        phi_s, phi_p = _shape(beta, sensor, length_m), _shape(beta, points, length_m)
        H[0] += (phi_s[:, None] * phi_p[:, None] / mass) * (s**2 / (s**2 + 2 * z * w * s + w**2))
    for fs_hz, mode in ((3.0, "bounce"), (6.0, "pitch")):     # soft suspension
        w = 2 * np.pi * fs_hz
        shape_p = np.ones(n_points) if mode == "bounce" else np.sqrt(12) * (points / length_m - 0.5)
        shape_s = 1.0 if mode == "bounce" else np.sqrt(12) * (sensor[0] / length_m - 0.5)
        H[0] += shape_s * shape_p[:, None] / mass * s**2 / (s**2 + 2 * 0.05 * w * s + w**2)
    rng = np.random.default_rng(seed)
    level = np.abs(H)
    floor = np.median(level) * 0.01
    rel = noise * (1 + np.median(level) / (level + floor))       # worse at antiresonances
    sigma = floor + rel * level
    H = H + sigma * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    H[:, :, 0] = 0.0
    return Beam(f, H, natural, DAMPING, points)
