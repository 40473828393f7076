"""Eigensystem realization (ERA) on impulse responses, through python-control.

The impulse responses come from the FRFs by an inverse real FFT over ``0 .. f_high``
(lines outside the band set to zero), or are given. For each order python-control's
``eigensys_realization`` returns a discrete-time state-space model ``(A, B, C, D)``;
the eigenvalues ``z`` of ``A`` give the poles ``ln(z) / dt``, ``C psi`` the shapes and
the rows of ``psi^-1 B`` the participation vectors.

References
----------
.. [1] J.-N. Juang, R. S. Pappa, "An eigensystem realization algorithm for modal
   parameter identification and model reduction", J. Guid. Control Dyn. 8 (1985) 620-627.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import band_mask, check_frf, check_orders
from hopperid.modal.indicators import mpc, mpd
from hopperid.modal.modes import ModeFilters
from hopperid.modal.results import (ModalResult, ModeEstimate, RejectedCandidate,
                                    pole_damping_ratio, pole_frequency_hz)
from hopperid.modal.selection import PoleSelection, select_poles
from hopperid.modal.settings import HankelSize, PoleChoice, StabilityTolerances
from hopperid.modal.shapes import normalise_shape
from hopperid.modal.stabilization import build_diagram
from hopperid.model.poles import continuous_poles, poles_in_band


def frf_to_irf(frequency_hz: np.ndarray, H: np.ndarray,
               band_hz: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Impulse responses ``h[output, input, sample]`` from FRFs by inverse real FFT.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Uniformly spaced lines at integer multiples of the spacing ``df`` [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]``.
    band_hz : (float, float), optional
        Lines outside the band are set to zero; the IRF spans ``0 .. band_hz[1]``.

    Returns
    -------
    time_s : ndarray, shape (n_t,)
        Sample times [s], spacing ``dt = 1 / (2 f_high)``.
    h : ndarray, shape (n_out, n_in, n_t)
        Impulse responses [H units / s].
    """
    f, H, _ = check_frf("frf_to_irf", frequency_hz, H)
    df = float(np.median(np.diff(f)))
    k = f / df
    if np.any(np.abs(k - np.round(k)) > 1e-6) or np.any(np.abs(np.diff(f) - df) > 1e-6 * df):
        raise IdentificationError("frf_to_irf: frequency_hz must be uniform multiples of df")
    mask = band_mask("frf_to_irf", f, band_hz)
    k = np.round(k[mask]).astype(int)
    full = np.zeros(H.shape[:2] + (k[-1] + 1,), dtype=complex)
    full[:, :, k] = H[:, :, mask]
    n = 2 * k[-1]
    dt = 1.0 / (n * df)
    h = np.fft.irfft(full, n=n, axis=2) / dt
    return np.arange(n) * dt, h


