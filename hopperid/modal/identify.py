"""Entry point of pLSCF identification: diagram, selection, refinement, LSFD, filters."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError, RefinementDivergedError
from hopperid.findings import NOTE, REFINEMENT_DIVERGED, Finding, warn_finding
from hopperid.modal._checks import band_mask, check_frf
from hopperid.modal.lsfd import LsfdResult, lsfd
from hopperid.modal.modes import ModeFilters, assemble_modes, bootstrap_std, noise_variance
from hopperid.modal.plscf import plscf_diagram
from hopperid.modal.augment import augment
from hopperid.modal.refine import RefinedPoles, refine_poles
from hopperid.modal.results import ModalResult, StabilizationDiagram
from hopperid.modal.selection import PoleSelection, select_poles
from hopperid.modal.settings import Bootstrap, PoleChoice, StabilityTolerances
from hopperid.settings import DEFAULT_ORDERS


def _subset(sel: PoleSelection, keep: np.ndarray) -> PoleSelection:
    """The selection restricted to the indices ``keep``."""
    return dataclasses.replace(
        sel, poles_rad_s=sel.poles_rad_s[keep], frequency_hz=sel.frequency_hz[keep],
        frequency_std_hz=sel.frequency_std_hz[keep], damping_ratio=sel.damping_ratio[keep],
        damping_ratio_std=sel.damping_ratio_std[keep],
        participation=sel.participation[:, keep], n_stable=sel.n_stable[keep])


def _fit(f: np.ndarray, H: np.ndarray, poles: np.ndarray, band_hz: tuple[float, float],
         variance: np.ndarray | None, refine: bool) -> tuple[LsfdResult, RefinedPoles | None]:
    """Refined fit, or plain LSFD (with a warning) when the refinement fails."""
    if refine:
        try:
            ref = refine_poles(f, H, poles, band_hz=band_hz, variance=variance)
            return ref.fit, ref
        except IdentificationError as exc:
            kind = REFINEMENT_DIVERGED if isinstance(exc, RefinementDivergedError) else NOTE
            warn_finding(Finding(kind, f"identify: {exc}; keeping the unrefined poles"),
                         stacklevel=3)
    return lsfd(f, H, poles, band_hz=band_hz, variance=variance), None


def fit_selected(f: np.ndarray, H: np.ndarray, sel: PoleSelection,
                 diagram: StabilizationDiagram, variance: np.ndarray | None, refine: bool,
                 flt: ModeFilters):
    """Fit, add recurring weak modes, filter, and fit the survivors again if needed.

    Returns ``(modes, rejected, fit, variance_band, refined)``.
    """
    band_hz = diagram.band_hz
    mask = band_mask("identify", f, band_hz)
    fit, ref = _fit(f, H, sel.poles_rad_s, band_hz, variance, refine)
    var_b = noise_variance(H[:, :, mask], fit,
                           None if variance is None else variance[:, :, mask])
    if ref is not None:
        sel, ref = augment(f, H, diagram, sel, ref, var_b, variance, flt)
        fit = ref.fit
    name = diagram.method + ("+ml" if ref is not None else "")
    modes, rejected = assemble_modes(sel, fit, var_b, flt, name,
                                     None if ref is None else ref.pole_std_rad_s)
    if rejected and modes:
        keep = np.array([int(np.argmin(np.abs(fit.poles_rad_s - m.pole_rad_s)))
                         for m in modes])
        sel = _subset(sel, keep)
        fit, ref = _fit(f, H, sel.poles_rad_s, band_hz, variance, refine)
        modes, again = assemble_modes(sel, fit, var_b, flt, name,
                                      None if ref is None else ref.pole_std_rad_s)
        rejected = rejected + again
    return modes, rejected, fit, var_b, ref is not None


def identify_plscf(frequency_hz: np.ndarray, H: np.ndarray, *, band_hz: tuple[float, float],
                   orders: Sequence[int] = DEFAULT_ORDERS, variance: np.ndarray | None = None,
                   coherence: np.ndarray | None = None, refine: bool = True,
                   choice: PoleChoice = PoleChoice(), filters: ModeFilters = ModeFilters(),
                   tolerances: StabilityTolerances = StabilityTolerances(),
                   bootstrap: Bootstrap = Bootstrap()) -> ModalResult:
    """Identify modes with pLSCF, automatic pole selection, refinement and LSFD.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]``.
    band_hz : (float, float)
        Band to identify on [Hz].
    orders : sequence of int
        pLSCF model orders for the stabilization diagram.
    variance : ndarray, shape like H, optional
        Per-line variance of H: weights pLSCF, the refinement and LSFD, the
        detectability filter and the bootstrap.
    coherence : ndarray, shape like H, optional
        Weights pLSCF when no variance is given.
    refine : bool
        Refine the selected poles by weighted output-error least squares (recommended:
        pLSCF is biased on heavily damped modes at low signal-to-noise ratio).
    choice : PoleChoice
        Manual override of the selection (the modes nearest ``near_hz`` [Hz]) and the
        smallest cluster of stable poles reported (see :func:`select_poles`).
    filters : ModeFilters
        Damping, MPC, MPD, detectability and separation filters.
    tolerances : StabilityTolerances
        Stability tolerances of the diagram [-].
    bootstrap : Bootstrap
        Parametric bootstrap replicates over the FRF noise (0: none) and their seed.

    Returns
    -------
    ModalResult
    """
    f, H, variance = check_frf("identify_plscf", frequency_hz, H, variance)
    diagram = plscf_diagram(f, H, band_hz=band_hz, orders=orders, variance=variance,
                            coherence=coherence, tolerances=tolerances)
    settings = {"method": "plscf", "band_hz": tuple(band_hz), "orders": list(orders),
                "refine": refine, "near_hz": choice.near_hz, "min_stable": choice.min_stable,
                "filters": dataclasses.asdict(filters), "n_bootstrap": bootstrap.replicates,
                "seed": bootstrap.seed, "weighted": variance is not None or coherence is not None}
    return modes_from_diagram(f, H, diagram, variance=variance, refine=refine, choice=choice,
                              filters=filters, bootstrap=bootstrap, settings=settings)


def modes_from_diagram(f: np.ndarray, H: np.ndarray, diagram: StabilizationDiagram, *,
                       variance: np.ndarray | None, refine: bool, choice: PoleChoice,
                       filters: ModeFilters, bootstrap: Bootstrap,
                       settings: dict) -> ModalResult:
    """Select, fit, filter and bootstrap the modes of a diagram (see identify_plscf)."""
    sel = select_poles(diagram, near_hz=choice.near_hz, min_stable=choice.min_stable,
                       damping_range=filters.damping_range)
    if sel.poles_rad_s.size == 0:
        return ModalResult((), diagram, sel.rejected, settings)
    modes, rejected, fit, var_b, refined = fit_selected(f, H, sel, diagram, variance,
                                                        refine, filters)
    if bootstrap.replicates > 1 and modes:
        keep = [int(np.argmin(np.abs(fit.poles_rad_s - m.pole_rad_s))) for m in modes]
        f_std, z_std = bootstrap_std(f, fit, var_b, bootstrap.replicates, bootstrap.seed)
        modes = [dataclasses.replace(m, bootstrap_frequency_std_hz=float(f_std[k]),
                                     bootstrap_damping_ratio_std=float(z_std[k]))
                 for m, k in zip(modes, keep)]
    return ModalResult(tuple(modes), diagram, tuple(sel.rejected) + tuple(rejected),
                       {**settings, "refined": refined})
