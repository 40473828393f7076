"""A 6-parameter support design: ``design`` vs differential evolution on a penalty.

1. The request of the issue-16 acceptance test: the scaled hopper, operating 7-10 Hz,
   clearance 0.15, settling 2.5 s, the six shared support stiffnesses and dampers varied
   within the default bounds.
2. The issue-24 acceptance (``--across``): the loaded hopper, 7-9 Hz, clearance 0.15,
   settling 1 s, at every fertilizer load ``fill.m`` 0.5-10 kg; the design with
   ``--margin 0`` (the criterion itself, as the penalty states it) and with its default
   2 % margin (which it cannot keep here: it keeps the most it can, 0.8 %).

The obvious alternative is a global optimizer on ``sum log(v / v0)^2 + penalty *
violation`` with the plain model API (``set_parameters`` -> ``assemble`` ->
``modal_analysis``) per evaluation, at every load of the design's grid. Each answer is
checked on a dense scan of 96 loads. Goal: the design in <= 5 s.
Run: ``python benchmarks/bench_design.py`` (``--skip-band`` runs the second case alone).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

from hopperid.design import design, design_space
from hopperid.model import assemble, build_basis, modal_analysis, read_model, set_parameters

DATA = Path(__file__).parents[1] / "data" / "models"
MODEL = DATA / "scaled_hopper.toml"
BAND, CLEARANCE, SETTLE_S = (7.0, 10.0), 0.15, 2.5
LOADED, LOAD_BAND, LOAD_SETTLE_S = DATA / "scaled_hopper_loaded.toml", (7.0, 9.0), 1.0
PENALTY = 1e3


def violation(model, basis, band=BAND, settle_s=SETTLE_S) -> float:
    """Sum of the relative violations of clearance and settling (0 when both are met)."""
    modes = modal_analysis(assemble(model, basis))
    f = modes.frequency_hz
    rate = modes.damping_ratio * 2 * np.pi * f
    lo, hi = band[0] * (1 - CLEARANCE), band[1] * (1 + CLEARANCE)
    clear = np.minimum(np.maximum(f / lo - 1, 0), np.maximum(1 - f / hi, 0))
    settle = np.maximum(1 - rate * settle_s / np.log(20), 0)
    return float(clear.sum() + settle.sum())


def load_violation(model, values, names, basis, loads, band, settle_s) -> float:
    """:func:`violation` summed over the fertilizer loads (fill.m) [kg]."""
    base = set_parameters(model, dict(zip(names, values)))
    return sum(violation(set_parameters(base, {"fill.m": m}), basis, band, settle_s)
               for m in loads)


def naive(model, seed: int = 0, loads=None, band=BAND, settle_s=SETTLE_S, maxiter=150):
    space = design_space(model)
    basis = build_basis(model)
    bounds = list(zip(np.log(space.lower / space.initial), np.log(space.upper / space.initial)))

    def total(u):
        values = space.initial * np.exp(u)
        if loads is None:
            trial = set_parameters(model, dict(zip(space.names, values)))
            return violation(trial, basis, band, settle_s)
        return load_violation(model, values, space.names, basis, loads, band, settle_s)

    res = differential_evolution(lambda u: float(u @ u) + PENALTY * total(u), bounds,
                                 seed=seed, maxiter=maxiter, tol=1e-8, polish=False)
    return float(res.x @ res.x), total(res.x), res.nfev, space.initial * np.exp(res.x)


def across_case() -> None:
    """The issue-24 request: design --across fill.m=0.5:10 against the evolution."""
    from hopperid.model.conditions import Across

    model = read_model(LOADED)
    across = [Across("fill.m", 0.5, 10.0)]
    dense = np.linspace(0.5, 10.0, 96)
    basis = build_basis(model)
    for margin in (0.0, 0.02):
        start = time.perf_counter()
        d = design(model, LOAD_BAND, CLEARANCE, LOAD_SETTLE_S, across=across, margin=margin)
        t_design = time.perf_counter() - start
        cost = float(np.sum(np.log(d.proposal / d.initial) ** 2))
        grid = [c[0][1] for c in d.operating.grid.conditions]
        check = load_violation(model, d.proposal, d.names, basis, dense, LOAD_BAND,
                               LOAD_SETTLE_S)
        print(f"design --across, margin {margin:g}: {t_design:6.2f} s, feasible {d.feasible}, "
              f"cost {cost:.4f}, {d.solves} SLSQP solves, grid {len(grid)} loads, dense-scan "
              f"violation {check:.2e}")
        if margin == 0.0:
            t_zero, cost_zero = t_design, cost
    grid = list(np.linspace(0.5, 10.0, 5))    # the design's starting grid
    start = time.perf_counter()
    de_cost, de_violation, nfev, values = naive(model, loads=grid, band=LOAD_BAND,
                                                settle_s=LOAD_SETTLE_S, maxiter=100)
    t_de = time.perf_counter() - start
    check = load_violation(model, values, d.names, basis, dense, LOAD_BAND, LOAD_SETTLE_S)
    print(f"differential evolution on the {len(grid)} grid loads: {t_de:6.2f} s, violation "
          f"{de_violation:.2e} (dense scan {check:.2e}), cost {de_cost:.4f}, {nfev} "
          f"evaluations x {len(grid)} loads")
    print(f"ratio (evolution / design --margin 0): {t_de / t_zero:.1f}x; cost ratio "
          f"{de_cost / cost_zero:.3f}")


def main() -> None:
    import sys

    if "--skip-band" not in sys.argv:
        band_case()
    across_case()


def band_case() -> None:
    """The issue-16 request: one model, 7-10 Hz, settling 2.5 s."""
    model = read_model(MODEL)
    for margin in (0.02, 0.0):
        times = []
        for _ in range(3):
            start = time.perf_counter()
            d = design(model, BAND, CLEARANCE, SETTLE_S, margin=margin)
            times.append(time.perf_counter() - start)
        t_design = min(times)
        cost = float(np.sum(np.log(d.proposal / d.initial) ** 2))
        print(f"design, margin {margin:g}:      {t_design:6.2f} s, feasible {d.feasible}, cost "
              f"sum log^2 = {cost:.4f}, {d.solves} SLSQP solves (goal <= 5 s)")
    start = time.perf_counter()
    de_cost, de_violation, nfev, _ = naive(model)
    t_de = time.perf_counter() - start
    print(f"differential evolution: {t_de:6.2f} s, violation {de_violation:.2e}, cost "
          f"{de_cost:.4f}, {nfev} evaluations")
    print(f"ratio (evolution / design --margin 0): {t_de / t_design:.1f}x; cost ratio "
          f"{de_cost / cost:.3f}")


if __name__ == "__main__":
    main()
