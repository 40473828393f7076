"""Benchmark of the updating stage: analytic vs finite-difference Jacobian, and an
8-parameter update on data the size of two 60 s logs (1/60 Hz lines over 2-45 Hz,
18 channels, magnet and hammer references).

Run: ``cd /work/main && python benchmarks/bench_updating.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hopperid.updating import build_problem, residuals, update_model  # noqa: E402
from tests.updating.synthetic import TRUE_SHARED, measured, nominal_model, \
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


if __name__ == "__main__":
    main()
