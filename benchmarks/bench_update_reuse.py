"""Benchmark of the update's reuse (issue 27): the kept predictions against none kept, and
the diagnosis' screen from the normal equations against the SVD least squares on the tall
Jacobian it replaced, on the tests' problems, in CPU time (``time.process_time``, the
least of ``--runs``), each against its alternative in the same process.

- ``update_model`` with the last predictions kept (:func:`hopperid.updating.problem.predictions`,
  the default) and with none kept (``KEPT_PREDICTIONS = 0``): the same results, and how
  many batched inverses each makes;
- the first-order screen of the diagnosis: :func:`hopperid.updating.diagnosis.first_order_gains`
  on the normal equations against ``lstsq`` on the tall Jacobian of the same columns, and
  how far their gains differ.

Run: ``python benchmarks/bench_update_reuse.py [--runs 3]``
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI does (hopperid/cli.py); before numpy

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hopperid.model.parameters import set_parameters  # noqa: E402
from hopperid.updating import problem as pb  # noqa: E402
from hopperid.updating import update_model  # noqa: E402
from hopperid.updating.diagnosis import candidates, first_order_gains  # noqa: E402
from hopperid.updating.normal import normal_equations  # noqa: E402
from tests.updating import test_model_form as form  # noqa: E402
from tests.updating.synthetic import TRUE_SHARED, measured, named, nominal_model, \
    true_model  # noqa: E402


def _cpu(fn, runs: int) -> tuple[float, object]:
    """The least CPU time [s] of ``runs`` calls, and the last result."""
    best, out = np.inf, None
    for _ in range(runs):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def _counted(fn) -> tuple[object, int]:
    """``fn()`` and the batched inverses (:func:`~hopperid.updating.problem.predict` calls) it made."""
    calls = [0]
    predict = pb.predict

    def spy(lm, arrays):
        calls[0] += 1
        return predict(lm, arrays)

    pb.predict = spy
    try:
        return fn(), calls[0]
    finally:
        pb.predict = predict


def _cases() -> dict:
    rng = np.random.default_rng(20240611)
    truth = true_model()
    shared = [measured(truth, "magnet", rng), measured(truth, "hammer", rng)]
    heavy = form.measured(form.truth(rod_mass_factor=1.12), 1)
    return {"8 parameters, 2 x 2580 lines": lambda: update_model(nominal_model(), shared,
                                                                 list(TRUE_SHARED)),
            "heavy rod, gains and delays, diagnosis (2 x 430 lines)": lambda: form.update(heavy),
            "_named": [named(t) for t in shared]}


def updates(runs: int) -> None:
    """The kept predictions against none kept."""
    cases = _cases()
    cases.pop("_named")
    print(f"{'update_model':56s} {'kept [s]':>9s} {'none [s]':>9s} {'ratio':>6s} "
          f"{'inverses':>9s} {'same':>5s}")
    for name, run in cases.items():
        pb._kept.clear()
        kept, (a, n_kept) = _cpu(lambda: _counted(run), runs)
        keep, pb.KEPT_PREDICTIONS = pb.KEPT_PREDICTIONS, 0
        try:
            none, (b, n_none) = _cpu(lambda: _counted(run), runs)
        finally:
            pb.KEPT_PREDICTIONS = keep
        same = all(a.parameters[k] == b.parameters[k] for k in a.parameters)
        print(f"{name:56s} {kept:9.2f} {none:9.2f} {kept / none:6.2f} "
              f"{f'{n_kept}/{n_none}':>9s} {str(same):>5s}")


def screen(runs: int) -> None:
    """The screen's gains from the normal equations against the tall Jacobian's lstsq."""
    tests = _cases()["_named"]
    problem = pb.build_problem(nominal_model(), tests, list(TRUE_SHARED), tolerances=True)
    theta = problem.theta0 + 0.02 * np.cos(np.arange(problem.theta0.size))
    names = candidates(problem)
    n_p, n_c = len(problem.free), len(names)
    fitted = set_parameters(problem.model, dict(zip(problem.names, np.exp(theta[:n_p]))))
    cand = pb.reparametrized(problem, fitted, [*problem.names, *names])
    at = np.concatenate([cand.theta0[:n_p + n_c], theta[n_p:]])

    def normal():
        _, a, b = normal_equations(cand, at)
        return first_order_gains(a, b, np.arange(n_p, n_p + n_c))

    def tall():
        r, j = pb.frf_residuals(cand, at)
        base, extra = np.delete(j, np.s_[n_p:n_p + n_c], axis=1), j[:, n_p:n_p + n_c]
        proj = extra - base @ np.linalg.lstsq(base, extra, rcond=None)[0]
        return (proj.T @ r) ** 2 / np.maximum(np.sum(proj ** 2, axis=0), 1e-300)

    t_normal, g_normal = _cpu(normal, runs)
    t_tall, g_tall = _cpu(tall, runs)
    worst = float(np.max(np.abs(g_normal - g_tall) / np.maximum(np.abs(g_tall), 1e-3)))
    print(f"\nscreen of {n_c} candidates beside {cand.theta0.size - n_c} columns "
          f"({2 * sum(a.H.size for a in problem.tests)} residuals): normal equations "
          f"{1e3 * t_normal:.0f} ms, tall Jacobian + lstsq {1e3 * t_tall:.0f} ms, ratio "
          f"{t_normal / t_tall:.2f}; largest relative gain difference {worst:.1e}")


def main() -> None:
    """Print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    runs = parser.parse_args().runs
    updates(runs)
    screen(runs)


if __name__ == "__main__":
    main()
