"""The design search's hot path: every condition in one stacked eigenproblem vs one by one.

1. One point of the SLSQP search (what the solver asks at each iterate): the condition
   slacks and their gradients at every operating condition of the loaded hopper
   (``fill.m`` 0.5-10 kg, 1, 5 and 9 conditions), then the hard and the soft constraints,
   by ``design.solve`` (one stacked ``mode_set``, the slacks once for both) against the
   obvious loop: ``modes_at`` with gradients, ``condition_slacks`` and
   ``condition_gradients`` per condition, once for each set of constraints.
2. The robust Monte Carlo: ``design.robust.violations`` of 2000 scaled models (stacked in
   blocks) against one ``mode_set`` per sample.
3. CPU of the four designs of ``benchmarks/bench_design.py``.

Times are CPU (``time.process_time``), the least of several runs. Run:
``python benchmarks/bench_design_search.py`` (``--designs-only``: part 3 alone, which uses
the public API only and so also runs against an older checkout, for a before/after).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hopperid.design import design, design_space, solve
from hopperid.design.problem import Criteria, modes_at
from hopperid.design.robust import contributions, violations
from hopperid.model import assemble, build_basis, read_model, set_parameters
from hopperid.model.conditions import Across
from hopperid.model.criterion import clearance_slack, condition_slacks, settle_slack
from hopperid.model.poles import condition_gradients, mode_set

DATA = Path(__file__).parents[1] / "data" / "models"
CRITERIA = Criteria((7.0, 9.0), 0.15, 1.0)
POINTS = 200


def cpu(run, repeats: int = 5) -> float:
    """Least CPU time of ``repeats`` runs [s]."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        run()
        times.append(time.process_time() - start)
    return min(times)


def one_by_one(spaces, u: np.ndarray, below: int) -> tuple[np.ndarray, ...]:
    """The constraints of one point, condition by condition (the alternative)."""
    values = spaces[0].initial * np.exp(u)
    out = []
    for kinds in (solve.BOTH, solve.NONE):
        g, jac = [], []
        for s in spaces:
            m = modes_at(s, values, True)
            slack = condition_slacks(m.frequency_hz, m.damping_ratio, CRITERIA.criterion)
            j, c = solve._picks(len(slack), below, kinds, True)
            gs = slack[j, c] - CRITERIA.tightening - solve.SAFETY
            bad = ~np.isfinite(gs)
            g.append(np.where(bad, 1e3, gs))
            jac.append(np.where(bad[:, None], 0.0, condition_gradients(m)[j, c] * values))
        out += [np.concatenate(g), np.concatenate(jac).reshape(-1, len(u))]
    return tuple(out)


def stacked(cache, u: np.ndarray, below: int) -> tuple[np.ndarray, ...]:
    point = cache(u)
    return (*solve.constraint_values(point, CRITERIA, below, solve.BOTH),
            *solve.constraint_values(point, CRITERIA, below, solve.NONE))


def point_case() -> None:
    model = read_model(DATA / "scaled_hopper_loaded.toml")
    us = np.random.default_rng(0).uniform(-0.5, 0.5, (POINTS, 6))
    print(f"one search point ({POINTS} points, CPU per point):")
    for k in (1, 5, 9):
        spaces = tuple(design_space(set_parameters(model, {"fill.m": m}))
                       for m in np.linspace(0.5, 10.0, k))
        same = all(np.array_equal(a, b) for u in us[:20] for a, b in
                   zip(one_by_one(spaces, u, 3), stacked(solve._Cache(spaces, CRITERIA.criterion), u, 3)))
        t_loop = cpu(lambda: [one_by_one(spaces, u, 3) for u in us]) / POINTS
        cache = solve._Cache(spaces, CRITERIA.criterion)
        t_stack = cpu(lambda: [stacked(cache, u, 3) for u in us]) / POINTS
        print(f"  {k} conditions: stacked {1e6 * t_stack:7.0f} us, one by one "
              f"{1e6 * t_loop:7.0f} us, ratio {t_loop / t_stack:4.2f}x, identical {same}")


def monte_carlo_case() -> None:
    model = read_model(DATA / "scaled_hopper.toml")
    names = ("support.c_x", "support.c_y", "support.c_z", "support.b_z")
    factors = np.exp(0.2 * np.random.default_rng(0).standard_normal((2000, len(names))))
    criteria = Criteria((7.0, 10.0), 0.15, 2.5)
    basis = build_basis(model)
    lm, parts = assemble(model, basis), contributions(model, names, basis)

    def loop() -> np.ndarray:
        out = np.full((len(factors), 2), -np.inf)
        for s, row in enumerate(factors - 1.0):
            dm, db, dc = np.tensordot(row, parts, 1)
            m = mode_set(lm.M + dm, lm.B + db, lm.C + dc)
            out[s] = (np.max(-clearance_slack(m.frequency_hz, m.damping_ratio, criteria.criterion)),
                      np.max(-settle_slack(m.frequency_hz, m.damping_ratio, criteria.criterion)))
        return out

    same = np.array_equal(loop(), violations(model, names, factors, criteria))
    t_loop = cpu(loop, 3)
    t_stack = cpu(lambda: violations(model, names, factors, criteria), 3)
    print(f"Monte Carlo of 2000 samples: stacked {t_stack:.3f} s, one by one {t_loop:.3f} s, "
          f"ratio {t_loop / t_stack:4.2f}x, identical {same}")


def design_case() -> None:
    plain, loaded = read_model(DATA / "scaled_hopper.toml"), read_model(DATA / "scaled_hopper_loaded.toml")
    across = [Across("fill.m", 0.5, 10.0)]
    cases = [("band 7-10 Hz, margin 2 %", lambda: design(plain, (7.0, 10.0), 0.15, 2.5)),
             ("band 7-10 Hz, margin 0", lambda: design(plain, (7.0, 10.0), 0.15, 2.5, margin=0.0)),
             ("--across fill.m, margin 0", lambda: design(loaded, (7.0, 9.0), 0.15, 1.0,
                                                         across=across, margin=0.0)),
             ("--across fill.m, margin 2 %", lambda: design(loaded, (7.0, 9.0), 0.15, 1.0,
                                                           across=across))]
    print("designs of bench_design.py (CPU, least of 3):")
    for name, run in cases:
        print(f"  {name:30s} {cpu(run, 3):6.3f} s")


if __name__ == "__main__":
    import sys

    if "--designs-only" not in sys.argv:
        point_case()
        monte_carlo_case()
    design_case()
