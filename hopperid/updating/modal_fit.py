"""Updating from identified modes alone (output-only tests): frequencies, damping, MAC.

Output-only modes carry no force scale, so an update from them fits what they do hold:
each identified mode's natural frequency and damping ratio (weighted by their standard
deviations) and its shape's correlation with the model mode it pairs with (``1 - MAC``,
weighted by ``mac_std``). The model modes are paired afresh at every step (largest MAC on
the coordinates the shapes resolve), so a mode that changes places with another is
followed. Parameters are fitted in ``ln p`` within their bounds (scipy ``least_squares``,
trust region reflective); their covariance is ``(J^T J)^-1`` of the weighted residuals.

What this cannot determine: a common scale of the masses. Scaling every mass, inertia,
stiffness and damping coefficient by one factor leaves every frequency, damping ratio and
shape unchanged, so stiffnesses (and damping coefficients) come out *relative to the model
file's masses*; the modal masses are unknown. A free parameter the residuals do not see
(a singular direction of ``J``) is reported undetermined.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import UpdateError
from hopperid.modal.indicators import mac
from hopperid.model import Model, assemble, modal_analysis, set_parameters
from hopperid.updating.free import FreeParameter, log_bounds

#: The statement of what an update from output-only modes cannot determine.
MASS_SCALE = ("the mass scale is not determined: output-only modes carry no force, and "
              "scaling every mass, stiffness and damping coefficient by one factor leaves "
              "the frequencies, damping ratios and shapes unchanged; the stiffnesses and "
              "damping coefficients are relative to the model file's masses")


@dataclass(frozen=True, eq=False)
class ModalTargets:
    """Identified modes to fit.

    Attributes
    ----------
    frequency_hz, frequency_std_hz : ndarray, shape (n,)
        Natural frequencies and their standard deviations [Hz].
    damping_ratio, damping_ratio_std : ndarray, shape (n,)
        Damping ratios and their standard deviations [-] (a NaN std leaves the damping
        out of the fit).
    shapes : ndarray, shape (n_dof, n)
        Real shapes on the model coordinates (NaN rows: not resolved by the sensors).
    mac_std : float
        Standard deviation of ``1 - MAC`` [-].
    """

    frequency_hz: np.ndarray
    frequency_std_hz: np.ndarray
    damping_ratio: np.ndarray
    damping_ratio_std: np.ndarray
    shapes: np.ndarray
    mac_std: float = 0.02


@dataclass(frozen=True, eq=False)
class ModalFit:
    """The parameters fitted to identified modes.

    Attributes
    ----------
    names : tuple of str
    initial, values, std : ndarray, shape (n_p,)
        Starting values, fitted values and standard deviations [SI units of each].
    determined : ndarray of bool
        False where the residuals do not see the parameter.
    model_mode : ndarray of int, shape (n,)
        The model mode each target pairs with (0-based), after the fit.
    frequency_after_hz, damping_after : ndarray, shape (n,)
        The fitted model's frequency [Hz] and damping ratio [-] of those modes.
    mac_after : ndarray, shape (n,)
    cost : float
        Half the sum of squared weighted residuals at the solution.
    undetermined : tuple of str
        The mass scale, and any parameter not determined.
    converged : bool
    """

    names: tuple[str, ...]
    initial: np.ndarray
    values: np.ndarray
    std: np.ndarray
    determined: np.ndarray
    model_mode: np.ndarray
    frequency_after_hz: np.ndarray
    damping_after: np.ndarray
    mac_after: np.ndarray
    cost: float
    undetermined: tuple[str, ...]
    converged: bool


def _predicted(model: Model, params: Sequence[FreeParameter], theta: np.ndarray,
               targets: ModalTargets) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Model frequency, damping, MAC and mode index paired with each target."""
    modes = modal_analysis(assemble(set_parameters(
        model, {p.name: float(np.exp(t)) for p, t in zip(params, theta)})))
    rows = np.all(np.isfinite(targets.shapes), axis=1)
    macs = mac(targets.shapes[rows], modes.shapes[rows])          # (n, n_model)
    pick = np.argmax(macs, axis=1)
    k = np.arange(pick.size)
    return modes.frequency_hz[pick], modes.damping_ratio[pick], macs[k, pick], pick


def _residuals(model, params, theta, targets: ModalTargets) -> np.ndarray:
    f, z, m, _ = _predicted(model, params, theta, targets)
    use_z = np.isfinite(targets.damping_ratio_std) & (targets.damping_ratio_std > 0)
    return np.concatenate([(f - targets.frequency_hz) / targets.frequency_std_hz,
                           (z[use_z] - targets.damping_ratio[use_z])
                           / targets.damping_ratio_std[use_z],
                           (1.0 - m) / targets.mac_std])


def _check(targets: ModalTargets) -> None:
    n = targets.frequency_hz.size
    if n == 0:
        raise UpdateError("fit_modes: no identified mode to fit")
    if not np.all(np.isfinite(targets.frequency_std_hz) & (targets.frequency_std_hz > 0)):
        raise UpdateError("fit_modes: every frequency needs a finite std > 0 [Hz]")
    if targets.shapes.shape[1] != n or not np.any(np.all(np.isfinite(targets.shapes), axis=1)):
        raise UpdateError(f"fit_modes: shapes must be shapes[dof, mode] for {n} modes with "
                          "at least one coordinate resolved in every mode")


def fit_modes(model: Model, params: Sequence[FreeParameter], targets: ModalTargets
              ) -> ModalFit:
    """Fit free parameters to identified frequencies, damping ratios and shapes.

    Parameters
    ----------
    model : Model
        The starting model.
    params : sequence of FreeParameter
        :func:`hopperid.updating.free.free_parameters` of the model.
    targets : ModalTargets
        The identified modes.

    Returns
    -------
    ModalFit

    Raises
    ------
    UpdateError
        No mode, a frequency without a positive std, or shapes of the wrong layout.
    """
    from scipy.optimize import least_squares

    _check(targets)
    theta0 = np.log([p.initial for p in params])
    lo, hi = log_bounds(params)
    res = least_squares(lambda t: _residuals(model, params, t, targets), theta0,
                        bounds=(lo, hi), method="trf", x_scale=1.0, diff_step=1e-4)
    _, sv, vt = np.linalg.svd(res.jac, full_matrices=False)
    seen = sv > 1e-6 * sv[0]
    determined = np.all(np.abs(vt[~seen]) < 0.3, axis=0) if (~seen).any() else \
        np.ones(theta0.size, bool)
    cov = (vt[seen].T / sv[seen] ** 2) @ vt[seen]
    values = np.exp(res.x)
    std = values * np.sqrt(np.clip(np.diag(cov), 0, None))
    f, z, m, pick = _predicted(model, params, res.x, targets)
    names = tuple(p.name for p in params)
    undetermined = (MASS_SCALE,) + tuple(
        f"{n}: not determined by the modes' frequencies, damping and shapes"
        for n, d in zip(names, determined) if not d)
    return ModalFit(names, np.exp(theta0), values, np.where(determined, std, np.nan),
                    determined, pick, f, z, m, float(res.cost), undetermined, bool(res.success))
