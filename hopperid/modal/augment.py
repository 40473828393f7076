"""Adding weak modes that recur in the diagram but never pass the stability tolerances.

A weakly excited, heavily damped mode moves by more than the stability tolerances from
order to order, yet a pole near it appears at most orders. Such recurring pole groups
(poles of any stability, clustered on frequency alone) far from the selected modes are
tried one at a time in the output-error refinement; a group is kept when the weighted
cost drops by far more than its added parameters explain (a likelihood-ratio test) and
the new mode passes the detectability filter.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import band_mask
from hopperid.modal.lsfd import fit_weights, real_basis, solve_real
from hopperid.modal.modes import ModeFilters, detectability
from hopperid.modal.refine import RefinedPoles, refine_poles
from hopperid.modal.results import StabilizationDiagram
from hopperid.modal.selection import PoleSelection


def recurring_groups(diagram: StabilizationDiagram, taken_hz: np.ndarray,
                     damping_range: tuple[float, float], spread: float = 0.04,
                     min_fraction: float = 0.5) -> list[dict]:
    """Pole groups present at ``>= min_fraction`` of the upper half of the orders.

    Groups lie within ``spread`` (relative) of their median frequency, at least
    ``2 * spread`` from every frequency in ``taken_hz`` and inside the band by ``spread``.
    """
    flat = diagram.flattened()
    orders = sorted({o.order for o in diagram.orders})
    upper = orders[len(orders) // 2:]
    ok = np.isin(flat["order"], upper) & (flat["damping_ratio"] > damping_range[0]) & \
        (flat["damping_ratio"] < damping_range[1])
    lo, hi = diagram.band_hz
    f_all = flat["frequency_hz"]
    groups, used = [], np.zeros(f_all.size, dtype=bool)
    for i in np.argsort(f_all):
        if not ok[i] or used[i]:
            continue
        member = ok & ~used & (np.abs(f_all - f_all[i]) / f_all[i] < 2 * spread)
        fm = float(np.median(f_all[member]))
        member &= np.abs(f_all - fm) / fm < spread
        n_orders = np.unique(flat["order"][member]).size
        used |= member
        far = taken_hz.size == 0 or np.min(np.abs(taken_hz - fm) / fm) > 2 * spread
        inside = lo * (1 + spread) < fm < hi * (1 - spread)
        if n_orders >= min_fraction * len(upper) and far and inside:
            groups.append({"idx": np.flatnonzero(member), "n": int(n_orders), "f": fm})
    return sorted(groups, key=lambda g: -g["n"])


def _group_selection(flat: dict[str, np.ndarray], g: dict) -> PoleSelection:
    idx = g["idx"]
    f, z = flat["frequency_hz"][idx], flat["damping_ratio"][idx]
    rep = idx[np.argmin(np.abs(f - np.median(f)) / np.median(f) + np.abs(z - np.median(z)))]
    return PoleSelection(flat["pole"][[rep]], np.array([f.mean()]), np.array([f.std(ddof=1)]),
                         np.array([z.mean()]), np.array([z.std(ddof=1)]),
                         flat["participation"][:, [rep]], np.array([g["n"]]), ())


def merge_selections(a: PoleSelection, b: PoleSelection) -> PoleSelection:
    """Concatenate two selections (rejections of ``a`` kept), ascending frequency."""
    cat = {f.name: np.concatenate([getattr(a, f.name), getattr(b, f.name)], axis=-1)
           for f in dataclasses.fields(PoleSelection) if f.name != "rejected"}
    order = np.argsort(cat["frequency_hz"])
    cat = {k: v[..., order] for k, v in cat.items()}
    return PoleSelection(**cat, rejected=a.rejected)


def _likelihood_gain(base: RefinedPoles, cost: float, n_poles: int, n_ch: int) -> float:
    """Cost drop over the noise level, per added parameter (about 1 for noise alone)."""
    n_lines = 2 * base.fit.frequency_hz.size * n_ch
    s2 = base.cost_end / max(n_lines - n_poles * (2 + 2 * n_ch), 1)
    return (base.cost_end - cost) / s2 / (2 + 2 * n_ch)


def _best_candidate(f: np.ndarray, H: np.ndarray, diagram: StabilizationDiagram,
                    base: RefinedPoles, groups: list[dict], variance: np.ndarray | None
                    ) -> tuple[float, int]:
    """Likelihood gain (current poles held fixed) of the best group, and its index."""
    flat = diagram.flattened()
    n_ch = H.shape[0] * H.shape[1]
    # what every candidate shares (lines, weights) once; then one solve per candidate,
    # whose weighted residual is the refinement's cost at fixed poles
    mask = band_mask("augment", f, diagram.band_hz, min_lines=2 * base.fit.poles_rad_s.size + 6)
    Hb, omega = H[:, :, mask], 2 * np.pi * f[mask]
    w = fit_weights(Hb, None if variance is None else variance[:, :, mask])
    best = (-np.inf, -1)
    for j, g in enumerate(groups):
        poles = np.r_[base.fit.poles_rad_s, _group_selection(flat, g).poles_rad_s]
        cost = float(np.sum(solve_real(real_basis(omega, poles), Hb, w)[1] ** 2))
        best = max(best, (_likelihood_gain(base, cost, poles.size, n_ch), j))
    return best


def augment(f: np.ndarray, H: np.ndarray, diagram: StabilizationDiagram,
            sel: PoleSelection, base: RefinedPoles, variance_band: np.ndarray,
            variance: np.ndarray | None, flt: ModeFilters, max_added: int = 3,
            min_gain: float = 10.0) -> tuple[PoleSelection, RefinedPoles]:
    """Greedily add the recurring pole group of largest likelihood gain while the gain
    exceeds ``min_gain`` per added parameter, before and after refinement, and the new
    mode passes the detectability filter."""
    flat = diagram.flattened()
    n_ch = H.shape[0] * H.shape[1]
    groups = recurring_groups(diagram, sel.frequency_hz, flt.damping_range)
    for _ in range(max_added):
        if not groups:
            break
        score, j = _best_candidate(f, H, diagram, base, groups, variance)
        if score < min_gain:
            break
        g = groups.pop(j)
        trial = merge_selections(sel, _group_selection(flat, g))
        try:
            ref = refine_poles(f, H, trial.poles_rad_s, band_hz=diagram.band_hz,
                               variance=variance, max_nfev=30)
        except IdentificationError:
            continue
        k = int(np.argmin(np.abs(trial.frequency_hz - g["f"])))
        if _likelihood_gain(base, ref.cost_end, trial.poles_rad_s.size, n_ch) > min_gain \
                and detectability(ref.fit, k, variance_band) >= flt.min_detectability:
            sel, base = trial, ref
            groups = [h for h in groups
                      if np.min(np.abs(sel.frequency_hz - h["f"]) / h["f"]) > 0.08]
    return sel, base
