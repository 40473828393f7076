"""Benchmark of the updating stage: analytic vs finite-difference Jacobian, the solver's
normal equations formed without the tall Jacobian vs ``J^T J`` of it, and an 8-parameter
update on data the size of two 60 s logs (1/60 Hz lines over 2-45 Hz, 18 channels, magnet
and hammer references), without and with the measurement-error terms (18 gains, 6 delays).

Run: ``python benchmarks/bench_updating.py``
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI does (hopperid/cli.py); before numpy

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hopperid.updating import build_problem, residuals, update_model  # noqa: E402
from hopperid.updating.normal import all_normal_equations  # noqa: E402
from tests.updating.synthetic import TRUE_SHARED, measured, named, nominal_model, \
    true_model  # noqa: E402


def _best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    """Print the timings."""
    rng = np.random.default_rng(0)
    truth = true_model()
    t0 = time.perf_counter()
    tests = [measured(truth, "magnet", rng), measured(truth, "hammer", rng)]
    t_data = time.perf_counter() - t0
    names = list(TRUE_SHARED)
    problem = build_problem(nominal_model(), tests, names)
    theta = problem.theta0
    n_lines = sum(len(a.frequency_hz) for a in problem.tests)

    def finite_differences():
        r0 = residuals(problem, theta, False)[0]
        for k in range(len(theta)):
            step = np.zeros_like(theta)
            step[k] = 1e-6
            _ = (residuals(problem, theta + step, False)[0] - r0) / 1e-6

    t_analytic = _best(lambda: residuals(problem, theta, True))
    t_fd = _best(finite_differences)
    t0 = time.perf_counter()
    result = update_model(nominal_model(), tests, names)
    t_update = time.perf_counter() - t0
    with_names = [named(t) for t in tests]
    full = build_problem(nominal_model(), with_names, names, tolerances=True)

    def dense() -> None:
        r, j = residuals(full, full.theta0)
        _ = j.T @ j, j.T @ r

    t_dense = _best(dense)
    t_normal = _best(lambda: all_normal_equations(full, full.theta0))
    t0 = time.perf_counter()
    with_gains = update_model(nominal_model(), with_names, names, tolerances=True)
    t_gains = time.perf_counter() - t0
    print(f"data: {n_lines} lines x 18 channels, 2 references "
          f"({len(problem.tests[0].frequency_hz)} magnet + "
          f"{len(problem.tests[1].frequency_hz)} hammer); synthesis {t_data:.2f} s")
    print(f"residual + analytic Jacobian: {1e3 * t_analytic:.1f} ms; forward differences "
          f"(9 residuals): {1e3 * t_fd:.1f} ms; speed-up {t_fd / t_analytic:.1f}x")
    print(f"8-parameter update, end to end (problem, fit, identifiability, uncertainty, "
          f"report): {t_update:.2f} s, {len(result.history)} evaluations, "
          f"converged={result.converged}")
    worst = max(abs(e.value / TRUE_SHARED[n] - 1) for n, e in result.parameters.items())
    print(f"largest parameter error vs truth: {100 * worst:.3f} %")
    print(f"with 18 gains and 6 delays ({full.theta0.size} columns): normal equations "
          f"{1e3 * t_normal:.1f} ms vs the tall Jacobian and J^T J {1e3 * t_dense:.1f} ms: "
          f"{t_dense / t_normal:.1f}x; update {t_gains:.2f} s, {len(with_gains.history)} "
          f"evaluations, converged={with_gains.converged}")


if __name__ == "__main__":
    main()
