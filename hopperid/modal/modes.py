"""From selected poles and a pole-residue fit to reported modes (filters and bootstrap)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.modal.indicators import mpc, mpd
from hopperid.modal.lsfd import LsfdResult
from hopperid.modal.refine import refine_poles
from hopperid.modal.results import (ModeEstimate, RejectedCandidate, modal_std,
                                    pole_damping_ratio,
                                    pole_frequency_hz)
from hopperid.modal.selection import PoleSelection
from hopperid.modal.shapes import shape_from_residue


@dataclass(frozen=True)
class ModeFilters:
    """Acceptance filters of candidate modes.

    Attributes
    ----------
    damping_range : (float, float)
        Open interval of admissible damping ratios [-].
    min_mpc : float
        Smallest modal phase collinearity of the shape [-].
    max_mpd_deg : float
        Largest mean phase deviation of the shape [deg].
    min_detectability : float
        Smallest mean ``sum_f |H_mode|^2 / variance`` per output, input and real part;
        a mode fitted to noise alone scores about 1 [-].
    min_separation : float
        Relative frequency below which two candidates count as one [-].
    """

    damping_range: tuple[float, float] = (0.0, 0.3)
    min_mpc: float = 0.5
    max_mpd_deg: float = 45.0
    min_detectability: float = 9.0
    min_separation: float = 0.002


def mode_contribution(fit: LsfdResult, k: int) -> np.ndarray:
    """The FRF contribution ``[o, i, f]`` of mode ``k`` of a pole-residue fit."""
    s = 1j * 2 * np.pi * fit.frequency_hz
    lam = fit.poles_rad_s[k]
    R = fit.residues[:, :, k, None]
    return R / (s - lam) + np.conj(R) / (s - np.conj(lam))


def noise_variance(H_band: np.ndarray, fit: LsfdResult, variance_band: np.ndarray | None
                   ) -> np.ndarray:
    """The given variance on the band, or the fit residual's per-channel mean square."""
    if variance_band is not None:
        return variance_band
    resid = np.mean(np.abs(H_band - fit.reconstructed) ** 2, axis=2, keepdims=True)
    return np.broadcast_to(np.maximum(resid, np.finfo(float).tiny), H_band.shape)


def detectability(fit: LsfdResult, k: int, variance_band: np.ndarray) -> float:
    """Mean ``sum_f |H_k|^2 / var`` per channel and real dimension (noise alone: ~1)."""
    Hk = mode_contribution(fit, k)
    return float(np.sum(np.abs(Hk) ** 2 / variance_band) / (2 * Hk.shape[0] * Hk.shape[1]))


def _reason(z: float, c: float, d: float, det: float, flt: ModeFilters) -> str | None:
    if not flt.damping_range[0] < z < flt.damping_range[1]:
        return f"damping ratio {z:.4f} outside {flt.damping_range}"
    if det < flt.min_detectability:
        return (f"participation too small: detectability {det:.2f} < "
                f"{flt.min_detectability} (no reference excites it above the noise)")
    if c < flt.min_mpc:
        return f"MPC {c:.2f} < {flt.min_mpc}"
    if d > flt.max_mpd_deg:
        return f"MPD {d:.1f} deg > {flt.max_mpd_deg}"
    return None


def assemble_modes(sel: PoleSelection, fit: LsfdResult, variance_band: np.ndarray,
                   flt: ModeFilters, method: str, pole_std_rad_s: np.ndarray | None = None
                   ) -> tuple[list[ModeEstimate], list[RejectedCandidate]]:
    """Modes from selected poles and their fit; failing candidates with reasons.

    ``pole_std_rad_s`` (n_poles, 2), from the refinement, gives each mode's
    ``fit_frequency_std_hz`` and ``fit_damping_ratio_std``.
    """
    modes, rejected = [], []
    f_all = pole_frequency_hz(fit.poles_rad_s)
    z_all = pole_damping_ratio(fit.poles_rad_s)
    nan = np.full(f_all.shape, np.nan)
    f_fit, z_fit = (nan, nan) if pole_std_rad_s is None else modal_std(fit.poles_rad_s,
                                                                       pole_std_rad_s)
    for k in range(fit.poles_rad_s.size):
        shape, part = shape_from_residue(fit.residues[:, :, k])
        c, d = float(mpc(shape)), float(mpd(shape))
        det = detectability(fit, k, variance_band)
        reason = _reason(float(z_all[k]), c, d, det, flt)
        dup = [m for m in modes
               if abs(m.frequency_hz - f_all[k]) / f_all[k] < flt.min_separation]
        if reason is None and dup:
            reason = f"duplicate of the mode at {dup[0].frequency_hz:.4f} Hz"
        if reason is not None:
            rejected.append(RejectedCandidate(float(f_all[k]), float(z_all[k]),
                                              int(sel.n_stable[k]), reason))
            continue
        modes.append(ModeEstimate(float(f_all[k]), float(z_all[k]),
                                  float(sel.frequency_std_hz[k]),
                                  float(sel.damping_ratio_std[k]), c, d, shape, part,
                                  method, int(sel.n_stable[k]),
                                  fit_frequency_std_hz=float(f_fit[k]),
                                  fit_damping_ratio_std=float(z_fit[k])))
    return modes, rejected


def bootstrap_std(frequency_hz: np.ndarray, fit: LsfdResult, variance_band: np.ndarray,
                  n_bootstrap: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Parametric bootstrap std of natural frequency [Hz] and damping ratio [-].

    Each replicate adds complex Gaussian noise of the given variance to the fitted model
    on the band and refines the poles again from the fitted ones.
    """
    rng = np.random.default_rng(seed)
    shape = fit.reconstructed.shape
    f_b, z_b = [], []
    for _ in range(n_bootstrap):
        noise = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) \
            * np.sqrt(variance_band / 2)
        ref = refine_poles(fit.frequency_hz, fit.reconstructed + noise, fit.poles_rad_s,
                           variance=variance_band, max_nfev=20)
        f_b.append(pole_frequency_hz(ref.fit.poles_rad_s))
        z_b.append(pole_damping_ratio(ref.fit.poles_rad_s))
    return np.std(f_b, axis=0, ddof=1), np.std(z_b, axis=0, ddof=1)
