"""A known 8-DOF system written to universal files by pyuff (not by hopperid).

Modes at about 12, 27.5, 41.0, 41.8 (a close pair), 66, 93, 140 and 180 Hz with damping
ratios 0.4 % (light) to 8 % (heavy), made complex by a non-proportional damper. Truth is
the quadratic eigenproblem of ``(M, B, C)``, independent of any identification code. The
FRFs are accelerance ``(m/s^2)/N`` at 12 response DOFs (random sensor combinations of the
coordinates, as a sensor on a continuous structure sees several of them) from one or two
references, with seeded complex noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

FREQUENCY_HZ = np.array([12.0, 27.5, 41.0, 41.8, 66.0, 93.0, 140.0, 180.0])
DAMPING_RATIO = np.array([0.004, 0.01, 0.006, 0.009, 0.08, 0.02, 0.05, 0.015])
N_DOF = FREQUENCY_HZ.size


@dataclass(frozen=True, eq=False)
class System:
    frequency_hz: np.ndarray      # lines [Hz]
    H: np.ndarray                 # [response, reference, f], noisy, SI accelerance
    poles_rad_s: np.ndarray       # truth, ascending
    shapes: np.ndarray            # truth at the responses [response, mode]
    response_nodes: np.ndarray
    reference_nodes: np.ndarray


def matrices(seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    masses = rng.uniform(0.5, 3.0, N_DOF)
    q, _ = np.linalg.qr(rng.standard_normal((N_DOF, N_DOF)))
    Phi = np.diag(1 / np.sqrt(masses)) @ q
    M = np.diag(masses)
    omega = 2 * np.pi * FREQUENCY_HZ
    C = M @ Phi @ np.diag(omega**2) @ Phi.T @ M
    B = M @ Phi @ np.diag(2 * DAMPING_RATIO * omega) @ Phi.T @ M
    d = np.zeros(N_DOF)
    d[1], d[5] = 1.0, -1.0
    return M, B + 2.0 * np.outer(d, d), C


def true_poles(M, B, C) -> tuple[np.ndarray, np.ndarray]:
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, C), -np.linalg.solve(M, B)]])
    lam, V = scipy.linalg.eig(A)
    keep = lam.imag > 0
    order = np.argsort(np.abs(lam[keep]))
    return lam[keep][order], V[:n, keep][:, order]


def make_system(*, n_responses: int = 12, n_references: int = 1, seed: int = 11,
                relative_noise: float = 0.01, floor_snr: float = 300.0,
                df_hz: float = 0.125, f_max_hz: float = 250.0) -> System:
    """Noisy accelerance of the system, lines 0..f_max_hz (0 Hz included, as a DFT gives)."""
    M, B, C = matrices()
    rng = np.random.default_rng(seed)
    T = rng.standard_normal((n_responses, N_DOF))
    forces = rng.standard_normal((N_DOF, n_references))
    f = np.arange(0.0, f_max_hz + df_hz / 2, df_hz)
    w = 2 * np.pi * f
    Z = C[None] - w[:, None, None] ** 2 * M[None] + 1j * w[:, None, None] * B[None]
    X = np.linalg.solve(Z, np.broadcast_to(forces, (f.size, *forces.shape)))
    H = np.einsum("oq,fqi->oif", T, X) * (1j * w) ** 2
    sigma = np.max(np.abs(H), axis=2, keepdims=True) / floor_snr + relative_noise * np.abs(H)
    H = H + sigma * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    lam, V = true_poles(M, B, C)
    return System(f, H, lam, T @ V, np.arange(1, n_responses + 1),
                  100 + np.arange(1, n_references + 1))


def true_frequency_hz(s: System) -> np.ndarray:
    return np.abs(s.poles_rad_s) / (2 * np.pi)


def true_damping_ratio(s: System) -> np.ndarray:
    return -s.poles_rad_s.real / np.abs(s.poles_rad_s)


def write_with_pyuff(path: Path, s: System, *, binary: bool = False, unit: str = "g/N",
                     roving_hammer: bool = False, response_dir: int = 3) -> Path:
    """Write ``s``'s FRFs as datasets 58 (58b when ``binary``) with pyuff itself.

    ``unit`` "g/N" writes accelerance in g per newton (the values divided by g);
    ``roving_hammer`` swaps the roles (one response, the rows become references).
    """
    import pyuff

    scale = {"g/N": 1 / 9.80665, "(m/s^2)/N": 1.0, "mm/s^2/N": 1e3}[unit]
    sets = []
    for o in range(s.H.shape[0]):
        for i in range(s.H.shape[1]):
            rsp, ref = (s.reference_nodes[i], s.response_nodes[o]) if roving_hammer else \
                (s.response_nodes[o], s.reference_nodes[i])
            sets.append(pyuff.prepare_58(
                binary=int(binary), func_type=4, rsp_node=int(rsp), rsp_dir=response_dir,
                ref_node=int(ref), ref_dir=3, data=s.H[o, i] * scale, x=s.frequency_hz,
                id1=f"FRF {rsp}/{ref}", rsp_ent_name="struct", ref_ent_name="struct",
                abscissa_spacing=1, abscissa_spec_data_type=18, abscissa_axis_units_lab="Hz",
                ordinate_spec_data_type=12, ordinate_axis_units_lab=unit.split("/N")[0]
                .strip("()") if unit != "mm/s^2/N" else "mm/s^2",
                orddenom_spec_data_type=13, orddenom_axis_units_lab="N"))
    path.unlink(missing_ok=True)        # pyuff's "overwrite" drops the first 58b dataset
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path
