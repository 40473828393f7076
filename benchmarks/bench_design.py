"""A 6-parameter support design: ``design`` vs differential evolution on a penalty.

The request of the issue-16 acceptance test: the scaled hopper, operating 7-10 Hz,
clearance 0.15, settling 2.5 s, the six shared support stiffnesses and dampers varied
within the default bounds. The obvious alternative is a global optimizer on
``sum log(v / v0)^2 + penalty * violation`` with the plain model API
(``set_parameters`` -> ``assemble`` -> ``modal_analysis``) per evaluation.
Goal: the design in <= 5 s. Run: ``python benchmarks/bench_design.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

from hopperid.design import design, design_space
from hopperid.model import assemble, build_basis, modal_analysis, read_model, set_parameters

MODEL = Path(__file__).parents[1] / "data" / "models" / "scaled_hopper.toml"
BAND, CLEARANCE, SETTLE_S = (7.0, 10.0), 0.15, 2.5
PENALTY = 1e3


def violation(model, basis) -> float:
    """Sum of the relative violations of clearance and settling (0 when both are met)."""
    modes = modal_analysis(assemble(model, basis))
    f = modes.frequency_hz
    rate = modes.damping_ratio * 2 * np.pi * f
    lo, hi = BAND[0] * (1 - CLEARANCE), BAND[1] * (1 + CLEARANCE)
    clear = np.minimum(np.maximum(f / lo - 1, 0), np.maximum(1 - f / hi, 0))
    settle = np.maximum(1 - rate * SETTLE_S / np.log(20), 0)
    return float(clear.sum() + settle.sum())


def naive(model, seed: int = 0):
    space = design_space(model)
    basis = build_basis(model)
    bounds = list(zip(np.log(space.lower / space.initial), np.log(space.upper / space.initial)))

    def objective(u):
        trial = set_parameters(model, dict(zip(space.names, space.initial * np.exp(u))))
        return float(u @ u) + PENALTY * violation(trial, basis)

    res = differential_evolution(objective, bounds, seed=seed, maxiter=150, tol=1e-8,
                                 polish=False)
    values = space.initial * np.exp(res.x)
    trial = set_parameters(model, dict(zip(space.names, values)))
    return float(res.x @ res.x), violation(trial, basis), res.nfev


def main() -> None:
    model = read_model(MODEL)
    times = []
    for _ in range(3):
        start = time.perf_counter()
        d = design(model, BAND, CLEARANCE, SETTLE_S)
        times.append(time.perf_counter() - start)
    t_design = min(times)
    cost = float(np.sum(np.log(d.proposal / d.initial) ** 2))
    print(f"design:                 {t_design:6.2f} s, feasible {d.feasible}, cost "
          f"sum log^2 = {cost:.4f}, {d.solves} SLSQP solves (goal <= 5 s)")
    start = time.perf_counter()
    de_cost, de_violation, nfev = naive(model)
    t_de = time.perf_counter() - start
    print(f"differential evolution: {t_de:6.2f} s, violation {de_violation:.2e}, cost "
          f"{de_cost:.4f}, {nfev} evaluations")
    print(f"ratio (evolution / design): {t_de / t_design:.1f}x; cost ratio "
          f"{de_cost / cost:.3f}")


if __name__ == "__main__":
    main()