def _modal_form(A: np.ndarray, B: np.ndarray, C: np.ndarray, dt: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poles [rad/s], shapes ``C psi`` and participation rows of ``psi^-1 B``."""
    z, psi = np.linalg.eig(A)
    return continuous_poles(z, dt), C @ psi, np.linalg.solve(psi, B).T


def era_poles(YY: np.ndarray, dt_s: float, orders: Sequence[int], band_hz: tuple[float, float],
              hankel_rows: int | None = None, hankel_cols: int | None = None) -> list[tuple]:
    """Per order ``(order, poles, participation[n_in, n], shapes[n_out, n])`` in the band.

    python-control realizes the highest order once; since the realization is balanced,
    each lower order ``r`` is its leading ``r`` states (the same truncated SVD), so the
    lower orders are taken as sub-blocks instead of repeating the SVD.
    """
    n_out, n_in, n_t = YY.shape
    r_max = max(orders)
    rows = hankel_rows or max(int(np.ceil(2 * r_max / n_out)), 40)
    cols = hankel_cols or max(int(np.ceil(2 * r_max / n_in)), 40)
    if rows + cols > n_t - 1:
        raise IdentificationError(
            f"era_poles: Hankel {rows}+{cols} blocks need more than {n_t} samples")
    import control  # imported here: python-control takes 0.4 s to import

    sysd, _ = control.eigensys_realization(YY, r_max, m=rows, n=cols, dt=dt_s)
    A, B, C = np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C)
    out = []
    for r in orders:
        poles, shapes, L = _modal_form(A[:r, :r], B[:r], C[:, :r], dt_s)
        idx = poles_in_band(poles, band_hz)
        out.append((r, poles[idx], L[:, idx], shapes[:, idx]))
    return out


def realization_modes(sel: PoleSelection, per_order: list[tuple], flt: ModeFilters,
                      method: str = "era") -> tuple[list[ModeEstimate], list[RejectedCandidate]]:
    """Modes of a state-space realization (ERA, SSI: shapes straight from it) and the
    rejected candidates.

    ``per_order`` holds ``(order, poles, participation[n_in, n], shapes[n_out, n])``; the
    modes are the selected poles with an MPC and MPD within ``flt``."""
    lookup = {complex(p): (s[:, j], L[:, j]) for _, poles, L, s in per_order
              for j, p in enumerate(poles)}
    modes, rejected = [], []
    for k, pole in enumerate(sel.poles_rad_s):
        raw, part = lookup[complex(pole)]
        shape, factor = normalise_shape(raw)
        c, d = float(mpc(shape)), float(mpd(shape))
        reason = (f"MPC {c:.2f} < {flt.min_mpc}" if c < flt.min_mpc else
                  f"MPD {d:.1f} deg > {flt.max_mpd_deg}" if d > flt.max_mpd_deg else None)
        if reason:
            rejected.append(RejectedCandidate(float(sel.frequency_hz[k]),
                                              float(sel.damping_ratio[k]),
                                              int(sel.n_stable[k]), reason))
            continue
        modes.append(ModeEstimate(
            float(pole_frequency_hz(pole)), float(pole_damping_ratio(pole)),
            float(sel.frequency_std_hz[k]), float(sel.damping_ratio_std[k]), c, d, shape,
            part / factor, method, int(sel.n_stable[k])))
    return modes, rejected


def identify_era(frequency_hz: np.ndarray | None = None, H: np.ndarray | None = None, *,
                 band_hz: tuple[float, float], irf: np.ndarray | None = None,
                 dt_s: float | None = None, orders: Sequence[int] = range(8, 61, 2),
                 hankel: HankelSize = HankelSize(), choice: PoleChoice = PoleChoice(),
                 filters: ModeFilters = ModeFilters(),
                 tolerances: StabilityTolerances = StabilityTolerances()) -> ModalResult:
    """Identify modes with ERA (python-control) over a range of state orders.

    Parameters
    ----------
    frequency_hz, H : ndarray, optional
        FRFs ``H[output, input, frequency]`` on uniform lines [Hz]; converted with
        :func:`frf_to_irf` on ``band_hz``. Give these or ``irf`` and ``dt_s``.
    band_hz : (float, float)
        Band [Hz]: poles outside it are dropped.
    irf : ndarray, shape (n_out, n_in, n_t), optional
        Impulse responses (Markov parameters) ``irf[output, input, sample]``.
    dt_s : float, optional
        Sample interval of ``irf`` [s].
    orders : sequence of int
        State dimensions (two per mode).
    hankel : HankelSize
        Block rows and columns of the Hankel matrix; default ``max(2 r / n, 40)``.
    choice, filters, tolerances
        As in :func:`hopperid.modal.identify_plscf` (no detectability filter: ERA
        gives no residues).

    Returns
    -------
    ModalResult
    """
    if irf is None:
        if frequency_hz is None or H is None:
            raise IdentificationError("identify_era: give frequency_hz and H, or irf and dt_s")
        time_s, irf = frf_to_irf(frequency_hz, H, band_hz)
        dt_s = float(time_s[1] - time_s[0])
    elif dt_s is None or dt_s <= 0:
        raise IdentificationError("identify_era: irf needs dt_s > 0")
    YY = np.asarray(irf, dtype=float)
    orders = check_orders("identify_era", orders)
    per_order = era_poles(YY, dt_s, orders, band_hz, hankel.rows, hankel.cols)
    diagram = build_diagram([(r, p, L) for r, p, L, _ in per_order], band_hz,
                            tolerances=tolerances, method="era")
    sel = select_poles(diagram, near_hz=choice.near_hz, min_stable=choice.min_stable,
                       damping_range=filters.damping_range)
    modes, rejected = realization_modes(sel, per_order, filters)
    settings = {"method": "era", "band_hz": tuple(band_hz), "orders": orders,
                "hankel_rows": hankel.rows, "hankel_cols": hankel.cols, "dt_s": dt_s}
    return ModalResult(tuple(modes), diagram, tuple(sel.rejected) + tuple(rejected), settings)
